#include "psvf/core/rotations.hpp"

#include <cmath>

#include "rotation_log_impl.hpp"

namespace psvf {

Eigen::Vector3d rotation_log(const Eigen::Quaterniond& q_in) noexcept {
  const double norm = q_in.coeffs().norm();
  if (!(norm > 0.0)) return Eigen::Vector3d::Zero();
  Eigen::Vector4d c = q_in.coeffs() / norm;  // x, y, z, w
  if (c[3] < 0.0) c = -c;                     // shortest rotation: angle in [0, π]
  const Eigen::Vector3d v = c.head<3>();
  return detail::rotation_log_factor(v.norm(), c[3]) * v;
}

Eigen::Quaterniond rotation_exp(const Eigen::Vector3d& r) noexcept {
  const double theta = r.norm();
  double k;  // sin(θ/2)/θ
  if (theta < 1e-8) {
    k = 0.5 - theta * theta / 48.0;
  } else {
    k = std::sin(0.5 * theta) / theta;
  }
  Eigen::Quaterniond q;
  q.coeffs() << k * r, std::cos(0.5 * theta);
  return q;
}

Eigen::Vector3d orientation_error(const Eigen::Quaterniond& q_target,
                                  const Eigen::Quaterniond& q) noexcept {
  return rotation_log(q_target.normalized() * q.normalized().conjugate());
}

double rotation_angle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) noexcept {
  const Eigen::Quaterniond d = a.normalized() * b.normalized().conjugate();
  return detail::quat_angle(d.vec().norm(), std::abs(d.w()));
}

Eigen::Quaterniond integrate_world(const Eigen::Quaterniond& q, const Eigen::Vector3d& omega,
                                   double dt) noexcept {
  return (rotation_exp(omega * dt) * q).normalized();
}

}  // namespace psvf
