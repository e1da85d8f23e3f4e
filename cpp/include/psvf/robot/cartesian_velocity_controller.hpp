#pragma once
/// \file cartesian_velocity_controller.hpp
/// Twist in, joint torques out: TwistSolver (twist → commanded joint velocity) followed by JointPid
/// (setpoint integrated from it, PID + gravity compensation) — the WAM's low-level loop at 500 Hz.
#include <string>

#include <Eigen/Core>

#include "psvf/robot/joint_pid.hpp"
#include "psvf/robot/robot_model.hpp"
#include "psvf/core/status.hpp"
#include "psvf/robot/twist_solver.hpp"

namespace psvf {

/// Extra joint limiting of CartesianVelocityController (off by default: the in-process pipeline
/// relies on TwistSolver's own limits; the distributed controller turns it on).
struct CartesianLimitOptions {
  bool enabled = false;       ///< apply the two rules below after the twist solver
  /// Joint velocity commands toward a position limit are zeroed once the joint is within this of
  /// it, rad (≥ 0).
  double joint_margin = 0.05;
  /// The commanded joint velocity is scaled down (direction kept) to at most this fraction of
  /// qd_max, (0, 1].
  double velocity_fraction = 1.0;
};

/// Cartesian velocity controller of one frame (default: the tip, the WAM's palm).
/// Each update(): TwistSolver → (optional extra limits) → JointPid, whose options select gravity
/// compensation, feedforward and inertia-scheduled gains. update() never allocates or throws; its state (commanded joint velocity, joint setpoint, solver
/// diagnostics) is readable after every call.
class CartesianVelocityController {
 public:
  /// \param model the arm (must outlive this). \param gains joint PID gains (n each).
  /// \param frame controlled frame (default: tip). \param solver_options TwistSolver tuning.
  /// \param pid_options control period (WAM: 0.002 s), gravity compensation, feedforward, filter.
  /// \param limits extra joint margin / velocity limiting (off by default).
  /// \throws std::invalid_argument for an unknown frame or bad gains/options.
  CartesianVelocityController(const RobotModel& model, const JointPidGains& gains, const std::string& frame = "",
                              const TwistSolverOptions& solver_options = {}, const JointPidOptions& pid_options = {},
                              const CartesianLimitOptions& limits = {});

  /// One control period. \param twist (6) commanded [v; ω] of the frame, m/s and rad/s, base frame.
  /// \param q (n) measured joint positions, rad. \param qd (n) measured joint velocities, rad/s.
  /// \param[out] tau (n) joint torques, N·m.
  /// \return kOk; kNonFinite for a non-finite twist (zero velocity commanded, pose held, holding torque
  ///         returned) or non-finite q/qd (tau = 0); kBadShape for wrong sizes (tau = 0).
  Status update(const Eigen::Ref<const Eigen::VectorXd>& twist, const Eigen::Ref<const Eigen::VectorXd>& q,
                const Eigen::Ref<const Eigen::VectorXd>& qd, Eigen::Ref<Eigen::VectorXd> tau) noexcept;

  /// Holds the pose q: setpoint = q, integral cleared, command zeroed. \throws std::invalid_argument.
  void reset(const Eigen::Ref<const Eigen::VectorXd>& q);

  /// As reset() for the per-tick path: never throws, returns kBadShape / kNonFinite for a bad q.
  Status hold(const Eigen::Ref<const Eigen::VectorXd>& q) noexcept;

  /// Stopping: zero command, τ = g(q) − (M(q) + armature) q̇ / T clipped to ±tau_max (JointPid::brake),
  /// setpoint held at q. \param T time constant of the velocity decay, s. \param[out] tau (n), N·m.
  /// \return as JointPid::brake (kBadShape / kNonFinite: tau = 0). Never allocates or throws.
  Status brake(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd, double T,
               Eigen::Ref<Eigen::VectorXd> tau) noexcept;

  /// Whether the last update scaled the command down to the velocity limit (limits enabled).
  bool velocity_limited() const noexcept { return velocity_limited_; }
  /// Whether the last update zeroed some joint's command at the joint margin (limits enabled).
  bool position_limited() const noexcept { return position_limited_; }
  const CartesianLimitOptions& limits() const noexcept { return limits_; }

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
  CartesianLimitOptions limits_;
  Eigen::VectorXd qd_cmd_, tau_, lo_, hi_, vmax_;
  bool velocity_limited_ = false, position_limited_ = false;
  Eigen::Matrix<double, 6, 1> twist_ = Eigen::Matrix<double, 6, 1>::Zero();
  Status status_ = Status::kOk;
  long rejected_ = 0;
};

}  // namespace psvf
