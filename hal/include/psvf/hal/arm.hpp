#pragma once
/// \file arm.hpp
/// The arm interface of the hardware-abstraction layer: torque in, joint state out, one
/// control period at a time. psvf-hal drives it; psvf-wam-control never sees it.
#include <Eigen/Dense>
#include <cstdint>
#include <string>

#include "psvf/core/status.hpp"

namespace psvf::hal {

/// Joint limits of an arm (each dim n).
struct JointLimits {
  Eigen::VectorXd q_min, q_max;  ///< position limits, rad
  Eigen::VectorXd qd_max;        ///< velocity limits, rad/s
  Eigen::VectorXd tau_max;       ///< torque limits, N·m
};

/// Measured joint state (each dim n).
struct JointState {
  int64_t utime = 0;          ///< sample time, µs since the Unix epoch
  Eigen::VectorXd position;   ///< rad
  Eigen::VectorXd velocity;   ///< rad/s
  Eigen::VectorXd effort;     ///< torque applied during the last period, N·m
};

/// A torque-controlled arm (the WAM): the HAL loop calls, every control period,
/// command_torque() (or hold()), then advance(), then read().
class ArmDevice {
 public:
  virtual ~ArmDevice() = default;
  /// Backend name ("sim-wam", ...).
  virtual std::string name() const = 0;
  virtual int num_joints() const = 0;
  virtual const JointLimits& limits() const = 0;
  /// Torque to apply from now until the next command (dim n, N·m); the device clamps it to
  /// its torque limits. kNonFinite / kBadShape: ignored, the device holds instead.
  virtual Status command_torque(const Eigen::Ref<const Eigen::VectorXd>& tau) noexcept = 0;
  /// The device's own safe state, used when no valid command arrives in time: keep the
  /// current position without an external controller (gravity compensation and a stiff
  /// joint hold; on a real WAM, the pucks' position hold).
  virtual void hold() noexcept = 0;
  /// Lets `dt` seconds pass: a simulation integrates its dynamics; hardware waits for its
  /// next sample.
  virtual void advance(double dt) noexcept = 0;
  /// The latest measured state (sizes n).
  virtual void read(JointState& out) noexcept = 0;
};

}  // namespace psvf::hal
