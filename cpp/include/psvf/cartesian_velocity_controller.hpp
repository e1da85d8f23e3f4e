#pragma once
/// \file cartesian_velocity_controller.hpp
/// Twist in, joint torques out: TwistSolver (twist → commanded joint velocity) followed by JointPid
/// (setpoint integrated from it, PID + gravity compensation) — the WAM's low-level loop at 500 Hz.
#include <string>

#include <Eigen/Core>

#include "psvf/joint_pid.hpp"
#include "psvf/robot_model.hpp"
#include "psvf/status.hpp"
#include "psvf/twist_solver.hpp"

namespace psvf {

/// Cartesian velocity controller of one frame (default: the tip, the WAM's palm).
/// update() never allocates or throws; its state (commanded joint velocity, joint setpoint, solver
/// diagnostics) is readable after every call.
class CartesianVelocityController {
 public:
  /// \param model the arm (must outlive this). \param gains joint PID gains (n each).
  /// \param frame controlled frame (default: tip). \param solver_options TwistSolver tuning.
  /// \param pid_options control period (WAM: 0.002 s), gravity compensation, feedforward, filter.
  /// \throws std::invalid_argument for an unknown frame or bad gains/options.
  CartesianVelocityController(const RobotModel& model, const JointPidGains& gains, const std::string& frame = "",
                              const TwistSolverOptions& solver_options = {}, const JointPidOptions& pid_options = {});

  /// One control period. \param twist (6) commanded [v; ω] of the frame, m/s and rad/s, base frame.
  /// \param q (n) measured joint positions, rad. \param qd (n) measured joint velocities, rad/s.
  /// \param[out] tau (n) joint torques, N·m.
  /// \return kOk; kNonFinite for a non-finite twist (zero velocity commanded, pose held, holding torque
  ///         returned) or non-finite q/qd (tau = 0); kBadShape for wrong sizes (tau = 0).
  Status update(const Eigen::Ref<const Eigen::VectorXd>& twist, const Eigen::Ref<const Eigen::VectorXd>& q,
                const Eigen::Ref<const Eigen::VectorXd>& qd, Eigen::Ref<Eigen::VectorXd> tau) noexcept;

  /// Holds the pose q: setpoint = q, integral cleared, command zeroed. \throws std::invalid_argument.
  void reset(const Eigen::Ref<const Eigen::VectorXd>& q);

  /// Commanded joint velocity of the last update (n), rad/s (output of the twist solver).
  const Eigen::VectorXd& qd_command() const noexcept { return qd_cmd_; }
  /// Joint position setpoint (n), rad.
  const Eigen::VectorXd& setpoint() const noexcept { return pid_.setpoint(); }
  /// Twist of the last valid update (6), m/s and rad/s (zero after a rejected one).
  const Eigen::Matrix<double, 6, 1>& twist_command() const noexcept { return twist_; }
  /// Torque of the last update (n), N·m.
  const Eigen::VectorXd& torque() const noexcept { return tau_; }
  /// Status of the last update.
  Status last_status() const noexcept { return status_; }
  /// Number of updates rejected (non-finite or wrong-size input) since construction.
  long rejected_count() const noexcept { return rejected_; }
  TwistSolver& solver() noexcept { return solver_; }
  const TwistSolver& solver() const noexcept { return solver_; }
  JointPid& pid() noexcept { return pid_; }
  const JointPid& pid() const noexcept { return pid_; }
  double dt() const noexcept { return pid_.dt(); }
  const RobotModel& model() const noexcept { return model_; }

 private:
  const RobotModel& model_;
  TwistSolver solver_;
  JointPid pid_;
  Eigen::VectorXd qd_cmd_, tau_;
  Eigen::Matrix<double, 6, 1> twist_ = Eigen::Matrix<double, 6, 1>::Zero();
  Status status_ = Status::kOk;
  long rejected_ = 0;
};

}  // namespace psvf
