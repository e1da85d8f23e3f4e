#pragma once
// Helpers shared by the node sources (not installed).
#include <atomic>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

#include "psvf/bus/bus.hpp"

namespace psvf::bus::detail {

inline double ns_to_us(int64_t ns) { return double(ns) * 1e-3; }

/// Throws std::invalid_argument "<who>: <what>, got <value>".
[[noreturn]] inline void bad_option(const std::string& who, const std::string& what, double value) {
  std::ostringstream os;
  os << who << ": " << what << ", got " << value;
  throw std::invalid_argument(os.str());
}

/// Checks lo < value <= hi (lo <= value <= hi with `closed_low`); NaN fails. Else bad_option with
/// "<name> must be in (lo, hi] <unit>" (the unit left out when empty).
inline void check_interval(const std::string& who, const std::string& name, double value, double lo, double hi,
                           bool closed_low, const std::string& unit) {
  if ((closed_low ? value >= lo : value > lo) && value <= hi) return;
  std::ostringstream os;
  os << name << " must be in " << (closed_low ? "[" : "(") << lo << ", " << hi << "]";
  if (!unit.empty()) os << " " << unit;
  bad_option(who, os.str(), value);
}

/// The control period every node accepts: (0, 0.1] s.
inline void check_period(const std::string& who, double period) {
  check_interval(who, "period", period, 0.0, 0.1, false, "s");
}

/// A node's main loop: publishes STARTING on `status`, then calls `step()` until SIGINT/SIGTERM,
/// the node's own `stop` flag, or `max_seconds` after the start (0 = no limit). `step` returns
/// monotonic_ns() taken at its end. STOPPING is the caller's (its faults and files differ).
template <class Step>
void run_loop(StatusPublisher& status, const std::atomic<bool>& stop, double max_seconds, Step&& step, int64_t start = monotonic_ns()) {
  status.maybe_publish(psvf_lcm::status_t::STARTING, 0.0, {}, true);
  while (!stop_requested() && !stop) {
    const int64_t now = step();
    if (max_seconds > 0.0 && double(now - start) * 1e-9 >= max_seconds) break;
  }
}

/// run_loop at a fixed rate: `tick(deadline_ns)` for deadlines `period_s` apart from the start. A
/// deadline more than ten periods past (the process was suspended) restarts the schedule from
/// now instead of bursting to catch up, and `overrun()` is called.
template <class Tick, class Overrun>
void run_fixed_rate(StatusPublisher& status, const std::atomic<bool>& stop, double period_s, double max_seconds, Tick&& tick,
                    Overrun&& overrun) {
  const int64_t period = static_cast<int64_t>(period_s * 1e9);
  const int64_t start = monotonic_ns();
  int64_t next = start;
  run_loop(
      status, stop, max_seconds,
      [&] {
        next += period;
        tick(next);
        const int64_t now = monotonic_ns();
        if (now - next > 10 * period) {  // far behind: skip, do not burst
          overrun();
          next = now;
        }
        return now;
      },
      start);
}

}  // namespace psvf::bus::detail
