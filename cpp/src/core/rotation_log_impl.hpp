#pragma once
// The rotation logarithm of a quaternion of any non-zero length, inline for the per-column loops
// of the fixture generators.
#include <cmath>

#include <Eigen/Geometry>

namespace psvf::detail {

/// Rotation vector (axis·angle, rad, angle in [0, π]) of the rotation of d/‖d‖, zero for d = 0.
/// Equal to rotation_log(d) without normalising d: the angle 2·atan2(‖vec‖, |w|) and the axis
/// vec/‖vec‖ do not depend on the length of d, so neither the product of a target quaternion
/// with the inverse palm orientation nor its factors need a normalisation.
inline Eigen::Vector3d rotation_log_any_length(const Eigen::Quaterniond& d) noexcept {
  const Eigen::Vector3d v = d.w() < 0.0 ? Eigen::Vector3d(-d.vec()) : Eigen::Vector3d(d.vec());
  const double w = std::abs(d.w());
  const double s = v.norm();
  if (s < 1e-8 * w) {  // angle < 2e-8 rad: angle / s by its series in x = s / w
    const double x = s / w;
    return (2.0 / w * (1.0 - x * x / 3.0)) * v;
  }
  if (!(s > 0.0)) return Eigen::Vector3d::Zero();  // d = 0
  return (2.0 * std::atan2(s, w) / s) * v;
}

}  // namespace psvf::detail
