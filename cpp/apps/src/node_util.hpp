#pragma once
// Helpers shared by the node sources (not installed).
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

namespace psvf::bus::detail {

inline double ns_to_us(int64_t ns) { return double(ns) * 1e-3; }

/// Throws std::invalid_argument "<who>: <what>, got <value>".
[[noreturn]] inline void bad_option(const std::string& who, const std::string& what, double value) {
  std::ostringstream os;
  os << who << ": " << what << ", got " << value;
  throw std::invalid_argument(os.str());
}

}  // namespace psvf::bus::detail
