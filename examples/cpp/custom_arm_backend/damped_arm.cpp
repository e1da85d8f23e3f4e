#include "damped_arm.hpp"

#include <stdexcept>
#include <string>

namespace lab {

DampedArm::DampedArm(int num_joints, double inertia, double damping) : inertia_(inertia), damping_(damping) {
  if (num_joints < 1) throw std::invalid_argument("DampedArm: num_joints must be >= 1, got " + std::to_string(num_joints));
  if (!(inertia > 0.0)) throw std::invalid_argument("DampedArm: inertia must be > 0, got " + std::to_string(inertia));
  if (!(damping >= 0.0)) throw std::invalid_argument("DampedArm: damping must be >= 0, got " + std::to_string(damping));
  q_ = qd_ = tau_ = Eigen::VectorXd::Zero(num_joints);
  limits_.q_min = Eigen::VectorXd::Constant(num_joints, -2.5);
  limits_.q_max = Eigen::VectorXd::Constant(num_joints, 2.5);
  limits_.qd_max = Eigen::VectorXd::Constant(num_joints, 1.0);
  limits_.tau_max = Eigen::VectorXd::Constant(num_joints, 10.0);
}

psvf::Status DampedArm::command_torque(const Eigen::Ref<const Eigen::VectorXd>& tau) noexcept {
  if (tau.size() != q_.size()) return psvf::Status::kBadShape;
  if (!tau.allFinite()) return psvf::Status::kNonFinite;
  tau_ = tau.cwiseMax(-limits_.tau_max).cwiseMin(limits_.tau_max);
  holding_ = false;
  return psvf::Status::kOk;
}

void DampedArm::hold() noexcept {
  holding_ = true;
  tau_.setZero();
  qd_.setZero();
}

void DampedArm::advance(double dt) noexcept {
  time_ += dt;
  if (holding_) return;  // the brakes keep the position
  qd_ += dt * (tau_ - damping_ * qd_) / inertia_;
  qd_ = qd_.cwiseMax(-limits_.qd_max).cwiseMin(limits_.qd_max);
  q_ = (q_ + dt * qd_).cwiseMax(limits_.q_min).cwiseMin(limits_.q_max);
}

void DampedArm::read(psvf::hal::JointState& out) noexcept {
  out.utime = static_cast<int64_t>(time_ * 1e6);
  out.position = q_;
  out.velocity = qd_;
  out.effort = tau_;
}

}  // namespace lab
