#pragma once
// The preamble every psvf binary shares (not installed): --help, the stop signals, --realtime
// before LCM starts its receive thread, the bus on --lcm-url, the e-stop key and --duration,
// the unknown-option check, and one line "<name>: <error>" with exit status 2 on any error.
#include <cstdio>
#include <exception>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "psvf/bus/bus.hpp"
#include "psvf/bus/estop_auth.hpp"

namespace psvf::bus::detail {

/// What the node's own part of main gets from the shared preamble.
struct NodeContext {
  Args& args;
  Bus& bus;
  double duration = 0.0;             ///< --duration S (0 = until SIGINT/SIGTERM)
  std::vector<uint8_t> estop_key;    ///< --estop-key FILE, read and checked (empty: none given)
  /// Throws on options given but never read; call after reading the node's options.
  void check_unused() const {
    if (auto u = args.unused(); !u.empty()) throw std::invalid_argument("unknown option --" + u.front());
  }
};

/// Runs `body` (read the node's options, check_unused(), build and run the node) inside the
/// shared preamble. `realtime_priority` > 0: the binary takes --realtime (SCHED_FIFO at it).
inline int node_main(int argc, char** argv, const char* name, const char* usage, int realtime_priority,
                     const std::function<void(NodeContext&)>& body) {
  try {
    Args args(argc, argv);
    if (args.has("help")) {
      std::fputs(usage, stdout);
      return 0;
    }
    install_stop_signals();
    // Before LCM starts its receive thread, so that thread inherits SCHED_FIFO too.
    const bool want_rt = realtime_priority > 0 && args.has("realtime");
    const bool rt = want_rt && enable_realtime(realtime_priority);
    Bus bus(args.str("lcm-url", ""), args.has("allow-routed-ttl"));
    if (want_rt && !rt) bus.counters().add("realtime_unavailable");
    NodeContext ctx{args, bus, 0.0, {}};
    ctx.duration = args.num("duration", 0.0);
    if (const std::string key = args.str("estop-key", ""); !key.empty()) ctx.estop_key = read_estop_key(key);
    body(ctx);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", name, e.what());
    return 2;
  }
}

}  // namespace psvf::bus::detail
