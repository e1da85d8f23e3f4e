#pragma once
/// \file loop_stats.hpp
/// Loop timing statistics shared by the runtime nodes.
#include <string>

#include "psvf/bus/bus.hpp"

namespace psvf::bus {

/// Loop timing statistics of a node (µs), written as JSON by write_stats().
struct LoopStats {
  SampleStats period_us{200000};          ///< interval between control ticks
  SampleStats jitter_us{200000};          ///< |interval − nominal period|
  SampleStats latency_us{200000};         ///< node-specific latency (see each node)
  SampleStats twist_latency_us{200000};   ///< twist publish → first joint command using it
  /// Writes {"period_us": {...}, ...} with p50/p99/max/mean/count to `path`.
  void write_json(const std::string& path, const Counters& counters, double nominal_period_us) const;
};

}  // namespace psvf::bus
