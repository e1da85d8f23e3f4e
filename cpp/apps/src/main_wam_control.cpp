// psvf-wam-control: twist -> joint velocity -> joint PID at the arm's 500 Hz, through the bus,
// with the safety rules (twist watchdog, field validation, limits, workspace box, e-stop).
#include <cstdio>
#include <exception>

#include "node_main.hpp"
#include "psvf/bus/nodes.hpp"

namespace {
const char* kUsage = R"(usage: psvf-wam-control [options]
  --process NAME           name on the status channel (default psvf-wam-control)
  --lcm-url URL             LCM provider (default: $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0)
  --allow-routed-ttl        accept a udpm ttl above 1 (traffic beyond this subnet)
  --robot NAME|URDF         arm model (default wam); --frame NAME (default palm)
  --period S                control period (default 0.002)
  --twist-timeout S         hold without a valid twist (default 0.1, at most 0.1)
  --max-twist-age S         drop twists whose utime is further than this from our clock
                            (default 0.1; 0 = off, for hosts without synchronised clocks)
  --max-linear M/S          twists faster than this are dropped (default 0.5)
  --max-angular RAD/S       (default 2.0)
  --workspace x0,y0,z0,x1,y1,z1   palm box, m (default -0.2,-0.8,-0.1,1.0,0.8,1.2)
  --joint-margin RAD        stop this far from joint limits (default 0.05)
  --velocity-fraction F     share of qd_max commanded (default 0.8)
  --pid-bandwidth HZ        joint PID bandwidth (default 4)
  --brake-time S            stopping time constant of the joint velocities (default 0.006)
  --realtime                SCHED_FIFO where permitted
  --stats-file FILE         JSON loop statistics at exit
  --estop-key FILE          operator key for e-stop resets (mode 600; without it resets are refused)
  --duration S              exit after S seconds
)";
}

int main(int argc, char** argv) {
  return psvf::bus::detail::node_main(argc, argv, "psvf-wam-control", kUsage, 70, [](psvf::bus::detail::NodeContext& ctx) {
    psvf::bus::Args& args = ctx.args;
    psvf::bus::WamControlOptions o;
    o.estop_key = ctx.estop_key;
    o.process = args.str("process", "psvf-wam-control");
    o.robot = args.str("robot", "wam");
    o.frame = args.str("frame", "palm");
    o.period = args.num("period", 0.002);
    o.twist_timeout = args.num("twist-timeout", 0.1);
    o.max_twist_age = args.num("max-twist-age", 0.1);
    o.twist_limits.max_linear = args.num("max-linear", 0.5);
    o.twist_limits.max_angular = args.num("max-angular", 2.0);
    auto ws = args.nums("workspace", {-0.2, -0.8, -0.1, 1.0, 0.8, 1.2});
    if (ws.size() != 6) throw std::invalid_argument("--workspace: expected 6 numbers x0,y0,z0,x1,y1,z1");
    o.workspace_min = Eigen::Vector3d(ws[0], ws[1], ws[2]);
    o.workspace_max = Eigen::Vector3d(ws[3], ws[4], ws[5]);
    o.joint_margin = args.num("joint-margin", 0.05);
    o.velocity_fraction = args.num("velocity-fraction", 0.8);
    o.pid_bandwidth_hz = args.num("pid-bandwidth", 4.0);
    o.brake_time_constant = args.num("brake-time", 0.006);
    if (!(o.brake_time_constant >= 0.004))
      throw std::invalid_argument("--brake-time: must be >= 0.004 s (two control periods)");
    o.stats_file = args.str("stats-file", "");
    ctx.check_unused();
    psvf::bus::WamControlNode node(ctx.bus, o);
    node.run(ctx.duration);
  });
}
