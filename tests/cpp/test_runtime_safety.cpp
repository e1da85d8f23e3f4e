// The safety rules of psvf-wam-control, each tested on the real class over real LCM (UDP
// multicast on loopback, a port of its own per test): the test plays the HAL (joint state at
// 500 Hz) and the fixture (twists), and reads the joint commands.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include "psvf/bus/nodes.hpp"
#include "psvf/hal/sim_devices.hpp"
#include "psvf/robot_model.hpp"

using namespace psvf;
using namespace psvf::bus;
using Cmd = psvf_lcm::joint_command_t;

namespace {

std::string test_url() {
  std::random_device rd;
  const int port = 20000 + int((rd() ^ unsigned(::getpid()) * 2654435761u) % 30000u);
  return "udpm://239.255.76.67:" + std::to_string(port) + "?ttl=0";
}

struct Rig {
  std::string url = test_url();
  Bus node_bus{url};
  std::unique_ptr<WamControlNode> node;
  std::thread thread;
  lcm::LCM lc{url};
  std::mutex mu;
  std::vector<Cmd> cmds;
  std::vector<psvf_lcm::status_t> statuses;
  RobotModel model{robot_urdf_path("wam"), "palm"};
  Eigen::VectorXd q = hal::SimWam::home();
  int64_t seq = 0;
  int64_t twist_seq = 0;
  using Clock = std::chrono::steady_clock;
  std::map<int64_t, Clock::time_point> state_time;  // seq -> when published
  Clock::time_point last_twist;

  explicit Rig(WamControlOptions o = {}) {
    node = std::make_unique<WamControlNode>(node_bus, o);
    lc.subscribe(channels::kWamCommand, &Rig::on_cmd, this);
    lc.subscribe(status_channel("psvf-wam-control"), &Rig::on_status, this);
    thread = std::thread([this] { node->run(30.0); });
  }
  ~Rig() {
    node->request_stop();
    thread.join();
  }
  void on_cmd(const lcm::ReceiveBuffer*, const std::string&, const Cmd* m) {
    std::lock_guard<std::mutex> l(mu);
    cmds.push_back(*m);
  }
  void on_status(const lcm::ReceiveBuffer*, const std::string&, const psvf_lcm::status_t* m) {
    std::lock_guard<std::mutex> l(mu);
    statuses.push_back(*m);
  }
  void state() {
    psvf_lcm::joint_state_t s{};
    s.utime = now_utime();
    s.seq = ++seq;
    s.num_joints = int(q.size());
    s.position.assign(q.data(), q.data() + q.size());
    s.velocity.assign(q.size(), 0.0);
    s.effort.assign(q.size(), 0.0);
    state_time[s.seq] = Clock::now();
    lc.publish(channels::kWamState, &s);
  }
  void twist(const std::array<double, 6>& v) {
    psvf_lcm::twist_cmd_t t{};
    t.utime = now_utime();
    t.seq = ++twist_seq;
    for (int i = 0; i < 6; ++i) t.v[i] = t.phi[i] = v[i];
    last_twist = Clock::now();
    lc.publish(channels::kTwist, &t);
  }
  void estop(bool engaged, bool reset) {
    psvf_lcm::estop_t e{};
    e.utime = now_utime();
    e.engaged = engaged;
    e.reset = reset;
    e.source = "test";
    lc.publish(channels::kEstop, &e);
  }
  /// Plays the HAL for `ms` milliseconds: a state every 2 ms, commands collected.
  void run_for(int ms, const std::array<double, 6>* v = nullptr, int twist_every_ms = 30) {
    auto t0 = std::chrono::steady_clock::now();
    int k = 0;
    while (std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(ms)) {
      if (v && k % (twist_every_ms / 2) == 0) twist(*v);
      state();
      ++k;
      auto until = t0 + std::chrono::microseconds(2000 * k);
      while (std::chrono::steady_clock::now() < until) lc.handleTimeout(1);
    }
    for (int i = 0; i < 20; ++i) lc.handleTimeout(1);
  }
  std::vector<Cmd> take() {
    std::lock_guard<std::mutex> l(mu);
    std::vector<Cmd> out;
    out.swap(cmds);
    return out;
  }
  int64_t counter(const std::string& name) {
    std::lock_guard<std::mutex> l(mu);
    if (statuses.empty()) return -1;
    const auto& s = statuses.back();
    for (int i = 0; i < s.num_counters; ++i)
      if (s.counter_names[i] == name) return s.counter_values[i];
    return 0;
  }
  /// Palm twist that velocity_desired of `c` produces at the current q.
  Eigen::Matrix<double, 6, 1> palm_twist(const Cmd& c) {
    Eigen::VectorXd qd = Eigen::Map<const Eigen::VectorXd>(c.velocity_desired.data(), c.num_joints);
    return model.jacobian(q) * qd;
  }
};

void expect_safe(const std::vector<Cmd>& cmds, const RobotModel& model) {
  for (const auto& c : cmds) {
    ASSERT_EQ(c.num_joints, model.n_joints());
    for (int i = 0; i < c.num_joints; ++i) {
      ASSERT_TRUE(std::isfinite(c.torque[i]) && std::isfinite(c.velocity_desired[i]) &&
                  std::isfinite(c.position_desired[i]));
      ASSERT_LE(std::abs(c.torque[i]), model.tau_max()[i] + 1e-12);
      ASSERT_LE(std::abs(c.velocity_desired[i]), model.qd_max()[i] + 1e-12);
    }
  }
}

bool all_mode(const std::vector<Cmd>& v, int8_t mode, std::size_t from = 0) {
  if (v.size() <= from) return false;
  for (std::size_t i = from; i < v.size(); ++i)
    if (v[i].mode != mode) return false;
  return true;
}

const std::array<double, 6> kForward{0.05, 0.0, 0.0, 0.0, 0.0, 0.0};

}  // namespace

