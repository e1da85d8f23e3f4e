#pragma once
/// \file arm_sim.hpp
/// Rigid-body simulation of a serial arm from its URDF inertias: M(q) q̈ + C(q, q̇) q̇ + g(q) =
/// τ − B q̇ − F_c tanh(q̇ / v_f), integrated by linearly implicit (semi-implicit) Euler, joint limits
/// as inelastic hard stops.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>

#include "psvf/robot/robot_model.hpp"
#include "psvf/core/status.hpp"

namespace psvf {

/// Physical options of ArmSim. Empty vectors mean "from the URDF".
struct ArmSimOptions {
  Eigen::Vector3d gravity = Eigen::Vector3d(0, 0, -9.81);  ///< base frame, m/s²
  Eigen::VectorXd damping;   ///< viscous damping B (n), N·m·s/rad; empty: URDF <dynamics damping>
  Eigen::VectorXd friction;  ///< Coulomb friction F_c (n), N·m; empty: URDF <dynamics friction>
  Eigen::VectorXd armature;  ///< reflected rotor inertia (n), kg·m², added to diag(M); empty: URDF
  double friction_velocity = 0.01;  ///< v_f, rad/s: width of the tanh friction smoothing
  bool hard_stops = true;           ///< clamp q to [q_min, q_max] and stop motion into the limit
  bool clip_torque = true;          ///< clip the applied τ to ±tau_max (actuator saturation)
};

/// Forward dynamics of the arm. Each step(τ) of length dt:
///   b = C(q, q̇) q̇ + g(q)   (KDL recursive Newton–Euler with q̈ = 0),
///   M = M(q) (KDL ChainDynParam) + diag(armature),
///   D = B + diag(F_c / v_f · sech²(q̇ / v_f))   (friction linearised, treated implicitly),
///   (M + dt D) Δq̇ = dt (τ − b − B q̇ − F_c tanh(q̇ / v_f)),  q̇ ← q̇ + Δq̇,  q ← q + dt q̇,
/// then hard stops. Stable at 1–2 kHz for the WAM and DENSO models. step() never allocates or throws.
class ArmSim {
 public:
  /// \param model the arm (must outlive this). \param dt integration step, s (> 0; 0.0005–0.001 typical).
  /// The state starts at q = 0 clamped into the limits, q̇ = 0.
  /// \throws std::invalid_argument for a bad dt or option sizes, or a joint-space inertia (with the
  ///         armature) that is not positive definite at the start pose (links without <inertial>).
  explicit ArmSim(const RobotModel& model, double dt = 0.001, const ArmSimOptions& options = {});

  /// Sets the state. \param q (n) rad, \param qd (n) rad/s. \throws std::invalid_argument on bad input.
  void set_state(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd);

  /// Advances one step dt with joint torques τ (n), N·m (held over the step).
  /// \return kOk; kBadShape / kNonFinite (state unchanged): a wrong size, a non-finite τ, or a step
  ///         that would give a non-finite state (singular inertia at this pose).
  Status step(const Eigen::Ref<const Eigen::VectorXd>& tau) noexcept;

  /// Joint positions q (n), rad.
  const Eigen::VectorXd& q() const noexcept { return q_; }
  /// Joint velocities q̇ (n), rad/s.
  const Eigen::VectorXd& qd() const noexcept { return qd_; }
  /// Joint accelerations of the last step (n), rad/s².
  const Eigen::VectorXd& qdd() const noexcept { return qdd_; }
  /// Applied (clipped) torques of the last step (n), N·m.
  const Eigen::VectorXd& applied_torque() const noexcept { return tau_; }
  /// Simulated time, s.
  double time() const noexcept { return time_; }
  double dt() const noexcept { return dt_; }
  /// Number of joints that touched a hard stop at the last step.
  int stops_hit() const noexcept { return stops_hit_; }
  const ArmSimOptions& options() const noexcept { return opt_; }
  const RobotModel& model() const noexcept { return model_; }

 private:
  const RobotModel& model_;
  double dt_;
  ArmSimOptions opt_;
  int n_;
  KDL::ChainDynParam dyn_;
  KDL::ChainIdSolver_RNE rne_;
  KDL::JntArray kq_, kqd_, kzero_, kbias_;
  KDL::Wrenches wrenches_;
  KDL::JntSpaceInertiaMatrix M_;
  Eigen::MatrixXd A_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::VectorXd q_, qd_, qdd_, tau_, rhs_;
  double time_ = 0.0;
  int stops_hit_ = 0;
};

}  // namespace psvf
