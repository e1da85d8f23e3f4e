#include "psvf/hal/gamepad_sim.hpp"

#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "psvf_lcm/gamepad_t.hpp"

namespace psvf::hal {

ScriptedGamepad::ScriptedGamepad(std::vector<Keyframe> keyframes, double rate_hz, bool loop, double hold)
    : keyframes_(std::move(keyframes)), loop_(loop), hold_(hold) {
  if (keyframes_.empty()) throw std::invalid_argument("keyframes: at least one keyframe is needed");
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz))
    throw std::invalid_argument("rate_hz: must be finite and > 0, got " + std::to_string(rate_hz));
  if (!(hold >= 0.0)) throw std::invalid_argument("hold: must be >= 0");
  const std::size_t k = keyframes_.front().axes.size();
  if (k == 0) throw std::invalid_argument("keyframes: axes must not be empty");
  double last_t = -INFINITY;
  for (std::size_t i = 0; i < keyframes_.size(); ++i) {
    const auto& kf = keyframes_[i];
    if (kf.axes.size() != k)
      throw std::invalid_argument("keyframes[" + std::to_string(i) + "]: " + std::to_string(kf.axes.size()) +
                                  " axes, expected " + std::to_string(k));
    if (!std::isfinite(kf.t) || kf.t < last_t)
      throw std::invalid_argument("keyframes[" + std::to_string(i) + "]: time not finite or decreasing");
    last_t = kf.t;
    for (double a : kf.axes)
      if (!std::isfinite(a) || a < -1.0 || a > 1.0)
        throw std::invalid_argument("keyframes[" + std::to_string(i) + "]: axis value " + std::to_string(a) +
                                    " outside [-1, 1]");
  }
  period_us_ = static_cast<int64_t>(std::llround(1e6 / rate_hz));
  if (period_us_ < 1) period_us_ = 1;
}

std::unique_ptr<ScriptedGamepad> ScriptedGamepad::constant(const std::vector<double>& axes, double rate_hz) {
  return std::make_unique<ScriptedGamepad>(std::vector<Keyframe>{{0.0, axes}}, rate_hz);
}

std::unique_ptr<ScriptedGamepad> ScriptedGamepad::from_csv(const std::string& path, double rate_hz, bool loop) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("input script '" + path + "': cannot be read");
  std::vector<Keyframe> kfs;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    std::stringstream ss(line);
    std::string cell;
    std::vector<double> vals;
    while (std::getline(ss, cell, ',')) {
      if (cell.find_first_not_of(" \t\r") == std::string::npos) continue;
      try {
        std::size_t pos = 0;
        vals.push_back(std::stod(cell, &pos));
      } catch (const std::exception&) {
        throw std::invalid_argument("input script '" + path + "' line " + std::to_string(lineno) +
                                    ": not a number: '" + cell + "'");
      }
    }
    if (vals.empty()) continue;
    if (vals.size() < 2)
      throw std::invalid_argument("input script '" + path + "' line " + std::to_string(lineno) +
                                  ": expected 't, a1, ..., ak'");
    kfs.push_back({vals[0], std::vector<double>(vals.begin() + 1, vals.end())});
  }
  try {
    return std::make_unique<ScriptedGamepad>(std::move(kfs), rate_hz, loop);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("input script '" + path + "': " + e.what());
  }
}

const std::vector<double>& ScriptedGamepad::axes_at(double t) const noexcept {
  if (loop_) {
    double len = keyframes_.back().t + hold_;
    if (len > 0.0) t = std::fmod(t, len);
  }
  std::size_t i = 0;
  while (i + 1 < keyframes_.size() && keyframes_[i + 1].t <= t) ++i;
  return keyframes_[i].axes;
}

bool ScriptedGamepad::poll(int64_t utime, InputSample& out) noexcept {
  if (start_utime_ < 0) {
    start_utime_ = utime;
    next_utime_ = utime;
  }
  if (utime < next_utime_) return false;
  while (next_utime_ <= utime) next_utime_ += period_us_;
  out.utime = utime;
  const auto& a = axes_at(double(utime - start_utime_) * 1e-6);
  out.axes.assign(a.begin(), a.end());  // same size every time: no reallocation after the first
  out.buttons.clear();
  return true;
}

// ---------------------------------------------------------------- replay

ReplayGamepad::ReplayGamepad(const std::string& path, const std::string& channel, bool loop) : loop_(loop) {
  lcm::LogFile log(path, "r");
  if (!log.good()) throw std::invalid_argument("gamepad log '" + path + "': cannot be read");
  int64_t first = -1;
  for (const lcm::LogEvent* ev = log.readNextEvent(); ev != nullptr; ev = log.readNextEvent()) {
    if (ev->channel != channel) continue;
    psvf_lcm::gamepad_t msg;
    if (msg.decode(ev->data, 0, ev->datalen) < 0) continue;
    bool finite = true;
    for (double a : msg.axes) finite = finite && std::isfinite(a) && a >= -1.0 && a <= 1.0;
    if (!finite) continue;
    if (first < 0) first = ev->timestamp;
    Timed t;
    t.offset_us = ev->timestamp - first;
    t.sample.utime = msg.utime;
    t.sample.axes.assign(msg.axes.begin(), msg.axes.end());
    t.sample.buttons.assign(msg.buttons.begin(), msg.buttons.end());
    if (samples_.empty()) {
      num_axes_ = msg.num_axes;
      num_buttons_ = msg.num_buttons;
    } else if (msg.num_axes != num_axes_ || msg.num_buttons != num_buttons_) {
      continue;
    }
    samples_.push_back(std::move(t));
  }
  if (samples_.empty())
    throw std::invalid_argument("gamepad log '" + path + "': no valid psvf_lcm.gamepad_t on channel '" + channel + "'");
}

ReplayGamepad::~ReplayGamepad() = default;

bool ReplayGamepad::poll(int64_t utime, InputSample& out) noexcept {
  if (finished_) return false;
  if (start_utime_ < 0) start_utime_ = utime;
  bool got = false;
  while (next_ < samples_.size() && samples_[next_].offset_us <= utime - start_utime_) {
    const auto& s = samples_[next_].sample;
    out.axes.assign(s.axes.begin(), s.axes.end());
    out.buttons.assign(s.buttons.begin(), s.buttons.end());
    out.utime = utime;
    got = true;
    ++next_;
  }
  if (next_ >= samples_.size()) {
    if (loop_) {
      next_ = 0;
      start_utime_ = utime + 1;
    } else {
      finished_ = true;
    }
  }
  return got;
}

}  // namespace psvf::hal