TEST(RuntimeSafety, TwistWatchdogHoldsAfter100msAndResumes) {
  Rig r;
  r.run_for(100);
  auto c = r.take();
  ASSERT_GT(c.size(), 30u);
  EXPECT_TRUE(all_mode(c, Cmd::MODE_HOLD));  // no twist yet
  r.run_for(300, &kForward);
  c = r.take();
  ASSERT_GT(c.size(), 100u);
  EXPECT_TRUE(all_mode(c, Cmd::MODE_TRACK, 10));
  EXPECT_NEAR(r.palm_twist(c.back())[0], 0.05, 2e-3);  // the commanded joint velocity realises the twist
  // Twists stop: TRACK for at most 100 ms (+ one 2 ms period and jitter), then HOLD with zero velocity.
  r.run_for(300);
  c = r.take();
  ASSERT_GT(c.size(), 100u);
  std::size_t first_hold = 0;
  while (first_hold < c.size() && c[first_hold].mode == Cmd::MODE_TRACK) ++first_hold;
  ASSERT_LT(first_hold, c.size());
  ASSERT_GT(first_hold, 0u);
  auto ms_after_twist = [&](const Cmd& m) {
    return std::chrono::duration<double, std::milli>(r.state_time.at(m.state_seq) - r.last_twist).count();
  };
  // Every state more than 100 ms (+ 2 ms of delivery slack) after the last twist is answered
  // with HOLD, every state well within 100 ms with TRACK.
  for (const auto& m : c) {
    const double dt = ms_after_twist(m);
    if (dt > 102.0) {
      EXPECT_EQ(int(m.mode), int(Cmd::MODE_HOLD)) << dt;
    }
    if (dt < 85.0) {  // margin for the node thread being scheduled late on a loaded machine
      EXPECT_EQ(int(m.mode), int(Cmd::MODE_TRACK)) << dt;
    }
  }
  EXPECT_LE(ms_after_twist(c[first_hold - 1]), 102.0);
  EXPECT_TRUE(all_mode(c, Cmd::MODE_HOLD, first_hold));
  for (std::size_t i = first_hold; i < c.size(); ++i)
    for (double v : c[i].velocity_desired) EXPECT_EQ(v, 0.0);
  // The next valid twist resumes.
  r.run_for(100, &kForward);
  c = r.take();
  EXPECT_TRUE(all_mode(c, Cmd::MODE_TRACK, 5));
  expect_safe(c, r.model);
}

