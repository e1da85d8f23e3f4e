#pragma once
/// \file validate.hpp
/// Field checks applied to every received message before it is used: non-finite or
/// out-of-range values are rejected (the Bus counts them), never clamped into use.
#include <Eigen/Dense>

#include "psvf/bus/bus.hpp"

namespace psvf::bus {

/// True if all `n` values are finite.
bool all_finite(const double* x, std::size_t n) noexcept;
template <class V>
bool all_finite(const V& v) noexcept {
  return all_finite(v.data(), v.size());
}

/// Largest speeds a twist may ask for (a sender asking for more is faulty, not fast).
struct TwistLimits {
  double max_linear = 0.5;   ///< |v| of [vx vy vz], m/s
  double max_angular = 2.0;  ///< |ω| of [wx wy wz], rad/s
};

/// φ and v finite, ‖v_lin‖ ≤ max_linear, ‖v_ang‖ ≤ max_angular, seq ≥ 0.
Reject validate(const psvf_lcm::twist_cmd_t& m, const TwistLimits& lim) noexcept;
/// num_joints == n, every array of length n and finite, positions within [q_min − margin,
/// q_max + margin] (rad), velocities within ±(qd_max · 3) (rad/s).
Reject validate(const psvf_lcm::joint_state_t& m, const Eigen::VectorXd& q_min, const Eigen::VectorXd& q_max,
                const Eigen::VectorXd& qd_max, double margin = 0.2) noexcept;
/// num_joints == n, arrays of length n, finite, |torque| ≤ tau_max (N·m, tiny tolerance).
Reject validate(const psvf_lcm::joint_command_t& m, const Eigen::VectorXd& tau_max) noexcept;
/// Arrays consistent, axes finite and within [-1, 1].
Reject validate(const psvf_lcm::gamepad_t& m) noexcept;
/// Position finite with |p| ≤ max_distance (m), quaternion finite with |‖q‖ − 1| ≤ 1e-3.
Reject validate(const psvf_lcm::pose_t& m, double max_distance = 10.0) noexcept;
/// Counts within capacity, points finite, quaternions finite and unit (±1e-3), c_τ in [0, 1],
/// a known method.
Reject validate(const psvf_lcm::target_set_t& m, int max_points, int max_orientations) noexcept;
/// c_τ finite in [0, 1], known event and method.
Reject validate(const psvf_lcm::trial_event_t& m) noexcept;

}  // namespace psvf::bus
