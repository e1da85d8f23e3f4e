#pragma once
/// \file joint_pid.hpp
/// Joint-space PID with a setpoint integrated from a commanded joint velocity, integral anti-windup,
/// torque limits and model-based gravity compensation (KDL ChainDynParam, i.e. recursive Newton–Euler).
#include <Eigen/Core>
#include <kdl/chaindynparam.hpp>
#include <kdl/jntarray.hpp>

#include "psvf/robot_model.hpp"
#include "psvf/status.hpp"

namespace psvf {

/// Per-joint PID gains (each n entries).
struct JointPidGains {
  Eigen::VectorXd kp;       ///< proportional, N·m/rad
  Eigen::VectorXd ki;       ///< integral, N·m/(rad·s)
  Eigen::VectorXd kd;       ///< derivative (on the velocity error), N·m·s/rad
  Eigen::VectorXd i_limit;  ///< bound on |integral term|, N·m (anti-windup)

  /// Gains that make each joint, seen as a single inertia, a critically damped (damping_ratio = 1)
  /// second-order system of the given bandwidth: kp = I ω², kd = 2 ζ I ω, ki = kp ω / 10, where I is
  /// the largest diagonal entry of the joint-space inertia matrix over a fixed set of configurations
  /// within the joint limits. i_limit is 10 % of the model's torque limit.
  /// \param bandwidth_hz ω / 2π, Hz (> 0). \param damping_ratio ζ (> 0).
  static JointPidGains from_model(const RobotModel& model, double bandwidth_hz = 8.0, double damping_ratio = 1.0);
};

/// Joint PID at a fixed rate (the WAM's own loop runs at 500 Hz). Each update():
///   qd_ref = qd_cmd (zero for joints whose setpoint sits at a position limit),
///   q_ref ← clamp(q_ref + qd_ref·dt, q_min, q_max), kept within max_tracking_error of q,
///   e = q_ref − q,  ė = qd_ref − qd,
///   τ = g(q) + kp e + kd ė + I,  I ← clamp(I + ki e dt, ±i_limit) unless τ saturates in the
///   direction of e (conditional integration), τ ← clamp(τ, ±tau_max).
/// update() never allocates or throws.
class JointPid {
 public:
  /// \param model the arm (must outlive this). \param gains per-joint gains (n each, ≥ 0).
  /// \param dt control period, s (> 0). \param gravity_compensation add g(q) from the URDF inertias.
  /// \param gravity gravity vector in the base frame, m/s².
  /// \throws std::invalid_argument for wrong gain sizes or negative/non-finite values.
  JointPid(const RobotModel& model, const JointPidGains& gains, double dt = 0.002,
           bool gravity_compensation = true, const Eigen::Vector3d& gravity = Eigen::Vector3d(0, 0, -9.81));

  /// Sets the setpoint to q and clears the integral. \throws std::invalid_argument on a bad q.
  void reset(const Eigen::Ref<const Eigen::VectorXd>& q);

  /// One control period. \param qd_cmd (n) commanded joint velocity, rad/s. \param q, qd (n) measured
  /// joint positions (rad) and velocities (rad/s). \param[out] tau (n) joint torques, N·m.
  /// The first call after construction starts the setpoint at q.
  /// \return kOk; kBadShape / kNonFinite (q or qd non-finite: tau = 0; qd_cmd non-finite: the setpoint
  ///         is held (qd_ref = 0) and the holding torque is returned).
  Status update(const Eigen::Ref<const Eigen::VectorXd>& qd_cmd, const Eigen::Ref<const Eigen::VectorXd>& q,
                const Eigen::Ref<const Eigen::VectorXd>& qd, Eigen::Ref<Eigen::VectorXd> tau) noexcept;

  /// Gravity torques g(q) (n), N·m, written to `g`. \return kBadShape / kNonFinite as update().
  Status gravity_torque(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> g) noexcept;

  /// Joint position setpoint q_ref (n), rad.
  const Eigen::VectorXd& setpoint() const noexcept { return q_ref_; }
  /// Joint velocity reference of the last update (n), rad/s.
  const Eigen::VectorXd& velocity_setpoint() const noexcept { return qd_ref_; }
  /// Integral term I (n), N·m.
  const Eigen::VectorXd& integral() const noexcept { return integral_; }
  /// Gravity torque of the last update (n), N·m.
  const Eigen::VectorXd& last_gravity() const noexcept { return g_; }
  /// Whether each joint's torque was clipped at the last update.
  const Eigen::Array<bool, Eigen::Dynamic, 1>& saturated() const noexcept { return saturated_; }
  const JointPidGains& gains() const noexcept { return gains_; }
  /// Replaces the gains (same validation as the constructor).
  void set_gains(const JointPidGains& gains);
  double dt() const noexcept { return dt_; }
  /// Largest |q_ref − q| kept, rad (default 0.3); the setpoint is pulled back when the arm lags.
  double max_tracking_error = 0.3;
  bool gravity_compensation() const noexcept { return gravity_compensation_; }
  const RobotModel& model() const noexcept { return model_; }

 private:
  const RobotModel& model_;
  JointPidGains gains_;
  double dt_;
  bool gravity_compensation_;
  int n_;
  bool started_ = false;
  KDL::ChainDynParam dyn_;
  KDL::JntArray kq_, kg_;
  Eigen::VectorXd q_ref_, qd_ref_, integral_, g_;
  Eigen::Array<bool, Eigen::Dynamic, 1> saturated_;
};

}  // namespace psvf
