#pragma once
/// \file joint_pid.hpp
/// Joint-space PID with a setpoint integrated from a commanded joint velocity, integral anti-windup,
/// torque limits and model-based gravity compensation plus inverse-dynamics feedforward (KDL recursive
/// Newton–Euler).
#include <Eigen/Core>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>


#include "psvf/robot/robot_model.hpp"
#include "psvf/core/status.hpp"

namespace psvf {

/// Per-joint PID gains (each n entries).
struct JointPidGains {
  Eigen::VectorXd kp;       ///< proportional, N·m/rad
  Eigen::VectorXd ki;       ///< integral, N·m/(rad·s)
  Eigen::VectorXd kd;       ///< derivative (on the velocity error), N·m·s/rad
  Eigen::VectorXd i_limit;  ///< bound on |integral term|, N·m (anti-windup)

  /// Gains that make each joint, seen as a single inertia I, a second-order system of bandwidth ω and
  /// damping ratio ζ: kp = I ω², kd = 2 ζ I ω, ki = kp ω / 10, where I is the median over 65 fixed
  /// (seeded) configurations within the joint limits of the diagonal entry of the joint-space inertia
  /// plus the joint's armature. i_limit is 10 % of the model's torque limit. The WAM default (5 Hz) keeps
  /// the 500 Hz loop stable over the workspace (largest eigenvalue of dt·M(q)⁻¹K_d about 0.75 at
  /// worst over 300 random configurations, against 2 for instability of the explicit update).
  /// \param bandwidth_hz ω / 2π, Hz (> 0). \param damping_ratio ζ (> 0).
  static JointPidGains from_model(const RobotModel& model, double bandwidth_hz = 5.0, double damping_ratio = 1.0);
};

/// Options of JointPid.
struct JointPidOptions {
  double dt = 0.002;                 ///< control period, s (the WAM's loop: 500 Hz)
  bool gravity_compensation = true;  ///< add g(q) from the URDF inertias
  /// Add the inverse-dynamics torque of the velocity reference, M(q) q̈_ref + C(q, q̇_ref) q̇_ref
  /// (+ armature · q̈_ref), so that all joints follow the reference together instead of each at the
  /// pace of its own feedback loop.
  bool feedforward = true;
  /// With feedforward: also add the model's joint friction at the reference velocity,
  /// B q̇_ref + F_c tanh(q̇_ref / friction_velocity) (URDF <dynamics damping friction>).
  bool friction_feedforward = true;
  double friction_velocity = 0.01;  ///< rad/s, smoothing of the Coulomb term (as in ArmSim)
  /// τ_f, s: first-order filter of the commanded joint velocity that gives the reference a finite
  /// acceleration (0: no filter and no acceleration feedforward).
  double reference_time_constant = 0.01;
  Eigen::Vector3d gravity = Eigen::Vector3d(0, 0, -9.81);  ///< base frame, m/s²
  double max_tracking_error = 0.3;   ///< largest |q_ref − q| kept, rad
  /// Inertia-scheduled gains (0: off, the gains stay as given). When > 0, ω = 2π·this (Hz) and every
  /// update()/brake() first recomputes, from the diagonal of M(q) plus armature (I_i, kg·m²),
  /// kp = I_i ω², kd = 2 ζ I_i ω, ki = kp ω / 10 (i_limit kept), so each joint keeps this bandwidth at
  /// every pose; computed in place, without allocation or validation. If some I_i is not finite and
  /// > 0 the previous gains are kept. The distributed controller (psvf-wam-control) turns this on.
  double scheduled_bandwidth_hz = 0.0;
  double scheduled_damping_ratio = 1.0;  ///< ζ of the scheduled gains (> 0)
};

/// Joint PID at a fixed rate (the WAM's own loop runs at 500 Hz). Each update():
///   q̇_ref ← q̇_ref + dt/(τ_f + dt) (q̇_cmd − q̇_ref),  q̈_ref = Δq̇_ref / dt
///     (q̇_ref = 0 for joints whose setpoint sits at a position limit),
///   q_ref ← clamp(q_ref + q̇_ref dt, q_min, q_max), kept within max_tracking_error of q,
///   e = q_ref − q,  ė = q̇_ref − q̇,
///   τ = ID(q, q̇_ref, q̈_ref) + kp e + kd ė + I,
///     ID = g(q) [+ M q̈_ref + C q̇_ref + armature q̈_ref [+ B q̇_ref + F_c tanh(q̇_ref / v_f)]],
///   I ← clamp(I + ki e dt, ±i_limit) unless τ saturates in the direction of e (conditional
///   integration),  τ ← clamp(τ, ±tau_max).
/// update() never allocates or throws.
class JointPid {
 public:
  /// \param model the arm (must outlive this). \param gains per-joint gains (n each, ≥ 0).
  /// \param options period, gravity compensation, feedforward, reference filter.
  /// \throws std::invalid_argument for wrong gain sizes, negative/non-finite values or a bad dt.
  JointPid(const RobotModel& model, const JointPidGains& gains, const JointPidOptions& options = {});

