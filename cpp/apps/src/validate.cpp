#include "psvf/bus/validate.hpp"

#include <cmath>

namespace psvf::bus {

bool all_finite(const double* x, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(x[i])) return false;
  return true;
}

namespace {
double norm3(const double* x) { return std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]); }
bool unit_quat(const double* q) {
  double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  return std::abs(n - 1.0) <= 1e-3;
}
}  // namespace

Reject validate(const psvf_lcm::twist_cmd_t& m, const TwistLimits& lim) noexcept {
  if (!all_finite(m.phi, 6) || !all_finite(m.v, 6)) return Reject::kNonFinite;
  if (m.seq < 0) return Reject::kOutOfRange;
  if (norm3(m.v) > lim.max_linear || norm3(m.v + 3) > lim.max_angular) return Reject::kOutOfRange;
  return Reject::kNone;
}

Reject validate(const psvf_lcm::joint_state_t& m, const Eigen::VectorXd& q_min, const Eigen::VectorXd& q_max,
                const Eigen::VectorXd& qd_max, double margin) noexcept {
  const auto n = static_cast<std::size_t>(q_min.size());
  if (m.num_joints < 0 || static_cast<std::size_t>(m.num_joints) != n || m.position.size() != n ||
      m.velocity.size() != n || m.effort.size() != n)
    return Reject::kOutOfRange;
  if (!all_finite(m.position) || !all_finite(m.velocity) || !all_finite(m.effort)) return Reject::kNonFinite;
  for (std::size_t i = 0; i < n; ++i) {
    if (m.position[i] < q_min[i] - margin || m.position[i] > q_max[i] + margin) return Reject::kOutOfRange;
    if (std::abs(m.velocity[i]) > 3.0 * qd_max[i]) return Reject::kOutOfRange;
  }
  return Reject::kNone;
}

Reject validate(const psvf_lcm::joint_command_t& m, const Eigen::VectorXd& tau_max) noexcept {
  const auto n = static_cast<std::size_t>(tau_max.size());
  if (m.num_joints < 0 || static_cast<std::size_t>(m.num_joints) != n || m.torque.size() != n ||
      m.position_desired.size() != n || m.velocity_desired.size() != n)
    return Reject::kOutOfRange;
  if (!all_finite(m.torque) || !all_finite(m.position_desired) || !all_finite(m.velocity_desired))
    return Reject::kNonFinite;
  for (std::size_t i = 0; i < n; ++i)
    if (std::abs(m.torque[i]) > tau_max[i] * (1.0 + 1e-9)) return Reject::kOutOfRange;
  return Reject::kNone;
}

Reject validate(const psvf_lcm::gamepad_t& m) noexcept {
  if (m.num_axes < 0 || m.axes.size() != static_cast<std::size_t>(m.num_axes) || m.num_buttons < 0 ||
      m.buttons.size() != static_cast<std::size_t>(m.num_buttons))
    return Reject::kOutOfRange;
  if (!all_finite(m.axes)) return Reject::kNonFinite;
  for (double a : m.axes)
    if (a < -1.0 - 1e-9 || a > 1.0 + 1e-9) return Reject::kOutOfRange;
  return Reject::kNone;
}

Reject validate(const psvf_lcm::pose_t& m, double max_distance) noexcept {
  if (!all_finite(m.position, 3) || !all_finite(m.orientation, 4)) return Reject::kNonFinite;
  if (norm3(m.position) > max_distance || !unit_quat(m.orientation)) return Reject::kOutOfRange;
  return Reject::kNone;
}

namespace {
// Rows of points (3 finite entries) or of quaternions (4 finite entries, unit length).
Reject rows_ok(const std::vector<std::vector<double>>& rows, bool quaternions) noexcept {
  for (const auto& r : rows) {
    if (r.size() != (quaternions ? 4u : 3u)) return Reject::kOutOfRange;
    if (!all_finite(r)) return Reject::kNonFinite;
    if (quaternions && !unit_quat(r.data())) return Reject::kOutOfRange;
  }
  return Reject::kNone;
}
}  // namespace

Reject validate(const psvf_lcm::target_set_t& m, int max_points, int max_orientations) noexcept {
  if (m.num_points < 0 || m.num_points > max_points || m.num_orientations < 0 ||
      m.num_orientations > max_orientations || m.points.size() != static_cast<std::size_t>(m.num_points) ||
      m.orientations.size() != static_cast<std::size_t>(m.num_orientations))
    return Reject::kOutOfRange;
  if (!all_finite(m.c_tau, 6)) return Reject::kNonFinite;
  for (double c : m.c_tau)
    if (c < 0.0 || c > 1.0) return Reject::kOutOfRange;
  if (m.method != psvf_lcm::fixture_vectors_t::METHOD_GREEDY && m.method != psvf_lcm::fixture_vectors_t::METHOD_CONE)
    return Reject::kOutOfRange;
  if (Reject r = rows_ok(m.points, false); r != Reject::kNone) return r;
  if (Reject r = rows_ok(m.orientations, true); r != Reject::kNone) return r;
  // the scene's goals and the law's parameters
  if (m.num_goals < 0 || m.num_goal_poses < 0 || m.num_params < 0 ||
      m.goal_sizes.size() != static_cast<std::size_t>(m.num_goals) ||
      m.goal_positions.size() != static_cast<std::size_t>(m.num_goal_poses) ||
      m.goal_orientations.size() != static_cast<std::size_t>(m.num_goal_poses) ||
      m.param_names.size() != static_cast<std::size_t>(m.num_params) ||
      m.param_values.size() != static_cast<std::size_t>(m.num_params))
    return Reject::kOutOfRange;
  if (m.law.empty() != (m.num_goals == 0)) return Reject::kOutOfRange;  // a law needs goals, goals a law
  int64_t total = 0;
  for (int32_t k : m.goal_sizes) {
    if (k < 1) return Reject::kOutOfRange;
    total += k;
  }
  if (total != m.num_goal_poses) return Reject::kOutOfRange;
  if (Reject r = rows_ok(m.goal_positions, false); r != Reject::kNone) return r;
  if (Reject r = rows_ok(m.goal_orientations, true); r != Reject::kNone) return r;
  if (!all_finite(m.param_values)) return Reject::kNonFinite;
  return Reject::kNone;
}

Reject validate(const psvf_lcm::trial_event_t& m) noexcept {
  if (!all_finite(m.c_tau, 6) || !std::isfinite(m.duration)) return Reject::kNonFinite;
  for (double c : m.c_tau)
    if (c < 0.0 || c > 1.0) return Reject::kOutOfRange;
  if (m.event != psvf_lcm::trial_event_t::START && m.event != psvf_lcm::trial_event_t::END) return Reject::kOutOfRange;
  if (m.method != psvf_lcm::fixture_vectors_t::METHOD_GREEDY && m.method != psvf_lcm::fixture_vectors_t::METHOD_CONE)
    return Reject::kOutOfRange;
  return Reject::kNone;
}

}  // namespace psvf::bus
