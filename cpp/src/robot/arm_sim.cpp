// ArmSim: forward dynamics (KDL RNE + joint-space inertia) with linearly implicit Euler integration.
#include "psvf/robot/arm_sim.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace psvf {
namespace {

Eigen::VectorXd option_or(const Eigen::VectorXd& v, const Eigen::VectorXd& fallback, const char* name, int n) {
  if (v.size() == 0) return fallback;
  if (v.size() != n) {
    throw std::invalid_argument(std::string("ArmSim: ") + name + " must have " + std::to_string(n) +
                                " entries, got " + std::to_string(v.size()));
  }
  if (!v.allFinite() || (v.array() < 0.0).any()) {
    throw std::invalid_argument(std::string("ArmSim: ") + name + " must be finite and >= 0");
  }
  return v;
}

}  // namespace

ArmSim::ArmSim(const RobotModel& model, double dt, const ArmSimOptions& options)
    : model_(model),
      dt_(dt),
      opt_(options),
      n_(model.n_joints()),
      dyn_(model.chain(), KDL::Vector(options.gravity.x(), options.gravity.y(), options.gravity.z())),
      rne_(model.chain(), KDL::Vector(options.gravity.x(), options.gravity.y(), options.gravity.z())),
      kq_(model.n_joints()),
      kqd_(model.n_joints()),
      kzero_(model.n_joints()),
      kbias_(model.n_joints()),
      wrenches_(model.chain().getNrOfSegments(), KDL::Wrench::Zero()),
      M_(model.n_joints()),
      A_(model.n_joints(), model.n_joints()),
      llt_(model.n_joints()),
      q_(Eigen::VectorXd::Zero(model.n_joints())),
      qd_(Eigen::VectorXd::Zero(model.n_joints())),
      qdd_(Eigen::VectorXd::Zero(model.n_joints())),
      tau_(Eigen::VectorXd::Zero(model.n_joints())),
      rhs_(Eigen::VectorXd::Zero(model.n_joints())) {
  if (!(std::isfinite(dt) && dt > 0.0)) {
    throw std::invalid_argument("ArmSim: dt must be > 0 s, got " + std::to_string(dt));
  }
  if (!options.gravity.allFinite()) throw std::invalid_argument("ArmSim: gravity must be finite");
  if (!(std::isfinite(options.friction_velocity) && options.friction_velocity > 0.0)) {
    throw std::invalid_argument("ArmSim: friction_velocity must be > 0 rad/s, got " +
                                std::to_string(options.friction_velocity));
  }
  opt_.damping = option_or(options.damping, model.damping(), "damping", n_);
  opt_.friction = option_or(options.friction, model.friction(), "friction", n_);
  opt_.armature = option_or(options.armature, model.armature(), "armature", n_);
  q_ = q_.cwiseMax(model.q_min()).cwiseMin(model.q_max());
  // Forward dynamics needs a positive definite joint-space inertia: a URDF without <inertial> blocks
  // (a kinematics-only description) would otherwise give NaN states from the first step.
  kq_.data = q_;
  dyn_.JntToMass(kq_, M_);
  A_ = M_.data;
  A_.diagonal() += opt_.armature;
  llt_.compute(A_);
  if (llt_.info() != Eigen::Success || !(A_.diagonal().array() > 0.0).all()) {
    std::string zero;
    for (int j = 0; j < n_; ++j) {
      if (!(A_(j, j) > 0.0)) zero += (zero.empty() ? "" : ", ") + model.joint_names()[static_cast<std::size_t>(j)];
    }
    throw std::invalid_argument("ArmSim: the joint-space inertia of '" + model.name() + "' (URDF '" + model.source() +
                                "') is not positive definite at the start pose" +
                                (zero.empty() ? std::string() : " (no inertia about joints " + zero + ")") +
                                ": its links need <inertial> blocks, or give an armature");
  }
}

void ArmSim::set_state(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd) {
  model_.check_joint_vector(q, "q");
  model_.check_joint_vector(qd, "qd");
  q_ = q;
  qd_ = qd;
  qdd_.setZero();
}

Status ArmSim::step(const Eigen::Ref<const Eigen::VectorXd>& tau) noexcept {
  if (tau.size() != n_) return Status::kBadShape;
  if (!tau.allFinite()) return Status::kNonFinite;
  const Eigen::VectorXd& tmax = model_.tau_max();
  if (opt_.clip_torque) {
    tau_ = tau.cwiseMax(-tmax).cwiseMin(tmax);
  } else {
    tau_ = tau;
  }
  kq_.data = q_;
  kqd_.data = qd_;
  // b = C(q, qd) qd + g(q): inverse dynamics with zero acceleration and no external wrench.
  rne_.CartToJnt(kq_, kqd_, kzero_, wrenches_, kbias_);
  dyn_.JntToMass(kq_, M_);
  A_ = M_.data;
  const double vf = opt_.friction_velocity;
  for (int i = 0; i < n_; ++i) {
    const double th = std::tanh(qd_(i) / vf);
    const double fc = opt_.friction(i);
    const double b = opt_.damping(i);
    rhs_(i) = dt_ * (tau_(i) - kbias_(i) - b * qd_(i) - fc * th);
    A_(i, i) += opt_.armature(i) + dt_ * (b + fc / vf * (1.0 - th * th));
  }
  llt_.compute(A_);
  llt_.solveInPlace(rhs_);  // rhs_ = Δqd
  if (llt_.info() != Eigen::Success || !rhs_.allFinite()) return Status::kNonFinite;  // state unchanged
  qd_ += rhs_;
  qdd_ = rhs_ / dt_;
  q_ += dt_ * qd_;
  stops_hit_ = 0;
  if (opt_.hard_stops) {
    const Eigen::VectorXd& qmin = model_.q_min();
    const Eigen::VectorXd& qmax = model_.q_max();
    for (int i = 0; i < n_; ++i) {
      if (q_(i) > qmax(i)) {
        q_(i) = qmax(i);
        qd_(i) = std::min(qd_(i), 0.0);
        ++stops_hit_;
      } else if (q_(i) < qmin(i)) {
        q_(i) = qmin(i);
        qd_(i) = std::max(qd_(i), 0.0);
        ++stops_hit_;
      }
    }
  }
  time_ += dt_;
  return Status::kOk;
}

}  // namespace psvf
