#pragma once
/// \file status.hpp
/// Outcome codes of the per-tick (real-time) calls and the projection methods.
#include <string>

namespace psvf {

/// Result of a per-tick call. Per-tick calls never throw and never allocate;
/// they report bad input through this code and leave their outputs at zero.
enum class Status : int {
  kOk = 0,           ///< output written
  kNonFinite = 1,    ///< an input held NaN or infinity; output set to zero
  kBadShape = 2,     ///< an input had the wrong number of rows; output set to zero
  kOverCapacity = 3, ///< more fixture columns than the capacity given at construction
  kRankDeficient = 4,///< a fixture matrix that must have full column rank does not (LinearFixture)
};

/// Human-readable name of a status ("ok", "non-finite input", ...).
const char* to_string(Status s) noexcept;

/// How the command is projected onto the positive span of the fixture vectors.
enum class Method : int {
  kGreedy = 0,  ///< greedy column selection, paper eqs. 6–11 (may leave the cone)
  kCone = 1,    ///< exact Euclidean projection onto the convex cone (non-negative least squares)
};

/// "greedy" or "cone".
const char* to_string(Method m) noexcept;
/// Parses "greedy" / "cone"; throws std::invalid_argument naming the bad value.
Method method_from_string(const std::string& name);

}  // namespace psvf
