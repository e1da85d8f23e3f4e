// TargetPositioner: KDL LMA inverse kinematics + synchronised quintic joint trajectories.
#include "psvf/robot/target_positioner.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include <kdl/chainiksolverpos_lma.hpp>

#include "psvf/core/rotations.hpp"

namespace psvf {
namespace {

KDL::Frame to_kdl(const Eigen::Isometry3d& T) {
  KDL::Frame f;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) f.M(r, c) = T(r, c);
    f.p(r) = T(r, 3);
  }
  return f;
}

}  // namespace

TargetPositioner::TargetPositioner(const RobotModel& model, const Eigen::VectorXd& q0, double dt,
                                   const TargetPositionerOptions& options)
    : model_(model), dt_(dt), opt_(options), kin_(model) {
  if (!(std::isfinite(dt) && dt > 0.0)) {
    throw std::invalid_argument("TargetPositioner: dt must be > 0 s, got " + std::to_string(dt));
  }
  if (!(opt_.velocity_fraction > 0.0 && opt_.velocity_fraction <= 1.0)) {
    throw std::invalid_argument("TargetPositioner: velocity_fraction must be in (0, 1], got " +
                                std::to_string(opt_.velocity_fraction));
  }
  if (!(std::isfinite(opt_.qdd_max) && opt_.qdd_max > 0.0)) {
    throw std::invalid_argument("TargetPositioner: qdd_max must be > 0 rad/s^2, got " + std::to_string(opt_.qdd_max));
  }
  if (!(std::isfinite(opt_.min_duration) && opt_.min_duration > 0.0)) {
    throw std::invalid_argument("TargetPositioner: min_duration must be > 0 s, got " +
                                std::to_string(opt_.min_duration));
  }
  if (!(std::isfinite(opt_.ik_position_tolerance) && opt_.ik_position_tolerance > 0.0) ||
      !(std::isfinite(opt_.ik_angle_tolerance) && opt_.ik_angle_tolerance > 0.0)) {
    throw std::invalid_argument("TargetPositioner: ik_position_tolerance and ik_angle_tolerance must be > 0");
  }
  if (opt_.ik_restarts < 0) {
    throw std::invalid_argument("TargetPositioner: ik_restarts must be >= 0, got " +
                                std::to_string(opt_.ik_restarts));
  }
  Eigen::Matrix<double, 6, 1> L = Eigen::Matrix<double, 6, 1>::Ones();  // position and orientation alike
  ik_ = std::make_unique<KDL::ChainIkSolverPos_LMA>(model.chain(), L, 1e-12, 1000, 1e-15);
  set_q(q0);
}

TargetPositioner::~TargetPositioner() = default;

void TargetPositioner::set_q(const Eigen::VectorXd& q) {
  model_.check_joint_vector(q, "q");
  if ((q.array() < model_.q_min().array()).any() || (q.array() > model_.q_max().array()).any()) {
    throw std::invalid_argument("TargetPositioner: q is outside the joint limits of '" + model_.name() + "'");
  }
  q_ = q;
  qd_ = Eigen::VectorXd::Zero(q.size());
  q_start_ = q;
  q_goal_ = q;
  t_ = duration_ = 0.0;
  update_pose();
  goal_pose_ = pose_;
}

bool TargetPositioner::solve_ik(const Eigen::Isometry3d& pose, const Eigen::VectorXd& q_seed, Eigen::VectorXd& q_out) {
  const int n = model_.n_joints();
  const KDL::Frame goal = to_kdl(pose);
  const Eigen::VectorXd& lo = model_.q_min();
  const Eigen::VectorXd& hi = model_.q_max();
  std::mt19937 rng(opt_.seed + restarts_done_++);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  KDL::JntArray init(n), out(n);
  Eigen::Isometry3d reached;
  for (int attempt = 0; attempt <= opt_.ik_restarts; ++attempt) {
    if (attempt == 0) {
      init.data = q_seed;
    } else {
      for (int i = 0; i < n; ++i) {
        const double a = std::isfinite(lo(i)) ? lo(i) : -M_PI;
        const double b = std::isfinite(hi(i)) ? hi(i) : M_PI;
        init(i) = a + (b - a) * u(rng);
      }
    }
    ik_->CartToJnt(init, goal, out);
    Eigen::VectorXd q = out.data;
    if (!q.allFinite()) continue;
    // Bring revolute joints into their ranges by whole turns where that is possible.
    bool inside = true;
    for (int i = 0; i < n; ++i) {
      while (q(i) > hi(i) && q(i) - 2.0 * M_PI >= lo(i)) q(i) -= 2.0 * M_PI;
      while (q(i) < lo(i) && q(i) + 2.0 * M_PI <= hi(i)) q(i) += 2.0 * M_PI;
      // Prefer the turn closest to the seed when several fit.
      while (q(i) - 2.0 * M_PI >= lo(i) && std::abs(q(i) - 2.0 * M_PI - q_seed(i)) < std::abs(q(i) - q_seed(i))) {
        q(i) -= 2.0 * M_PI;
      }
      while (q(i) + 2.0 * M_PI <= hi(i) && std::abs(q(i) + 2.0 * M_PI - q_seed(i)) < std::abs(q(i) - q_seed(i))) {
        q(i) += 2.0 * M_PI;
      }
      if (q(i) < lo(i) || q(i) > hi(i)) inside = false;
    }
    if (!inside) continue;
    kin_.fk(q, model_.tip_index(), reached);
    const double dp = (reached.translation() - pose.translation()).norm();
    const double da = rotation_angle(Eigen::Quaterniond(reached.linear()), Eigen::Quaterniond(pose.linear()));
    if (dp <= opt_.ik_position_tolerance && da <= opt_.ik_angle_tolerance) {
      q_out = q;
      return true;
    }
  }
  return false;
}

