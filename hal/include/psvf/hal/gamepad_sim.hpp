#pragma once
/// \file gamepad_sim.hpp
/// Gamepad backends that need no hardware: a scripted or recorded stream ("sim") and a
/// replay of the gamepad channel of an LCM log ("replay").
#include <memory>
#include <string>
#include <vector>

#include "psvf/hal/input_device.hpp"

namespace psvf::hal {

/// A scripted gamepad: piecewise-constant axis values over time, sampled at a fixed rate.
///
/// The script is a list of keyframes (t, axes...): from time t (s, since the first poll) the
/// axes hold the given values until the next keyframe. A single keyframe is a constant input.
class ScriptedGamepad : public InputDevice {
 public:
  /// One keyframe: from `t` seconds on, the axes are `axes` (each in [-1, 1]).
  struct Keyframe {
    double t = 0.0;
    std::vector<double> axes;
  };
  /// \param[in] keyframes  at least one, times non-decreasing, every axes of the same length,
  ///                       values finite in [-1, 1]; throws std::invalid_argument otherwise
  /// \param[in] rate_hz    sample rate, Hz (> 0)
  /// \param[in] loop       restart the script after the last keyframe's `hold` seconds
  /// \param[in] hold       how long the last keyframe lasts when looping, s
  ScriptedGamepad(std::vector<Keyframe> keyframes, double rate_hz = 100.0, bool loop = false,
                  double hold = 1.0);
  /// A constant input `axes` at `rate_hz`.
  static std::unique_ptr<ScriptedGamepad> constant(const std::vector<double>& axes,
                                                   double rate_hz = 100.0);
  /// Reads a recorded stream: CSV lines "t, a1, ..., ak" (s, dimensionless); '#' comments.
  /// Throws std::invalid_argument naming the file and line on bad content.
  static std::unique_ptr<ScriptedGamepad> from_csv(const std::string& path, double rate_hz = 100.0,
                                                   bool loop = false);

  std::string name() const override { return "sim"; }
  int num_axes() const override { return static_cast<int>(keyframes_.front().axes.size()); }
  int num_buttons() const override { return 0; }
  bool poll(int64_t utime, InputSample& out) noexcept override;
  /// Axis values at script time t (s).
  const std::vector<double>& axes_at(double t) const noexcept;

 private:
  std::vector<Keyframe> keyframes_;
  int64_t period_us_;
  bool loop_;
  double hold_;
  int64_t start_utime_ = -1;
  int64_t next_utime_ = 0;
};

/// Replays the gamepad_t messages of one channel of an LCM log with their original spacing.
class ReplayGamepad : public InputDevice {
 public:
  /// \param[in] path     LCM log file (lcm-logger format)
  /// \param[in] channel  channel holding psvf_lcm::gamepad_t messages
  /// \param[in] loop     start over at the end of the log
  /// Throws std::invalid_argument if the file cannot be read or holds no such message.
  ReplayGamepad(const std::string& path, const std::string& channel = "PSVF_GAMEPAD",
                bool loop = false);
  ~ReplayGamepad() override;
  std::string name() const override { return "replay"; }
  int num_axes() const override { return num_axes_; }
  int num_buttons() const override { return num_buttons_; }
  bool poll(int64_t utime, InputSample& out) noexcept override;
  bool ok() const noexcept override { return !finished_; }
  /// Number of samples in the log.
  std::size_t size() const noexcept { return samples_.size(); }

 private:
  struct Timed {
    int64_t offset_us;
    InputSample sample;
  };
  std::vector<Timed> samples_;
  bool loop_;
  bool finished_ = false;
  int num_axes_ = 0;
  int num_buttons_ = 0;
  std::size_t next_ = 0;
  int64_t start_utime_ = -1;
};

}  // namespace psvf::hal
