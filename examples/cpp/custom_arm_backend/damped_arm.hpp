#pragma once
/// \file damped_arm.hpp
/// A stand-in for a real arm backend (a libbarrett WAM, a DENSO b-CAP controller): n independent
/// joints, each a mass with viscous damping driven by the commanded torque. A real backend has the
/// same shape: it sends torques in command_torque(), waits for the robot's next sample in
/// advance(), and reads the measured state in read().
#include <Eigen/Dense>

#include <psvf/hal/arm.hpp>

namespace lab {

class DampedArm : public psvf::hal::ArmDevice {
 public:
  /// \param[in] num_joints  n ≥ 1
  /// \param[in] inertia     joint inertia, kg·m² (> 0)
  /// \param[in] damping     viscous damping, N·m·s/rad (≥ 0)
  /// Throws std::invalid_argument naming a bad argument.
  DampedArm(int num_joints, double inertia, double damping);

  std::string name() const override { return "lab-damped-arm"; }
  int num_joints() const override { return static_cast<int>(q_.size()); }
  const psvf::hal::JointLimits& limits() const override { return limits_; }
  psvf::Status command_torque(const Eigen::Ref<const Eigen::VectorXd>& tau) noexcept override;
  void hold() noexcept override;
  void advance(double dt) noexcept override;
  void read(psvf::hal::JointState& out) noexcept override;

 private:
  double inertia_, damping_;
  Eigen::VectorXd q_, qd_, tau_;
  bool holding_ = true;
  double time_ = 0.0;
  psvf::hal::JointLimits limits_;
};

}  // namespace lab
