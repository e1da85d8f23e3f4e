// psvf-hal: the hardware-abstraction layer process. Runs the chosen arm, target-positioner and
// input-device backends in real time and connects them to the LCM bus.
#include <cstdio>
#include <exception>
#include <iostream>

#include "psvf/bus/nodes.hpp"
#include "psvf/hal/factory.hpp"

namespace {
const char* kUsage = R"(usage: psvf-hal [options]
  --process NAME           name on the status channel (default psvf-hal)
  --lcm-url URL            LCM provider (default: LCM's default)
  --arm sim|none           arm backend (default sim)
  --arm-q0 q1,...,q7       initial WAM joints, rad
  --sim-rate HZ            WAM dynamics rate (default 2000)
  --positioner sim|none    target positioner backend (default sim)
  --input sim|replay|evdev|none   input device backend (default sim)
  --input-axes a1,...,a6   sim: constant input DoF values in [-1, 1]
  --input-script FILE      sim: CSV "t, a1..a6" recording
  --input-rate HZ          sim: sample rate (default 100)
  --input-loop             sim/replay: loop
  --input-log FILE         replay: LCM log; --input-channel NAME (default PSVF_GAMEPAD)
  --evdev-device PATH      evdev: /dev/input/eventN, auto, or a file of input_event records
  --evdev-map SPEC         evdev: mapping (see docs/runtime.md); default Sixaxis
  --period S               control period (default 0.002)
  --command-timeout S      device hold without a joint command (default 0.02)
  --realtime               SCHED_FIFO for the loop where permitted
  --stats-file FILE        JSON loop statistics at exit
  --duration S             exit after S seconds (0 = run until SIGINT/SIGTERM)
)";
}

int main(int argc, char** argv) {
  try {
    psvf::bus::Args args(argc, argv);
    if (args.has("help")) {
      std::fputs(kUsage, stdout);
      return 0;
    }
    psvf::bus::install_stop_signals();
    // Before LCM starts its receive thread, so that thread inherits SCHED_FIFO too.
    const bool rt = args.has("realtime") && psvf::bus::enable_realtime(80);
    psvf::bus::Bus bus(args.str("lcm-url", ""));
    if (args.has("realtime") && !rt) bus.counters().add("realtime_unavailable");
    psvf::bus::HalOptions opt;
    opt.process = args.str("process", "psvf-hal");
    opt.period = args.num("period", 0.002);
    opt.command_timeout = args.num("command-timeout", 0.02);
    opt.stats_file = args.str("stats-file", "");

    std::unique_ptr<psvf::hal::ArmDevice> arm;
    std::unique_ptr<psvf::hal::TargetPositioner> positioner;
    std::unique_ptr<psvf::hal::InputDevice> input;
    if (std::string b = args.str("arm", "sim"); b != "none") {
      psvf::hal::ArmOptions o;
      o.backend = b;
      o.q0 = args.nums("arm-q0", {});
      o.sim_rate_hz = args.num("sim-rate", 2000.0);
      arm = psvf::hal::make_arm(o);
    }
    if (std::string b = args.str("positioner", "sim"); b != "none") {
      psvf::hal::PositionerOptions o;
      o.backend = b;
      positioner = psvf::hal::make_target_positioner(o);
    }
    if (std::string b = args.str("input", "sim"); b != "none") {
      psvf::hal::InputOptions o;
      o.backend = b;
      o.axes = args.nums("input-axes", {});
      o.script = args.str("input-script", "");
      o.rate_hz = args.num("input-rate", 100.0);
      o.loop = args.has("input-loop");
      o.log_path = args.str("input-log", "");
      o.log_channel = args.str("input-channel", "PSVF_GAMEPAD");
      o.device = args.str("evdev-device", "auto");
      o.mapping = args.str("evdev-map", "");
      input = psvf::hal::make_input_device(o);
    }
    const double duration = args.num("duration", 0.0);
    if (auto u = args.unused(); !u.empty()) throw std::invalid_argument("unknown option --" + u.front());
    psvf::bus::HalNode node(bus, std::move(arm), std::move(positioner), std::move(input), opt);
    node.run(duration);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "psvf-hal: %s\n", e.what());
    return 2;
  }
}
