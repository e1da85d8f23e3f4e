#pragma once
/// \file rotations.hpp
/// Rotation vectors (axis·angle, rad) and unit quaternions. Eigen::Quaterniond stores its
/// coefficients as (x, y, z, w), the project's scalar-last convention. None of these allocate.
#include <Eigen/Geometry>

namespace psvf {

/// Rotation vector of a unit quaternion: axis·angle (rad), angle in [0, π].
/// q and −q give the same result; q need not be exactly normalised.
Eigen::Vector3d rotation_log(const Eigen::Quaterniond& q) noexcept;

/// Unit quaternion of a rotation vector r (axis·angle, rad); inverse of rotation_log for ‖r‖ ≤ π.
Eigen::Quaterniond rotation_exp(const Eigen::Vector3d& r) noexcept;

/// Orientation error log(q_target ⊗ q⁻¹): the rotation vector (rad, world frame) that turns the
/// orientation q into q_target.
Eigen::Vector3d orientation_error(const Eigen::Quaterniond& q_target,
                                  const Eigen::Quaterniond& q) noexcept;

/// Total rotation angle (rad, in [0, π]) between two orientations.
double rotation_angle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) noexcept;

/// Integrates a world-frame angular velocity ω (rad/s) over dt (s): exp(ω dt) ⊗ q, normalised.
Eigen::Quaterniond integrate_world(const Eigen::Quaterniond& q, const Eigen::Vector3d& omega,
                                   double dt) noexcept;

}  // namespace psvf
