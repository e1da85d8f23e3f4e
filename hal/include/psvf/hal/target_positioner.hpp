#pragma once
/// \file target_positioner.hpp
/// The target-positioner interface (the DENSO arm carrying the grasp target): pose in,
/// motion by the device's own controller, target pose and joint state out.
#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <string>

#include "psvf/hal/arm.hpp"
#include "psvf/core/status.hpp"

namespace psvf::hal {

class TargetPositioner {
 public:
  virtual ~TargetPositioner() = default;
  virtual std::string name() const = 0;
  virtual int num_joints() const = 0;
  /// Moves the target to pose (p, q) in the world frame (m; unit quaternion). kNonFinite for
  /// non-finite input, kBadShape when unreachable; the device then keeps its last goal.
  virtual Status command_pose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) noexcept = 0;
  /// Stops where it is (e-stop).
  virtual void stop() noexcept = 0;
  /// Lets `dt` seconds pass (simulation: integrate; hardware: no-op).
  virtual void advance(double dt) noexcept = 0;
  /// Joint state of the positioner.
  virtual void read(JointState& out) noexcept = 0;
  /// Where the target is now (world frame).
  virtual void target_pose(Eigen::Vector3d& p, Eigen::Quaterniond& q) noexcept = 0;
  /// True while moving toward a commanded pose.
  virtual bool moving() const noexcept = 0;
};

}  // namespace psvf::hal
