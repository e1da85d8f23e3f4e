// CartesianVelocityController: TwistSolver + JointPid.
#include "psvf/robot/cartesian_velocity_controller.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace psvf {

CartesianVelocityController::CartesianVelocityController(const RobotModel& model, const JointPidGains& gains,
                                                         const std::string& frame,
                                                         const TwistSolverOptions& solver_options,
                                                         const JointPidOptions& pid_options,
                                                         const CartesianLimitOptions& limits)
    : model_(model),
      solver_(model, frame, solver_options),
      pid_(model, gains, pid_options),
      limits_(limits),
      qd_cmd_(Eigen::VectorXd::Zero(model.n_joints())),
      tau_(Eigen::VectorXd::Zero(model.n_joints())) {
  if (!(std::isfinite(limits_.joint_margin) && limits_.joint_margin >= 0.0)) {
    throw std::invalid_argument("CartesianVelocityController: limits.joint_margin must be finite and >= 0 rad, got " +
                                std::to_string(limits_.joint_margin));
  }
  if (!(limits_.velocity_fraction > 0.0 && limits_.velocity_fraction <= 1.0)) {
    throw std::invalid_argument("CartesianVelocityController: limits.velocity_fraction must be in (0, 1], got " +
                                std::to_string(limits_.velocity_fraction));
  }
  lo_ = model.q_min().array() + limits_.joint_margin;
  hi_ = model.q_max().array() - limits_.joint_margin;
  vmax_ = model.qd_max() * limits_.velocity_fraction;
}

Status CartesianVelocityController::hold(const Eigen::Ref<const Eigen::VectorXd>& q) noexcept {
  const Status s = pid_.hold(q);
  if (s != Status::kOk) return s;
  qd_cmd_.setZero();
  twist_.setZero();
  tau_.setZero();
  status_ = Status::kOk;
  return s;
}

Status CartesianVelocityController::brake(const Eigen::Ref<const Eigen::VectorXd>& q,
                                          const Eigen::Ref<const Eigen::VectorXd>& qd, double T,
                                          Eigen::Ref<Eigen::VectorXd> tau) noexcept {
  qd_cmd_.setZero();
  twist_.setZero();
  velocity_limited_ = position_limited_ = false;
  const Status s = pid_.brake(q, qd, T, tau);
  if (tau.size() == tau_.size()) tau_ = tau;
  if (s != Status::kOk) ++rejected_;
  return status_ = s;
}

void CartesianVelocityController::reset(const Eigen::Ref<const Eigen::VectorXd>& q) {
  pid_.reset(q);
  qd_cmd_.setZero();
  twist_.setZero();
  tau_.setZero();
  status_ = Status::kOk;
}

Status CartesianVelocityController::update(const Eigen::Ref<const Eigen::VectorXd>& twist,
                                           const Eigen::Ref<const Eigen::VectorXd>& q,
                                           const Eigen::Ref<const Eigen::VectorXd>& qd,
                                           Eigen::Ref<Eigen::VectorXd> tau) noexcept {
  const int n = model_.n_joints();
  if (tau.size() != n) {
    ++rejected_;
    return status_ = Status::kBadShape;
  }
  tau.setZero();
  tau_.setZero();
  qd_cmd_.setZero();
  velocity_limited_ = position_limited_ = false;
  if (twist.size() != 6 || q.size() != n || qd.size() != n) {
    ++rejected_;
    return status_ = Status::kBadShape;
  }
  if (!q.allFinite() || !qd.allFinite()) {
    ++rejected_;
    return status_ = Status::kNonFinite;
  }
  Status s = Status::kOk;
  if (twist.allFinite()) {
    twist_ = twist;
    s = solver_.solve(twist_, q, qd_cmd_);
    if (s != Status::kOk) qd_cmd_.setZero();  // a failed solve commands no motion
  } else {
    // Non-finite commands never reach a motor: hold the pose with zero commanded velocity.
    twist_.setZero();
    s = Status::kNonFinite;
    ++rejected_;
  }
  if (limits_.enabled) {
    // Joint velocity limit (direction kept), then the joint position margins.
    double scale = 1.0;
    for (int i = 0; i < n; ++i)
      if (std::abs(qd_cmd_(i)) > vmax_(i)) scale = std::min(scale, vmax_(i) / std::abs(qd_cmd_(i)));
    if (scale < 1.0) {
      qd_cmd_ *= scale;
      velocity_limited_ = true;
    }
    for (int i = 0; i < n; ++i) {
      if ((q(i) <= lo_(i) && qd_cmd_(i) < 0.0) || (q(i) >= hi_(i) && qd_cmd_(i) > 0.0)) {
        qd_cmd_(i) = 0.0;
        position_limited_ = true;
      }
    }
  }
  pid_.update(qd_cmd_, q, qd, tau);
  tau_ = tau;
  return status_ = s;
}

}  // namespace psvf
