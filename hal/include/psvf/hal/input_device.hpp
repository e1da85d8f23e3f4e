#pragma once
/// \file input_device.hpp
/// The input-device interface of the hardware-abstraction layer (gamepads and the like).
#include <cstdint>
#include <string>
#include <vector>

namespace psvf::hal {

/// One sample of an input device: its input degrees of freedom after the device mapping.
struct InputSample {
  int64_t utime = 0;             ///< sample time, µs since the Unix epoch
  std::vector<double> axes;      ///< input DoF values, each in [-1, 1] (dimensionless)
  std::vector<uint8_t> buttons;  ///< 1 pressed, 0 released
};

/// A source of input samples. Backends: ScriptedGamepad ("sim"), ReplayGamepad ("replay"),
/// EvdevGamepad ("evdev"). A device is polled by the HAL loop; it never blocks there.
class InputDevice {
 public:
  virtual ~InputDevice() = default;
  /// Backend name as published in gamepad_t.device.
  virtual std::string name() const = 0;
  /// Number of input DoF (length of InputSample::axes).
  virtual int num_axes() const = 0;
  /// Number of buttons (length of InputSample::buttons).
  virtual int num_buttons() const = 0;
  /// Polls the device at wall time `utime` (µs). Returns true and fills `out` when a new
  /// sample is due; never blocks, never throws.
  virtual bool poll(int64_t utime, InputSample& out) noexcept = 0;
  /// A file descriptor that becomes readable when the device has data (-1: poll on a timer).
  virtual int fd() const noexcept { return -1; }
  /// False once the device is gone (unplugged, end of a non-looping replay).
  virtual bool ok() const noexcept { return true; }
};

}  // namespace psvf::hal