double TargetPositioner::move_to(const Eigen::Isometry3d& pose) {
  if (!pose.matrix().allFinite()) throw std::invalid_argument("TargetPositioner: pose must be finite");
  const Eigen::Matrix3d R = pose.linear();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0.0) {
    throw std::invalid_argument("TargetPositioner: pose rotation is not a rotation matrix");
  }
  Eigen::VectorXd q_goal;
  if (!solve_ik(pose, q_, q_goal)) {
    const Eigen::Vector3d p = pose.translation();
    throw std::invalid_argument("TargetPositioner: no inverse-kinematics solution within the joint limits of '" +
                                model_.name() + "' for the pose at (" + std::to_string(p.x()) + ", " +
                                std::to_string(p.y()) + ", " + std::to_string(p.z()) + ") m");
  }
  plan(q_goal);
  goal_pose_ = pose;
  return duration_;
}

double TargetPositioner::move_to(const Eigen::Vector3d& position, const Eigen::Quaterniond& orientation) {
  if (!position.allFinite() || !orientation.coeffs().allFinite() || orientation.norm() < 1e-9) {
    throw std::invalid_argument("TargetPositioner: position and orientation must be finite (non-zero quaternion)");
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = orientation.normalized().toRotationMatrix();
  pose.translation() = position;
  return move_to(pose);
}

double TargetPositioner::move_to_joints(const Eigen::VectorXd& q_goal) {
  model_.check_joint_vector(q_goal, "q_goal");
  if ((q_goal.array() < model_.q_min().array()).any() || (q_goal.array() > model_.q_max().array()).any()) {
    throw std::invalid_argument("TargetPositioner: q_goal is outside the joint limits of '" + model_.name() + "'");
  }
  plan(q_goal);
  kin_.fk(q_goal, model_.tip_index(), goal_pose_);
  return duration_;
}

void TargetPositioner::plan(const Eigen::VectorXd& q_goal) {
  // Quintic time scaling s(τ) = 10τ³ − 15τ⁴ + 6τ⁵: peak velocity 1.875 Δ/T, peak acceleration 5.7735 Δ/T².
  q_start_ = q_;
  q_goal_ = q_goal;
  double T = opt_.min_duration;
  for (int i = 0; i < q_.size(); ++i) {
    const double d = std::abs(q_goal(i) - q_(i));
    T = std::max(T, 1.875 * d / (opt_.velocity_fraction * model_.qd_max()(i)));
    T = std::max(T, std::sqrt(5.7735 * d / opt_.qdd_max));
  }
  duration_ = T;
  t_ = 0.0;
}

Status TargetPositioner::step() noexcept {
  if (t_ >= duration_) {
    q_ = q_goal_;
    qd_.setZero();
    update_pose();
    return Status::kOk;
  }
  t_ = std::min(t_ + dt_, duration_);
  const double tau = t_ / duration_;
  const double s = tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
  const double ds = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / duration_;
  q_ = q_start_ + s * (q_goal_ - q_start_);
  qd_ = ds * (q_goal_ - q_start_);
  if (t_ >= duration_) {
    q_ = q_goal_;
    qd_.setZero();
  }
  update_pose();
  return Status::kOk;
}

void TargetPositioner::update_pose() noexcept {
  kin_.fk(q_, model_.tip_index(), pose_);
  orientation_ = Eigen::Quaterniond(pose_.linear());
}

}  // namespace psvf
