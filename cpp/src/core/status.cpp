#include "psvf/core/status.hpp"

#include <stdexcept>

namespace psvf {

const char* to_string(Status s) noexcept {
  switch (s) {
    case Status::kOk: return "ok";
    case Status::kNonFinite: return "non-finite input";
    case Status::kBadShape: return "wrong input shape";
    case Status::kOverCapacity: return "more fixture columns than the capacity";
    case Status::kRankDeficient: return "rank-deficient fixture matrix";
  }
  return "unknown status";
}

const char* to_string(Method m) noexcept {
  switch (m) {
    case Method::kGreedy: return "greedy";
    case Method::kCone: return "cone";
  }
  return "unknown";
}

Method method_from_string(const std::string& name) {
  if (name == "greedy") return Method::kGreedy;
  if (name == "cone") return Method::kCone;
  throw std::invalid_argument("method: expected \"greedy\" or \"cone\", got \"" + name + "\"");
}

}  // namespace psvf
