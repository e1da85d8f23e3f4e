// psvf-fixture: the Positive-Span Virtual Fixture at the input tick (30 ms): gamepad -> phi,
// palm pose + trial target set -> delta*, filtered twist -> bus.
#include <cstdio>
#include <exception>

#include "node_main.hpp"
#include "psvf/bus/nodes.hpp"

namespace {
const char* kUsage = R"(usage: psvf-fixture [options]
  --process NAME           name on the status channel (default psvf-fixture)
  --lcm-url URL             LCM provider (default: $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0)
  --allow-routed-ttl        accept a udpm ttl above 1 (traffic beyond this subnet)
  --period S                input tick (default 0.03)
  --c-tau C | c1,...,c6     residual attenuation until a trial sets it (default 0.2)
  --method greedy|cone      (default greedy)
  --capacity M              largest number of fixture vectors (default 128)
  --input-timeout S         older gamepad samples read as zero (default 0.1)
  --coordinated             6-D pose fixture vectors instead of [linear | rotational]
  --rot-scale F             coordinated: weight of the rotation part (default 1)
  --linear-gain M/S         full stick deflection (default 0.1)
  --angular-gain RAD/S      (default 0.5)
  --corners c11,...,c66     6 x 6 corner directions, column-major (default: Sixaxis corners)
  --estop-key FILE          operator key for e-stop resets (mode 600; without it resets are refused)
  --duration S              exit after S seconds
)";
}

int main(int argc, char** argv) {
  return psvf::bus::detail::node_main(argc, argv, "psvf-fixture", kUsage, 0, [](psvf::bus::detail::NodeContext& ctx) {
    psvf::bus::Args& args = ctx.args;
    psvf::bus::FixtureOptions o;
    o.process = args.str("process", "psvf-fixture");
    o.period = args.num("period", 0.03);
    auto c = args.nums("c-tau", {0.2});
    if (c.size() == 1) c.assign(6, c[0]);
    if (c.size() != 6) throw std::invalid_argument("--c-tau: expected 1 or 6 values");
    o.c_tau = Eigen::Map<Eigen::VectorXd>(c.data(), 6);
    o.method = psvf::method_from_string(args.str("method", "greedy"));
    o.capacity = static_cast<int>(args.num("capacity", 128));
    o.input_timeout = args.num("input-timeout", 0.1);
    o.coordinated = args.has("coordinated");
    o.rot_scale = args.num("rot-scale", 1.0);
    const double lg = args.num("linear-gain", 0.1), ag = args.num("angular-gain", 0.5);
    auto corners = args.nums("corners", {});
    psvf::hal::CornerMapping mapping = psvf::hal::CornerMapping::sixaxis(lg, ag);
    if (!corners.empty()) {
      if (corners.size() % 6 != 0) throw std::invalid_argument("--corners: expected 6 x k numbers");
      Eigen::MatrixXd m = Eigen::Map<Eigen::MatrixXd>(corners.data(), 6, static_cast<Eigen::Index>(corners.size() / 6));
      mapping = psvf::hal::CornerMapping(m, lg, ag);
    }
    ctx.check_unused();
    psvf::bus::FixtureNode node(ctx.bus, mapping, o);
    node.run(ctx.duration);
  });
}
