// The safety rules of psvf-wam-control, each tested on the real class over real LCM (UDP
// multicast on loopback, a port of its own per test): the test plays the HAL (joint state at
// 500 Hz) and the fixture (twists), and reads the joint commands.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>
#include <pthread.h>
#include <sched.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>

#include <atomic>
#include <chrono>
#include <functional>
#include <limits>
#include <cmath>
#include <map>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include "psvf/bus/nodes.hpp"
#include "psvf/hal/sim_devices.hpp"
#include "psvf/robot/robot_model.hpp"
#include "runtime_test_util.hpp"

using namespace psvf;
using namespace psvf::bus;
using Cmd = psvf_lcm::joint_command_t;

namespace {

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
  Eigen::VectorXd qd = Eigen::VectorXd::Zero(7);  // joint velocities the fake HAL reports
  int64_t seq = 0;
  int64_t hal_instance = 42;  // the instance id the fake HAL's states carry
  int64_t twist_seq = 0;
  using Clock = std::chrono::steady_clock;
  std::map<int64_t, Clock::time_point> state_time;  // seq -> when published
  Clock::time_point last_twist;
  int64_t last_twist_utime = 0;  // its utime (sender's clock, µs)

  std::vector<uint8_t> key = test_key();
  static WamControlOptions with_key(WamControlOptions o) {
    if (o.estop_key.empty()) o.estop_key = test_key();
    return o;
  }
  static std::vector<uint8_t> test_key() {
    std::vector<uint8_t> k(32);
    for (int i = 0; i < 32; ++i) k[i] = static_cast<uint8_t>(7 * i + 1);
    return k;
  }
  int saved_policy = SCHED_OTHER;
  sched_param saved_param{};
  explicit Rig(WamControlOptions o = {}) {
    node = std::make_unique<WamControlNode>(node_bus, with_key(o));
    // Queues deep enough for the test thread falling behind on a loaded host (LCM's default is 30).
    lc.subscribe(channels::kWamCommand, &Rig::on_cmd, this)->setQueueCapacity(10000);
    lc.subscribe(status_channel("psvf-wam-control"), &Rig::on_status, this)->setQueueCapacity(1000);
    // As deployed (psvf-hal --realtime at 80, psvf-wam-control --realtime at 70) where the host
    // grants SCHED_FIFO; the same bounds are asserted under normal scheduling where it does not.
    pthread_getschedparam(pthread_self(), &saved_policy, &saved_param);
    enable_realtime(80);
    thread = std::thread([this] {
      enable_realtime(70);
      node->run(30.0);
    });
  }
  ~Rig() {
    node->request_stop();
    thread.join();
    pthread_setschedparam(pthread_self(), saved_policy, &saved_param);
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
    s.instance_id = hal_instance;
    s.num_joints = int(q.size());
    s.position.assign(q.data(), q.data() + q.size());
    s.velocity.assign(qd.data(), qd.data() + qd.size());
    s.effort.assign(q.size(), 0.0);
    state_time[s.seq] = Clock::now();
    lc.publish(channels::kWamState, &s);
  }
  /// A twist stamped `age_us` before now (negative: in the future).
  void twist(const std::array<double, 6>& v, int64_t age_us = 0) {
    psvf_lcm::twist_cmd_t t{};
    t.utime = now_utime() - age_us;
    t.seq = ++twist_seq;
    for (int i = 0; i < 6; ++i) t.v[i] = t.phi[i] = v[i];
    last_twist = Clock::now();
    last_twist_utime = t.utime;
    lc.publish(channels::kTwist, &t);
  }
  /// Publishes an e-stop message; a reset is signed with `signing_key` (default: the node's key).
  psvf_lcm::estop_t estop(bool engaged, bool reset, const std::vector<uint8_t>* signing_key = nullptr,
                          int64_t utime = 0) {
    psvf_lcm::estop_t e{};
    e.utime = utime ? utime : now_utime();
    e.engaged = engaged;
    e.reset = reset;
    e.source = "test";
    e.nonce = static_cast<int64_t>(e.utime * 31 + 17);
    if (reset) {
      const auto tag = estop_tag(e, signing_key ? *signing_key : key);
      std::copy(tag.begin(), tag.end(), e.tag);
    }
    lc.publish(channels::kEstop, &e);
    return e;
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
  /// Handles the bus until the command answering state `seq` is in (at most `timeout_ms`): on a
  /// loaded host the node's answers to the last states can still be on their way after run_for.
  bool await_answer(int64_t seq, int timeout_ms = 1000) {
    const auto until = Clock::now() + std::chrono::milliseconds(timeout_ms);
    while (Clock::now() < until) {
      {
        std::lock_guard<std::mutex> l(mu);
        if (!cmds.empty() && cmds.back().state_seq >= seq) return true;
      }
      lc.handleTimeout(1);
    }
    return false;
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
  // Every state published more than 100 ms (+ 2 ms of slack) after the last twist is answered
  // with HOLD; every command the controller made well within 100 ms of the twist's send time
  // (its own clock at publication, which a delayed delivery of the state on a loaded machine
  // moves later, so the claim does not depend on that delay) is TRACK.
  for (const auto& m : c) {
    const double dt = ms_after_twist(m);
    if (dt > 102.0) {
      EXPECT_EQ(int(m.mode), int(Cmd::MODE_HOLD)) << dt;
    }
    const double decided = double(m.utime - r.last_twist_utime) * 1e-3;
    if (decided < 95.0) {
      EXPECT_EQ(int(m.mode), int(Cmd::MODE_TRACK)) << decided;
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
  const int64_t first = r.seq + 1;
  r.run_for(150, &a);
  r.run_for(150, &b);
  const bool answered = r.await_answer(r.seq);
  auto c = r.take();
  const int64_t published = r.seq - first + 1;
  ASSERT_GT(c.size(), 100u) << "answers to " << published << " states (last answered: " << answered << ")";
  for (const auto& m : c) EXPECT_LE(m.velocity_desired[3], 0.0);
  expect_safe(c, r.model);
  // A joint state beyond the limits (+0.2 rad tolerance) is not trusted: no command answers one.
  // (Answers to the in-range states above may still be on their way when the host is loaded.)
  r.q[3] = r.model.q_max()[3] + 0.5;
  const int64_t last_in_range = r.seq;
  r.run_for(50);
  c = r.take();
  EXPECT_TRUE(std::none_of(c.begin(), c.end(), [&](const Cmd& m) { return m.state_seq > last_in_range; }));
  r.run_for(300);
  EXPECT_GE(r.counter("drop.WAM_STATE.out_of_range"), 20);
}

TEST(RuntimeSafety, TorqueLimitsAreEnforced) {
  Rig r;
  r.run_for(150, &kForward);
  ASSERT_TRUE(all_mode(r.take(), Cmd::MODE_TRACK, 10));
  // The arm reports running at 2.5 x its velocity limits (accepted: within 3 x), and the twists
  // stop: braking asks τ = g − M q̇ / 6 ms, far beyond the motors. Every command stays within
  // tau_max, and the clamp is really hit (some joint at exactly ±tau_max).
  r.qd = r.model.qd_max() * 2.5;
  r.run_for(250);
  auto c = r.take();
  ASSERT_GT(c.size(), 80u);
  expect_safe(c, r.model);
  int at_limit = 0;
  for (const auto& m : c)
    for (int i = 0; i < m.num_joints; ++i)
      if (std::abs(m.torque[i]) == r.model.tau_max()[i]) ++at_limit;
  EXPECT_GT(at_limit, 50);
  EXPECT_GT(r.counter("limit.torque"), 0);
}

TEST(RuntimeSafety, JointStateOfTheWrongArmIsDropped) {
  Rig r;
  for (int n : {0, 6, 8}) {
    psvf_lcm::joint_state_t s{};
    s.utime = now_utime();
    s.seq = 1;
    s.num_joints = n;
    s.position.assign(n, 0.0);
    s.velocity.assign(n, 0.0);
    s.effort.assign(n, 0.0);
    for (int k = 0; k < 10; ++k) r.lc.publish(channels::kWamState, &s);
  }
  for (int i = 0; i < 50; ++i) r.lc.handleTimeout(1);
  EXPECT_TRUE(r.take().empty());  // no command answers a state of another arm
  r.run_for(300);                 // real states are answered; heartbeats carry the count
  EXPECT_GT(r.take().size(), 50u);
  EXPECT_EQ(r.counter("drop.WAM_STATE.out_of_range"), 30);
}

// A twist's utime is the sender's clock: a replayed or long-delayed twist, or one from the future
// (corrupt, or a sender whose clock is off), is not a command; one sent 80 ms ago is valid for
// the 20 ms left of its 100 ms, not for 100 ms from its arrival.
TEST(RuntimeSafety, StaleAndFutureTwistsAreDropped) {
  Rig r;
  const auto stale = [&](int64_t age_us) {
    auto t0 = Rig::Clock::now();
    int k = 0;
    while (Rig::Clock::now() - t0 < std::chrono::milliseconds(150)) {
      if (k % 15 == 0) r.twist(kForward, age_us);
      r.state();
      ++k;
      auto until = t0 + std::chrono::microseconds(2000 * k);
      while (Rig::Clock::now() < until) r.lc.handleTimeout(1);
    }
  };
  for (int64_t age : {int64_t(150'000), int64_t(10'000'000), int64_t(-150'000), int64_t(-10'000'000)}) {
    stale(age);
    auto c = r.take();
    ASSERT_GT(c.size(), 40u);
    EXPECT_TRUE(all_mode(c, Cmd::MODE_HOLD)) << "twist aged " << age << " us was used";
  }
  // Extreme utimes (garbage) are no trouble either.
  for (int64_t u : {std::numeric_limits<int64_t>::min(), std::numeric_limits<int64_t>::max(), int64_t(0)}) {
    psvf_lcm::twist_cmd_t t{};
    t.utime = u;
    t.seq = 1;
    t.v[0] = 0.05;
    r.lc.publish(channels::kTwist, &t);
  }
  r.run_for(300);
  EXPECT_TRUE(all_mode(r.take(), Cmd::MODE_HOLD));
  EXPECT_EQ(r.counter("drop.PSVF_TWIST.stale"), r.twist_seq + 3);  // every one of them, counted

  // One twist sent 80 ms ago: at most ~20 ms of TRACK (+ slack for a loaded machine), then HOLD.
  r.twist(kForward, 80'000);
  r.run_for(100);
  auto c = r.take();
  ASSERT_GT(c.size(), 30u);
  std::size_t track = 0;
  for (const auto& m : c) track += m.mode == Cmd::MODE_TRACK;
  EXPECT_LE(track, 15u);  // 20 ms = 10 states; 100 ms from arrival would be ~50
  EXPECT_EQ(int(c.back().mode), int(Cmd::MODE_HOLD));
  // A current twist is used at once.
  r.run_for(100, &kForward);
  EXPECT_TRUE(all_mode(r.take(), Cmd::MODE_TRACK, 5));
}

TEST(RuntimeSafety, OptionsThatRelaxTheRulesAreRefused) {
  Bus bus(test_url());
  auto refused = [&](const std::function<void(WamControlOptions&)>& change, const char* word) {
    WamControlOptions o;
    change(o);
    try {
      WamControlNode n(bus, o);
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
      return true;
    }
    return false;
  };
  const double nan = std::nan("");
  EXPECT_TRUE(refused([](auto& o) { o.twist_timeout = 0.5; }, "twist_timeout"));
  EXPECT_TRUE(refused([&](auto& o) { o.twist_timeout = nan; }, "twist_timeout"));
  EXPECT_TRUE(refused([](auto& o) { o.twist_timeout = 0.0; }, "twist_timeout"));
  EXPECT_TRUE(refused([](auto& o) { o.max_twist_age = -1.0; }, "max_twist_age"));
  EXPECT_TRUE(refused([](auto& o) { o.twist_limits.max_linear = INFINITY; }, "max_linear"));
  EXPECT_TRUE(refused([](auto& o) { o.twist_limits.max_angular = -1.0; }, "max_angular"));
  EXPECT_TRUE(refused([](auto& o) { o.workspace_min[1] = o.workspace_max[1] + 0.1; }, "workspace_min[1]"));
  EXPECT_TRUE(refused([&](auto& o) { o.workspace_max[2] = nan; }, "workspace_min[2]"));
  EXPECT_TRUE(refused([](auto& o) { o.joint_margin = -0.1; }, "joint_margin"));
  EXPECT_TRUE(refused([](auto& o) { o.velocity_fraction = 1.5; }, "velocity_fraction"));
  EXPECT_TRUE(refused([](auto& o) { o.period = 0.0; }, "period"));
  EXPECT_TRUE(refused([](auto& o) { o.brake_time_constant = 0.001; }, "brake_time_constant"));
  EXPECT_TRUE(refused([](auto& o) { o.pid_bandwidth_hz = 0.0; }, "pid_bandwidth_hz"));
  EXPECT_FALSE(refused([](auto& o) { o.twist_timeout = 0.05; }, ""));  // tightening is fine
  EXPECT_FALSE(refused([](auto& o) { o.max_twist_age = 0.0; }, ""));   // off: hosts without clock sync

  HalOptions h;
  h.command_timeout = 1.0;  // the device would replay a dead controller's torque for a second
  EXPECT_THROW(HalNode(bus, nullptr, nullptr, nullptr, h), std::invalid_argument);
  h = HalOptions{};
  h.period = -0.002;
  EXPECT_THROW(HalNode(bus, nullptr, nullptr, nullptr, h), std::invalid_argument);
}

// The HAL applies only commands that answer its own recent states: a replayed or foreign
// WAM_COMMAND (valid in every field) is dropped as stale, and never applied as a late command.
TEST(RuntimeSafety, HalAppliesOnlyAnswersToItsOwnRecentStates) {
  const std::string url = test_url();
  Bus bus(url);
  auto arm = std::make_unique<hal::SimWam>();
  const Eigen::VectorXd tau_max = arm->limits().tau_max;
  HalNode node(bus, std::move(arm), nullptr, nullptr, HalOptions{});
  // This thread runs the HAL's loop: as deployed (psvf-hal --realtime at 80) where the host grants
  // SCHED_FIFO, so that a late command is applied within its command_timeout of 20 ms.
  struct Realtime {
    int policy = SCHED_OTHER;
    sched_param param{};
    Realtime() {
      pthread_getschedparam(pthread_self(), &policy, &param);
      enable_realtime(80);
    }
    ~Realtime() { pthread_setschedparam(pthread_self(), policy, &param); }
  } realtime;
  lcm::LCM lc(url);
  // Each command must reach the HAL in the period of the state it was sent after: one delivered
  // a period late would answer the next state (a "future" seq + 1 would then be current). The
  // test sees each command on the HAL's own bus, in the same dispatch as the HAL's handler.
  int64_t commands_seen = 0;
  bus.subscribe<Cmd>(channels::kWamCommand, [&](const Cmd&, int64_t) {
    ++commands_seen;
    return Reject::kNone;
  });
  int64_t commands_sent = 0;
  auto command = [&](int64_t state_seq) {
    Cmd c{};
    c.utime = now_utime();
    c.state_seq = state_seq;
    c.num_joints = 7;
    c.torque.assign(7, 0.0);
    c.torque[0] = tau_max[0];  // a valid, large torque
    c.position_desired.assign(7, 0.0);
    c.velocity_desired.assign(7, 0.0);
    lc.publish(channels::kWamCommand, &c);
    ++commands_sent;
  };
  auto period = [&](int64_t state_seq_offset, int64_t& seq) {
    node.tick();
    ++seq;  // the state just published
    command(seq + state_seq_offset);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    const int64_t give_up = monotonic_ns() + 2'000'000'000;  // a lost datagram fails, not hangs
    while (commands_seen < commands_sent && monotonic_ns() < give_up) bus.handle_until(monotonic_ns() + 100'000);
    ASSERT_EQ(commands_seen, commands_sent) << "a command was not delivered within 2 s";
  };
  int64_t seq = 0;
  int sent = 0;
  for (int64_t off : {int64_t(1), int64_t(1000), int64_t(-100), int64_t(-1'000'000)})
    for (int k = 0; k < 10; ++k, ++sent) period(off, seq);
  node.tick();
  EXPECT_EQ(bus.counters().get("drop.WAM_COMMAND.stale"), sent);
  EXPECT_EQ(bus.counters().get("arm.late_command"), 0);
  EXPECT_GE(bus.counters().get("arm.hold_watchdog"), 1);
  // Answers to the current or a recent state are used (late ones too).
  ++seq;
  for (int k = 0; k < 10; ++k) period(-1, seq);
  EXPECT_EQ(bus.counters().get("drop.WAM_COMMAND.stale"), sent);
  EXPECT_GE(bus.counters().get("arm.late_command"), 9);
}

TEST(RuntimeSafety, EstopResetNeedsTheOperatorsFreshTag) {
  Rig r;
  r.run_for(100, &kForward);
  r.take();
  r.estop(true, false);
  r.run_for(60, &kForward);
  ASSERT_TRUE(all_mode(r.take(), Cmd::MODE_ESTOP, 5));
  // No tag, a tag under another key, a tag over other content: dropped, counted, still latched.
  psvf_lcm::estop_t unsigned_reset{};
  unsigned_reset.utime = now_utime();
  unsigned_reset.reset = true;
  unsigned_reset.source = "anyone";
  r.lc.publish(channels::kEstop, &unsigned_reset);
  std::vector<uint8_t> other(32, 0x5a);
  r.estop(false, true, &other);
  psvf_lcm::estop_t forged = unsigned_reset;
  const auto tag = estop_tag(forged, r.key);
  std::copy(tag.begin(), tag.end(), forged.tag);
  forged.reason = "changed after signing";
  r.lc.publish(channels::kEstop, &forged);
  r.run_for(400, &kForward);
  EXPECT_TRUE(all_mode(r.take(), Cmd::MODE_ESTOP, 5));
  EXPECT_EQ(r.counter("drop.PSVF_ESTOP.unauthorized"), 3);
  // A signed reset too old (or from the future) for the replay window: dropped as stale.
  r.estop(false, true, nullptr, now_utime() - 10'000'000);
  r.estop(false, true, nullptr, now_utime() + 10'000'000);
  r.run_for(300, &kForward);
  EXPECT_TRUE(all_mode(r.take(), Cmd::MODE_ESTOP, 5));
  EXPECT_EQ(r.counter("drop.PSVF_ESTOP.stale"), 2);
  // The operator's fresh reset releases it; replaying that very message later does not.
  const psvf_lcm::estop_t good = r.estop(false, true);
  r.run_for(60);
  r.take();
  r.run_for(100, &kForward);
  EXPECT_TRUE(all_mode(r.take(), Cmd::MODE_TRACK, 5));
  r.take();
  r.estop(true, false);
  r.run_for(40, &kForward);
  r.take();
  r.lc.publish(channels::kEstop, &good);
  r.run_for(300, &kForward);
  EXPECT_TRUE(all_mode(r.take(), Cmd::MODE_ESTOP, 5));
  EXPECT_EQ(r.counter("drop.PSVF_ESTOP.stale"), 3);
  EXPECT_EQ(r.counter("estop.reset"), 1);
}

TEST(RuntimeSafety, EstopTagIsHmacSha256) {
  // RFC 4231, test case 2.
  const std::string k = "Jefe", d = "what do ya want for nothing?";
  const auto mac = hmac_sha256(std::vector<uint8_t>(k.begin(), k.end()), std::vector<uint8_t>(d.begin(), d.end()));
  const uint8_t expected[32] = {0x5b, 0xdc, 0xc1, 0x46, 0xbf, 0x60, 0x75, 0x4e, 0x6a, 0x04, 0x24,
                                0x26, 0x08, 0x95, 0x75, 0xc7, 0x5a, 0x00, 0x3f, 0x08, 0x9d, 0x27,
                                0x39, 0x83, 0x9d, 0xec, 0x58, 0xb9, 0x64, 0xec, 0x38, 0x43};
  ASSERT_EQ(mac.size(), 32u);
  EXPECT_TRUE(std::equal(mac.begin(), mac.end(), expected));
  // The tag covers the encoded message with the tag field zeroed: independent of the tag field.
  psvf_lcm::estop_t m{};
  m.utime = 123;
  m.reset = true;
  m.source = "op";
  const std::vector<uint8_t> key(32, 1);
  const auto t0 = estop_tag(m, key);
  m.tag[0] = -1;
  EXPECT_EQ(estop_tag(m, key), t0);
  m.nonce = 1;
  EXPECT_NE(estop_tag(m, key), t0);
}

TEST(RuntimeSafety, EstopKeyFileMustBeTheOperatorsAlone) {
  char dir[] = "/tmp/psvf_keyXXXXXX";
  ASSERT_NE(::mkdtemp(dir), nullptr);
  const std::string path = std::string(dir) + "/estop.key";
  auto write = [&](const std::string& text, mode_t mode) {
    FILE* f = std::fopen(path.c_str(), "w");
    std::fputs(text.c_str(), f);
    std::fclose(f);
    ::chmod(path.c_str(), mode);
  };
  const std::string hex = "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f\n";
  write(hex, 0600);
  const auto key = read_estop_key(path);
  ASSERT_EQ(key.size(), 32u);
  EXPECT_EQ(key[0], 0);
  EXPECT_EQ(key[31], 0x1f);
  write(hex, 0644);
  EXPECT_THROW(
      {
        try {
          read_estop_key(path);
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("644"), std::string::npos) << e.what();
          throw;
        }
      },
      std::invalid_argument);
  write("not a key", 0600);
  EXPECT_THROW(read_estop_key(path), std::invalid_argument);
  write("abcd", 0600);
  EXPECT_THROW(read_estop_key(path), std::invalid_argument);
  ::unlink(path.c_str());
  EXPECT_THROW(read_estop_key(path), std::invalid_argument);
  ::rmdir(dir);
}

// Two HALs on one bus: the controller answers only the one it locked on to, and moves the lock
// only after that one has fallen silent (a HAL restarted under a new instance id).
TEST(RuntimeSafety, ControllerAcceptsStatesOnlyFromTheHalItLockedOnTo) {
  Rig r;
  r.run_for(100, &kForward);
  r.take();
  int64_t foreign_seq = 100000;
  auto foreign = [&](int64_t id) {
    psvf_lcm::joint_state_t s{};
    s.utime = now_utime();
    s.seq = ++foreign_seq;
    s.instance_id = id;
    s.num_joints = 7;
    s.position.assign(r.q.data(), r.q.data() + 7);
    s.velocity.assign(7, 0.0);
    s.effort.assign(7, 0.0);
    r.lc.publish(channels::kWamState, &s);
  };
  for (int k = 0; k < 100; ++k) {  // interleaved, as two HALs would be
    r.state();
    foreign(99);
    r.lc.handleTimeout(2);
  }
  auto next_heartbeat = [&] {  // the counters as of now (no states meanwhile)
    for (int i = 0; i < 300; ++i) r.lc.handleTimeout(1);
  };
  r.run_for(20);
  auto c = r.take();
  ASSERT_GT(c.size(), 80u);
  for (const auto& m : c) EXPECT_LT(m.state_seq, 100000) << "answered a state of the other HAL";
  next_heartbeat();
  EXPECT_GE(r.counter("drop.WAM_STATE.foreign"), 90);
  EXPECT_EQ(r.counter("hal.locked"), 1);
  r.take();
  // The locked HAL stops (it has been silent for the heartbeat wait, > 0.1 s); the controller
  // then follows the new instance.
  for (int k = 0; k < 50; ++k) {
    foreign(77);
    r.lc.handleTimeout(2);
  }
  for (int i = 0; i < 20; ++i) r.lc.handleTimeout(1);
  c = r.take();
  ASSERT_GT(c.size(), 40u);
  EXPECT_GT(c.back().state_seq, 100000);
  next_heartbeat();
  EXPECT_EQ(r.counter("hal.locked"), 2);
}

// A second instance of a singleton role refuses to start, naming the one already running; the
// first runs on and counts the refusal. Roles are per device: a HAL without an arm may join.
TEST(RuntimeSafety, SecondInstanceOfASingletonRefusesToStart) {
  const std::string url = test_url();
  Bus a(url);
  WamControlNode first(a, WamControlOptions{});
  std::thread t([&] { first.run(3.0); });
  Bus b(url);
  WamControlOptions renamed;
  renamed.process = "psvf-wam-control-2";  // another name, the same role (WAM_COMMAND)
  try {
    WamControlNode second(b, renamed);
    ADD_FAILURE() << "the second controller started";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("another instance"), std::string::npos) << what;
    EXPECT_NE(what.find("WAM_COMMAND"), std::string::npos) << what;
    EXPECT_NE(what.find("psvf-wam-control"), std::string::npos) << what;
  }
  Bus c(url);
  EXPECT_THROW(WamControlNode(c, WamControlOptions{}), std::runtime_error);  // the same name
  // A forged heartbeat claiming to be older does not stop the running instance: it is counted.
  psvf_lcm::status_t forged{};
  forged.utime = now_utime();
  forged.process = "forged";
  forged.instance_id = 5;
  forged.start_utime = 1;
  forged.num_roles = 1;
  forged.roles = {"WAM_COMMAND"};
  for (int i = 0; i < 3; ++i) c.publish("PSVF_STATUS_FORGED", forged);

  Bus h1(url), h2(url), h3(url);
  HalNode hal(h1, std::make_unique<hal::SimWam>(), nullptr, nullptr, HalOptions{});
  std::thread th([&] { hal.run(2.0); });
  HalOptions other;
  other.process = "psvf-hal-2";
  EXPECT_THROW(HalNode(h2, std::make_unique<hal::SimWam>(), nullptr, nullptr, other), std::runtime_error);
  HalOptions no_arm;
  no_arm.process = "psvf-hal-gamepad";
  EXPECT_NO_THROW(HalNode(h3, nullptr, nullptr, nullptr, no_arm));
  th.join();
  t.join();
  EXPECT_GE(a.counters().get("singleton.newcomer_refused"), 2);
  EXPECT_EQ(a.counters().get("singleton.conflict"), 3);
  EXPECT_FALSE(stop_requested());
  EXPECT_GE(h1.counters().get("singleton.newcomer_refused"), 1);
}
