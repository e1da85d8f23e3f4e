// psvf-wam-control runs the same control law as the in-process pipeline: the node (over real LCM,
// on a port of its own) is fed joint states that vary every tick and twists, and every joint
// command it publishes is compared with a psvf::CartesianVelocityController built here by hand
// with the options the runtime documents (docs/runtime.md), fed the same inputs in the same order.
// If the app's law or its configuration drifts from the shared class, this test fails.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include "psvf/bus/nodes.hpp"
#include "psvf/robot/cartesian_velocity_controller.hpp"
#include "psvf/hal/sim_devices.hpp"
#include "psvf/robot/robot_model.hpp"
#include "runtime_test_util.hpp"

using namespace psvf;
using namespace psvf::bus;
using Cmd = psvf_lcm::joint_command_t;

namespace {

struct State {
  Eigen::VectorXd q, qd;
};

}  // namespace

TEST(RuntimeControlLaw, NodeCommandsEqualCartesianVelocityControllerTickByTick) {
  const std::string url = test_url();
  Bus node_bus{url};
  WamControlOptions o;  // defaults: the documented configuration
  WamControlNode node(node_bus, o);
  lcm::LCM lc{url};
  std::mutex mu;
  std::vector<Cmd> cmds;
  struct Sub {
    std::mutex* mu;
    std::vector<Cmd>* cmds;
    void on(const lcm::ReceiveBuffer*, const std::string&, const Cmd* m) {
      std::lock_guard<std::mutex> l(*mu);
      cmds->push_back(*m);
    }
  } sub{&mu, &cmds};
  // Every command is needed: a queue deep enough for this thread falling behind on a loaded host.
  lc.subscribe(channels::kWamCommand, &Sub::on, &sub)->setQueueCapacity(10000);
  std::thread th([&] { node.run(30.0); });

  const RobotModel model(robot_urdf_path("wam"), "palm");
  const Eigen::VectorXd home = hal::SimWam::home();
  std::map<int64_t, State> states;
  std::map<int64_t, Eigen::Matrix<double, 6, 1>> twists;
  int64_t seq = 0, twist_seq = 0;
  // Phases (ms): 0–100 no twist (HOLD), 100–400 twists every 30 ms (TRACK), 400–650 none with the
  // arm moving (brake), 650–800 arm at rest (hold where it stopped).
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < 400; ++k) {
    const int ms = 2 * k;
    if (ms >= 100 && ms < 400 && k % 15 == 0) {
      psvf_lcm::twist_cmd_t t{};
      t.utime = now_utime();
      t.seq = ++twist_seq;
      const double s = 0.5 + 0.5 * std::sin(0.3 * twist_seq);
      const double v[6] = {0.05 * s, -0.03, 0.02 * s, 0.1 * s, -0.05, 0.08};
      Eigen::Matrix<double, 6, 1> tv;
      for (int i = 0; i < 6; ++i) t.v[i] = t.phi[i] = tv[i] = v[i];
      twists[t.seq] = tv;
      lc.publish(channels::kTwist, &t);
    }
    State st;
    st.q = home;
    st.qd = Eigen::VectorXd::Zero(7);
    const double amp = ms < 650 ? 0.2 : 0.001;  // rad/s
    for (int i = 0; i < 7; ++i) {
      st.q[i] += 0.1 * std::sin(0.01 * k + i);  // moves M(q): the scheduled gains change every tick
      st.qd[i] = amp * std::cos(0.05 * k + 2 * i);
    }
    psvf_lcm::joint_state_t s{};
    s.utime = now_utime();
    s.seq = ++seq;
    s.num_joints = 7;
    s.position.assign(st.q.data(), st.q.data() + 7);
    s.velocity.assign(st.qd.data(), st.qd.data() + 7);
    s.effort.assign(7, 0.0);
    states[s.seq] = st;
    lc.publish(channels::kWamState, &s);
    const auto until = t0 + std::chrono::microseconds(2000 * (k + 1));
    while (std::chrono::steady_clock::now() < until) lc.handleTimeout(1);
  }
  for (int i = 0; i < 50; ++i) lc.handleTimeout(1);
  node.request_stop();
  th.join();

  std::lock_guard<std::mutex> l(mu);
  ASSERT_GT(cmds.size(), 350u);
  // The replay needs every state answered, in order.
  for (std::size_t i = 0; i < cmds.size(); ++i) ASSERT_EQ(cmds[i].state_seq, int64_t(i + 1));

  // The shared class, configured as docs/runtime.md says psvf-wam-control configures it.
  TwistSolverOptions so;
  so.velocity_fraction = 0.8;
  JointPidOptions po;
  po.dt = 0.002;
  po.scheduled_bandwidth_hz = 4.0;
  CartesianLimitOptions lim;
  lim.enabled = true;
  lim.joint_margin = 0.05;
  lim.velocity_fraction = 0.8;
  CartesianVelocityController ctl(model, JointPidGains::from_model(model, 4.0), "palm", so, po, lim);
  const double brake_T = 0.006;

  bool prev_track = false, braking = false;
  int n_track = 0, n_brake = 0, n_hold = 0;
  Eigen::VectorXd tau(7);
  for (const Cmd& c : cmds) {
    const State& st = states.at(c.state_seq);
    const bool track = c.mode == Cmd::MODE_TRACK;
    if (!track && prev_track) braking = true;
    if (track) braking = false;
    if (braking && st.qd.cwiseAbs().maxCoeff() < 0.01) {
      braking = false;
      ASSERT_EQ(ctl.hold(st.q), Status::kOk);
    }
    prev_track = track;
    if (braking) {
      ctl.brake(st.q, st.qd, brake_T, tau);
      ++n_brake;
    } else {
      Eigen::Matrix<double, 6, 1> v = Eigen::Matrix<double, 6, 1>::Zero();
      if (track) {
        v = twists.at(c.twist_seq);
        ++n_track;
      } else {
        ++n_hold;
      }
      ctl.update(v, st.q, st.qd, tau);
    }
    const Eigen::VectorXd& sp = ctl.pid().setpoint();
    const Eigen::VectorXd& vr = ctl.pid().velocity_setpoint();
    for (int i = 0; i < 7; ++i) {
      ASSERT_DOUBLE_EQ(c.torque[i], tau[i]) << "state " << c.state_seq << " joint " << i;
      ASSERT_DOUBLE_EQ(c.position_desired[i], sp[i]) << "state " << c.state_seq << " joint " << i;
      ASSERT_DOUBLE_EQ(c.velocity_desired[i], track ? vr[i] : 0.0) << "state " << c.state_seq << " joint " << i;
    }
  }
  // All three regimes were compared, and the scheduled gains really moved with q.
  EXPECT_GT(n_track, 100);
  EXPECT_GT(n_brake, 20);
  EXPECT_GT(n_hold, 40);
  const JointPidGains fixed = JointPidGains::from_model(model, 4.0);
  EXPECT_GT((ctl.pid().gains().kp - fixed.kp).cwiseAbs().maxCoeff(), 1e-3);
}
