#include "psvf/sim/palm_plant.hpp"

#include <cmath>
#include <stdexcept>

#include "psvf/core/rotations.hpp"

namespace psvf::sim {

KinematicPalm::KinematicPalm(double lag) : lag_(lag) {
  if (!(lag >= 0.0) || !std::isfinite(lag)) {
    throw std::invalid_argument("KinematicPalm: lag must be finite and >= 0, got " + std::to_string(lag));
  }
}

bool KinematicPalm::move_to(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  if (!p.allFinite() || !q.coeffs().allFinite() || q.norm() < 1e-12) return false;
  p_ = p;
  q_ = q.normalized();
  vel_.setZero();
  joints_.head<3>() = p_;
  joints_.tail<3>() = rotation_log(q_);
  joint_vel_.setZero();
  return true;
}

Status KinematicPalm::step(const Twist& twist, double dt) noexcept {
  if (!twist.allFinite() || !std::isfinite(dt)) return Status::kNonFinite;
  const double alpha = lag_ > 0.0 ? 1.0 - std::exp(-dt / lag_) : 1.0;
  vel_ += alpha * (twist - vel_);
  p_ += vel_.head<3>() * dt;
  q_ = integrate_world(q_, vel_.tail<3>(), dt);
  joints_.head<3>() = p_;
  joints_.tail<3>() = rotation_log(q_);
  joint_vel_ = vel_;
  return Status::kOk;
}

}  // namespace psvf::sim
