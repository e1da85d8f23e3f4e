// psvf-hal: the hardware-abstraction layer process. Runs the chosen arm, target-positioner and
// input-device backends in real time and connects them to the LCM bus.
#include <cstdio>
#include <exception>
#include <iostream>

#include "node_main.hpp"
#include "psvf/bus/nodes.hpp"
#include "psvf/hal/factory.hpp"

namespace {
const char* kUsage = R"(usage: psvf-hal [options]
  --process NAME           name on the status channel (default psvf-hal)
  --lcm-url URL            LCM provider (default: $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0)
  --allow-routed-ttl       accept a udpm ttl above 1 (traffic beyond this subnet)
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
  --estop-key FILE          operator key for e-stop resets (mode 600; without it resets are refused)
  --duration S             exit after S seconds (0 = run until SIGINT/SIGTERM)
)";
}

int main(int argc, char** argv) {
  return psvf::bus::detail::node_main(argc, argv, "psvf-hal", kUsage, 80, [](psvf::bus::detail::NodeContext& ctx) {
    psvf::bus::Args& args = ctx.args;
    psvf::bus::HalOptions opt;
    opt.estop_key = ctx.estop_key;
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
    ctx.check_unused();
    psvf::bus::HalNode node(ctx.bus, std::move(arm), std::move(positioner), std::move(input), opt);
    node.run(ctx.duration);
  });
}
