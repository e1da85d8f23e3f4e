#pragma once
/// \file factory.hpp
/// Backends chosen by name (from a flag or the launch config), so a process never names a
/// backend class: adding a real WAM or DENSO backend touches only the HAL.
#include <memory>
#include <string>
#include <vector>

#include "psvf/hal/arm.hpp"
#include "psvf/hal/input_device.hpp"
#include "psvf/hal/target_positioner.hpp"

namespace psvf::hal {

/// Input-device choice.
struct InputOptions {
  std::string backend = "sim";          ///< "sim", "replay", "evdev"
  std::vector<double> axes;             ///< sim: constant input DoF values (default: 6 zeros)
  std::string script;                   ///< sim: CSV "t, a1..ak" recording (overrides axes)
  double rate_hz = 100.0;               ///< sim: sample rate, Hz
  bool loop = false;                    ///< sim/replay: loop the script or log
  std::string log_path;                 ///< replay: LCM log file
  std::string log_channel = "PSVF_GAMEPAD";  ///< replay: channel in the log
  std::string device = "auto";          ///< evdev: /dev/input/eventN, "auto", or a record file
  std::string mapping;                  ///< evdev: mapping spec (EvdevMapping::parse); "" = Sixaxis
};
/// Builds the input device; throws std::invalid_argument naming a bad option.
std::unique_ptr<InputDevice> make_input_device(const InputOptions& options);

/// Arm choice.
struct ArmOptions {
  std::string backend = "sim";   ///< "sim" (simulated WAM)
  std::string robot = "wam";     ///< URDF name or path (robot_urdf_path)
  std::vector<double> q0;        ///< initial joint positions, rad (default: the backend's home)
  double sim_rate_hz = 2000.0;   ///< sim: dynamics integration rate, Hz
};
/// Builds the arm; throws std::invalid_argument naming a bad option.
std::unique_ptr<ArmDevice> make_arm(const ArmOptions& options);

/// Target-positioner choice.
struct PositionerOptions {
  std::string backend = "sim";   ///< "sim" (simulated DENSO)
  std::string robot = "denso";   ///< URDF name or path
  std::vector<double> q0;        ///< initial joint positions, rad (default: the backend's home)
};
/// Builds the target positioner; throws std::invalid_argument naming a bad option.
std::unique_ptr<TargetPositioner> make_target_positioner(const PositionerOptions& options);

}  // namespace psvf::hal
