// CartesianVelocityController: TwistSolver + JointPid.
#include "psvf/cartesian_velocity_controller.hpp"

namespace psvf {

CartesianVelocityController::CartesianVelocityController(const RobotModel& model, const JointPidGains& gains,
                                                         const std::string& frame,
                                                         const TwistSolverOptions& solver_options,
                                                         const JointPidOptions& pid_options)
    : model_(model),
      solver_(model, frame, solver_options),
      pid_(model, gains, pid_options),
      qd_cmd_(Eigen::VectorXd::Zero(model.n_joints())),
      tau_(Eigen::VectorXd::Zero(model.n_joints())) {}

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
  } else {
    // Non-finite commands never reach a motor: hold the pose with zero commanded velocity.
    twist_.setZero();
    s = Status::kNonFinite;
    ++rejected_;
  }
  pid_.update(qd_cmd_, q, qd, tau);
  tau_ = tau;
  return status_ = s;
}

}  // namespace psvf