TEST(RuntimeSafety, NonFiniteAndOutOfRangeFieldsAreDroppedAndCounted) {
  Rig r;
  const double nan = std::nan("");
  const std::array<double, 6> bad_nan{nan, 0, 0, 0, 0, 0}, bad_inf{0, 0, 0, 0, INFINITY, 0},
      too_fast{0.9, 0, 0, 0, 0, 0}, spin{0, 0, 0, 0, 0, 5.0};
  for (const auto* v : {&bad_nan, &bad_inf, &too_fast, &spin}) r.run_for(120, v);
  // Garbage joint states too.
  for (int i = 0; i < 20; ++i) {
    psvf_lcm::joint_state_t s{};
    s.num_joints = 7;
    s.position.assign(7, nan);
    s.velocity.assign(7, 0.0);
    s.effort.assign(7, 0.0);
    r.lc.publish(channels::kWamState, &s);
    const char junk[] = "definitely not an LCM message";
    r.lc.publish(channels::kWamState, junk, sizeof(junk));
    r.lc.publish(channels::kTwist, junk, sizeof(junk));
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  r.run_for(400);  // status heartbeats are 5 Hz
  auto c = r.take();
  EXPECT_TRUE(all_mode(c, Cmd::MODE_HOLD));  // nothing bad was ever used
  expect_safe(c, r.model);
  EXPECT_GE(r.counter("drop.PSVF_TWIST.non_finite"), 8);
  EXPECT_GE(r.counter("drop.PSVF_TWIST.out_of_range"), 8);
  EXPECT_EQ(r.counter("drop.WAM_STATE.non_finite"), 20);
  EXPECT_EQ(r.counter("drop.WAM_STATE.decode") + r.counter("drop.WAM_STATE.bad_lengths"), 20);
  EXPECT_EQ(r.counter("drop.PSVF_TWIST.decode"), 20);
  std::lock_guard<std::mutex> l(r.mu);
  ASSERT_FALSE(r.statuses.empty());
  EXPECT_GE(r.statuses.back().messages_dropped, 76);
}

TEST(RuntimeSafety, EstopStopsWithinOnePeriodAndLatches) {
  Rig r;
  r.run_for(200, &kForward);
  auto c = r.take();
  ASSERT_TRUE(all_mode(c, Cmd::MODE_TRACK, 10));
  r.estop(true, false);
  for (int i = 0; i < 5; ++i) r.lc.handleTimeout(1);
  const int64_t seq_at_estop = r.seq;
  r.run_for(200, &kForward);  // twists keep coming: the latch must hold
  c = r.take();
  ASSERT_GT(c.size(), 50u);
  std::size_t i = 0;
  while (i < c.size() && c[i].state_seq <= seq_at_estop) ++i;
  ASSERT_LT(i, c.size());
  // The answer to the first state after the e-stop already stops: zero velocity, hold.
  EXPECT_TRUE(all_mode(c, Cmd::MODE_ESTOP, i));
  EXPECT_EQ(c[i].state_seq, seq_at_estop + 1);
  for (std::size_t k = i; k < c.size(); ++k)
    for (double v : c[k].velocity_desired) EXPECT_EQ(v, 0.0);
  // Reset alone does not move the arm: only a twist received after it does.
  r.estop(false, true);
  r.run_for(60);
  c = r.take();
  EXPECT_TRUE(all_mode(c, Cmd::MODE_HOLD, 5));
  r.run_for(100, &kForward);
  c = r.take();
  EXPECT_TRUE(all_mode(c, Cmd::MODE_TRACK, 5));
  expect_safe(c, r.model);
}

TEST(RuntimeSafety, WorkspaceBoxStopsOutwardMotion) {
  RobotModel model(robot_urdf_path("wam"), "palm");
  const Eigen::Vector3d palm = model.fk(hal::SimWam::home()).translation();
  WamControlOptions o;
  o.workspace_min = palm - Eigen::Vector3d(0.3, 0.3, 0.3);
  o.workspace_max = palm + Eigen::Vector3d(-0.001, 0.3, 0.3);  // the palm is on the +x face
  Rig r(o);
  const std::array<double, 6> out_and_up{0.05, 0.0, 0.03, 0, 0, 0}, in{-0.05, 0, 0, 0, 0, 0};
  r.run_for(200, &out_and_up);
  auto c = r.take();
  ASSERT_TRUE(all_mode(c, Cmd::MODE_TRACK, 10));
  const auto v = r.palm_twist(c.back());
  EXPECT_NEAR(v[0], 0.0, 1e-3);   // outward component removed
  EXPECT_NEAR(v[2], 0.03, 2e-3);  // motion along the face kept
  r.run_for(100, &in);
  c = r.take();
  EXPECT_NEAR(r.palm_twist(c.back())[0], -0.05, 2e-3);  // inward is allowed
  EXPECT_GT(r.counter("limit.workspace"), 0);
}

TEST(RuntimeSafety, JointLimitsAreEnforced) {
  Rig r;
  // Put joint 4 (elbow) 0.01 rad inside its upper limit, in the margin.
  r.q[3] = r.model.q_max()[3] - 0.01;
  // A twist that needs the elbow to move in both signs over time: just check no velocity
  // pushes joint 4 further up, and torques/velocities stay in their limits.
  const std::array<double, 6> a{0.05, 0.05, 0.05, 0.2, 0, 0}, b{-0.05, -0.05, -0.05, -0.2, 0, 0};
  r.run_for(150, &a);
  r.run_for(150, &b);
  auto c = r.take();
  ASSERT_GT(c.size(), 100u);
  for (const auto& m : c) EXPECT_LE(m.velocity_desired[3], 0.0);
  expect_safe(c, r.model);
  // A joint state beyond the limits (+0.2 rad tolerance) is not trusted.
  r.q[3] = r.model.q_max()[3] + 0.5;
  r.run_for(50);
  EXPECT_TRUE(r.take().empty());
  r.run_for(300);
  EXPECT_GE(r.counter("drop.WAM_STATE.out_of_range"), 20);
}