  /// Sets the setpoint to q and clears the integral. \throws std::invalid_argument on a bad q.
  void reset(const Eigen::Ref<const Eigen::VectorXd>& q);

  /// One control period. \param qd_cmd (n) commanded joint velocity, rad/s. \param q, qd (n) measured
  /// joint positions (rad) and velocities (rad/s). \param[out] tau (n) joint torques, N·m.
  /// The first call after construction starts the setpoint at q.
  /// \return kOk; kBadShape / kNonFinite (q or qd non-finite: tau = 0; qd_cmd non-finite: it is taken
  ///         as a zero command, so q̇_ref decays to 0 through the reference filter (time constant τ_f)
  ///         and the setpoint comes to rest within about |q̇_ref|·τ_f; that torque is returned).
  Status update(const Eigen::Ref<const Eigen::VectorXd>& qd_cmd, const Eigen::Ref<const Eigen::VectorXd>& q,
                const Eigen::Ref<const Eigen::VectorXd>& qd, Eigen::Ref<Eigen::VectorXd> tau) noexcept;

  /// Braking law: τ = g(q) − (M(q) + armature) q̇ / T, clipped to ±tau_max (saturated() set), so the
  /// joint velocities decay with time constant T; the setpoint is then held at q (hold()).
  /// Reschedules the gains first if scheduled_bandwidth_hz > 0. \param T time constant, s (> 0).
  /// \return kOk; kBadShape / kNonFinite (bad q, qd or T: tau = 0). Never allocates or throws.
  Status brake(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd, double T,
               Eigen::Ref<Eigen::VectorXd> tau) noexcept;

  /// Holds the pose q as reset() does (setpoint = q clipped to the limits, reference and integral
  /// cleared), without validation: returns kBadShape / kNonFinite instead of throwing (state kept).
  Status hold(const Eigen::Ref<const Eigen::VectorXd>& q) noexcept;

  /// Joint-space inertia M(q) + diag(armature) (n×n), kg·m², of the last scheduled update or brake().
  const Eigen::MatrixXd& mass_matrix() const noexcept { return mass_.data; }

  /// Gravity torques g(q) (n), N·m, written to `g`. \return kBadShape / kNonFinite as update().
  Status gravity_torque(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> g) noexcept;

  /// Joint position setpoint q_ref (n), rad.
  const Eigen::VectorXd& setpoint() const noexcept { return q_ref_; }
  /// Joint velocity reference of the last update (n), rad/s.
  const Eigen::VectorXd& velocity_setpoint() const noexcept { return qd_ref_; }
  /// Joint acceleration reference of the last update (n), rad/s².
  const Eigen::VectorXd& acceleration_setpoint() const noexcept { return qdd_ref_; }
  /// Model torque of the last update (n), N·m: g(q), plus the inverse-dynamics feedforward if enabled.
  const Eigen::VectorXd& last_model_torque() const noexcept { return g_; }
  /// Integral term I (n), N·m.
  const Eigen::VectorXd& integral() const noexcept { return integral_; }
  /// Whether each joint's torque was clipped at the last update.
  const Eigen::Array<bool, Eigen::Dynamic, 1>& saturated() const noexcept { return saturated_; }
  const JointPidGains& gains() const noexcept { return gains_; }
  /// Replaces the gains (same validation as the constructor; may throw: not for the per-tick path,
  /// where scheduled_bandwidth_hz does the rescheduling).
  void set_gains(const JointPidGains& gains);
  double dt() const noexcept { return opt_.dt; }
  const JointPidOptions& options() const noexcept { return opt_; }
  const RobotModel& model() const noexcept { return model_; }

 private:
  const RobotModel& model_;
  JointPidGains gains_;
  JointPidOptions opt_;
  int n_;
  bool started_ = false;
  KDL::ChainIdSolver_RNE rne_;          // with the configured gravity (or none)
  KDL::ChainIdSolver_RNE rne_gravity_;  // always with gravity, for gravity_torque()
  KDL::JntArray kq_, kqd_, kqdd_, kzero_, kout_;
  KDL::Wrenches wrenches_;
  KDL::ChainDynParam dyn_;  // for M(q) (scheduled gains, brake())
  KDL::JntSpaceInertiaMatrix mass_;
  bool schedule(const Eigen::Ref<const Eigen::VectorXd>& q) noexcept;  // M(q) → mass_ (+ gains)
  Eigen::VectorXd q_ref_, qd_ref_, qdd_ref_, integral_, g_;
  Eigen::Array<bool, Eigen::Dynamic, 1> saturated_;
};

}  // namespace psvf
