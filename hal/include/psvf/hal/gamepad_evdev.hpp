#pragma once
/// \file gamepad_evdev.hpp
/// A real Linux gamepad through the evdev interface (/dev/input/event*, read with libevdev,
/// which resynchronises the state after the kernel drops events), with the Sony
/// Sixaxis (DualShock 3) mapping of paper section III-A as default: the two thumb sticks give
/// four input DoF, the two pairs of pressure-sensitive shoulder triggers two more.
#include <linux/input.h>

#include <array>
#include <map>
#include <string>
#include <vector>

#include "psvf/hal/input_device.hpp"

struct libevdev;

namespace psvf::hal {

/// Where one side of an input DoF comes from.
struct EvdevSource {
  enum Kind { kNone, kAbs, kKey } kind = kNone;
  int code = 0;          ///< ABS_* or KEY_*/BTN_* code
  bool invert = false;   ///< flip the normalised value (stick "up" reports low values)
};

/// One input DoF: value = positive source − negative source, dead zone applied, in [-1, 1].
struct EvdevAxisMap {
  EvdevSource positive;
  EvdevSource negative;      ///< kNone for a centred stick axis
  double dead_zone = 0.05;   ///< |value| below this reads 0 (fraction of full scale)
};

/// Range of an absolute axis (from EVIOCGABS on a device, or configured).
struct AbsRange {
  int minimum = 0;
  int maximum = 255;
};

/// Device mapping: raw evdev state → input DoF.
///
/// A centred axis (stick) normalises [min, max] to [-1, 1]; an axis used as one side of a
/// pair (a pressure trigger) normalises [min, max] to [0, 1]; a key reads 0 or 1.
struct EvdevMapping {
  std::vector<EvdevAxisMap> axes;
  std::vector<int> buttons;                 ///< key codes published as buttons, in order
  std::map<int, AbsRange> ranges;           ///< per ABS code; devices fill these by ioctl
  /// The Sixaxis mapping with the Linux hid-sony codes: left stick up (−ABS_Y), left stick
  /// right (ABS_X), right stick up (−ABS_RY), right stick right (ABS_RX), right pair
  /// R2 (ABS_RZ) − R1 (BTN_TR), left pair L2 (ABS_Z) − L1 (BTN_TL); sticks and triggers 0…255.
  static EvdevMapping sixaxis();
  /// Parses a mapping: DoF specs separated by ';', each "SRC" or "SRC-SRC" (positive minus
  /// negative), SRC = "abs:<code>[:inv]" or "key:<code>", e.g. "abs:1:inv;abs:0;abs:5-key:311".
  /// Throws std::invalid_argument naming the bad spec.
  static EvdevMapping parse(const std::string& spec);
};

/// Parses input_event records into input samples (no I/O: the same code runs for a device,
/// a uinput test device and recorded records).
class EvdevParser {
 public:
  explicit EvdevParser(EvdevMapping mapping);
  /// Feeds one event. Returns true at an EV_SYN/SYN_REPORT (a complete frame); the mapped
  /// sample is then in sample(). SYN_DROPPED discards the frame until the next report.
  bool feed(const input_event& ev) noexcept;
  /// The mapped sample of the last complete frame (utime from the event's timestamp).
  const InputSample& sample() const noexcept { return sample_; }
  /// Raw value of an ABS code (0 if never seen).
  int abs_value(int code) const noexcept;
  const EvdevMapping& mapping() const noexcept { return mapping_; }
  EvdevMapping& mapping() noexcept { return mapping_; }
  /// Frames completed, and frames lost to SYN_DROPPED.
  long frames() const noexcept { return frames_; }
  long dropped_frames() const noexcept { return dropped_; }

 private:
  double source_value(const EvdevSource& s, bool centred) const noexcept;
  EvdevMapping mapping_;
  std::array<int, ABS_CNT> abs_{};
  std::array<uint8_t, KEY_CNT> keys_{};
  bool dropping_ = false;
  long frames_ = 0;
  long dropped_ = 0;
  InputSample sample_;
};

/// A gamepad read from an evdev character device through libevdev (or from a file of recorded
/// input_event records, read directly). After a SYN_DROPPED from the device, libevdev's
/// synchronisation events (the device's current state) are fed to the parser, so the next sample
/// is the device's true state rather than a frame patched from before and after the loss.
class EvdevGamepad : public InputDevice {
 public:
  /// \param[in] path     /dev/input/eventN, "auto" (first device whose name contains
  ///                     "PLAYSTATION(R)3" or "Sixaxis", else the first with ABS_X and
  ///                     ABS_RX), or a file of recorded input_event records
  /// \param[in] mapping  the device mapping; ranges are replaced by the device's (EVIOCGABS)
  /// Throws std::invalid_argument naming the path if it cannot be opened.
  EvdevGamepad(const std::string& path, EvdevMapping mapping = EvdevMapping::sixaxis());
  ~EvdevGamepad() override;
  EvdevGamepad(const EvdevGamepad&) = delete;
  EvdevGamepad& operator=(const EvdevGamepad&) = delete;
  std::string name() const override { return "evdev:" + path_; }
  int num_axes() const override { return static_cast<int>(parser_.mapping().axes.size()); }
  int num_buttons() const override { return static_cast<int>(parser_.mapping().buttons.size()); }
  /// Reads every event waiting; returns the latest complete frame, if any arrived.
  bool poll(int64_t utime, InputSample& out) noexcept override;
  int fd() const noexcept override { return fd_; }
  bool ok() const noexcept override { return ok_; }
  const EvdevParser& parser() const noexcept { return parser_; }
  /// Device name (EVIOCGNAME; empty for a recorded file).
  const std::string& device_name() const noexcept { return device_name_; }
  /// Times the device reported SYN_DROPPED and its state was resynchronised.
  long resyncs() const noexcept { return resyncs_; }
  /// Finds a gamepad among /dev/input/event*; "" if none.
  static std::string find_device();

 private:
  std::string path_;
  std::string device_name_;
  int fd_ = -1;
  libevdev* dev_ = nullptr;  // set for a character device
  long resyncs_ = 0;
  bool ok_ = true;
  bool is_device_ = false;
  bool started_ = false;
  EvdevParser parser_;
};

}  // namespace psvf::hal
