#include "psvf/sim/wam_palm.hpp"

#include <cmath>
#include <stdexcept>

#include "psvf/robot/joint_pid.hpp"
#include "psvf/robot/target_positioner.hpp"

namespace psvf::sim {
namespace {
JointPidOptions pid_options(double dt) {
  JointPidOptions o;
  o.dt = dt;
  return o;
}

WamPalmOptions checked(WamPalmOptions o) {
  if (!(o.control_dt > 0.0)) throw std::invalid_argument("WamPalm: control_dt must be > 0, got " + std::to_string(o.control_dt));
  if (o.substeps < 1) throw std::invalid_argument("WamPalm: substeps must be >= 1, got " + std::to_string(o.substeps));
  if (o.urdf.empty()) o.urdf = robot_urdf_path("wam");
  if (o.ik_seed.size() == 0) {
    o.ik_seed.resize(7);
    o.ik_seed << 0.0, 0.6, 0.0, 1.6, 0.0, 0.9, 0.0;
  }
  return o;
}
}  // namespace

WamPalm::WamPalm(const WamPalmOptions& options)
    : opt_(checked(options)),
      model_(opt_.urdf),
      ctrl_(model_, JointPidGains::from_model(model_, opt_.pid_bandwidth_hz), "", TwistSolverOptions{},
            pid_options(opt_.control_dt)),
      sim_(model_, opt_.control_dt / opt_.substeps),
      kin_(model_),
      tip_(model_.tip_index()),
      tau_(Eigen::VectorXd::Zero(model_.n_joints())) {
  model_.check_joint_vector(opt_.ik_seed, "WamPalm ik_seed");
  sim_.set_state(opt_.ik_seed, Eigen::VectorXd::Zero(model_.n_joints()));
  ctrl_.reset(opt_.ik_seed);
  kin_.fk(sim_.q(), tip_, pose_);
}

bool WamPalm::move_to(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  if (!p.allFinite() || !q.coeffs().allFinite()) return false;
  Eigen::Isometry3d goal = Eigen::Isometry3d::Identity();
  goal.linear() = q.normalized().toRotationMatrix();
  goal.translation() = p;
  TargetPositioner ik(model_, opt_.ik_seed, opt_.control_dt);  // fresh: the solution depends on the pose only
  Eigen::VectorXd qs;
  if (!ik.solve_ik(goal, opt_.ik_seed, qs)) return false;
  sim_.set_state(qs, Eigen::VectorXd::Zero(model_.n_joints()));
  ctrl_.reset(qs);
  tau_.setZero();
  kin_.fk(sim_.q(), tip_, pose_);
  return true;
}

Status WamPalm::step(const Twist& twist, double dt) noexcept {
  if (std::abs(dt - opt_.control_dt) > 1e-12) return Status::kBadShape;
  const Status s = ctrl_.update(twist, sim_.q(), sim_.qd(), tau_);
  for (int k = 0; k < opt_.substeps; ++k) sim_.step(tau_);
  kin_.fk(sim_.q(), tip_, pose_);
  return s;
}

}  // namespace psvf::sim
