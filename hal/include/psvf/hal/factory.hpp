#pragma once
/// \file factory.hpp
/// Backends chosen by name (from a flag or the launch config), so a process never names a
/// backend class: adding a real WAM or DENSO backend touches only the HAL.
#include <functional>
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
/// Builds the arm: a registered backend of that name, else a built-in one ("sim"); throws
/// std::invalid_argument naming a bad option or an unknown backend.
std::unique_ptr<ArmDevice> make_arm(const ArmOptions& options);

/// Makes an arm from its options (the registered constructor of a backend).
using ArmFactory = std::function<std::unique_ptr<ArmDevice>(const ArmOptions&)>;
/// Registers an arm backend under `name` (e.g. "barrett-wam" for a libbarrett backend built out of
/// tree), so that make_arm({.backend = name}) builds it. Registering a name again replaces it;
/// "sim" cannot be replaced. Throws std::invalid_argument for an empty name, "sim" or an empty
/// factory. Not thread-safe: register before the HAL starts (e.g. first thing in main()).
void register_arm_backend(const std::string& name, ArmFactory factory);
/// Names make_arm accepts: "sim", then the registered backends in name order.
std::vector<std::string> arm_backends();

/// Target-positioner choice.
struct PositionerOptions {
  std::string backend = "sim";   ///< "sim" (simulated DENSO)
  std::string robot = "denso";   ///< URDF name or path
  std::vector<double> q0;        ///< initial joint positions, rad (default: the backend's home)
};
/// Builds the target positioner; throws std::invalid_argument naming a bad option.
std::unique_ptr<TargetPositioner> make_target_positioner(const PositionerOptions& options);

}  // namespace psvf::hal
