// FixtureNode with an assistance law over real LCM: a target set naming a law runs that law over
// the goals it carries (the same psvf::assist object as in process), publishes intent_t, keeps its
// posterior when the same set is republished, and refuses a bad law or bad parameters.
#include <gtest/gtest.h>

#include <vector>

#include "psvf/bus/nodes.hpp"
#include "runtime_test_util.hpp"

using namespace psvf;
using namespace psvf::bus;

namespace {

struct Rig : FixtureRig {
  std::vector<psvf_lcm::intent_t> intents;

  Rig() { lc.subscribe(channels::kIntent, &Rig::on_intent, this); }
  void on_intent(const lcm::ReceiveBuffer*, const std::string&, const psvf_lcm::intent_t* m) { intents.push_back(*m); }
  bool tick() {
    const std::size_t n = twists.size(), k = intents.size();
    const bool published = node.tick();
    receive_until([&] { return twists.size() != n && !(node.law() && intents.size() == k); });
    return published;
  }
};

// Two goals of one pose each, at ±y, identity orientation.
psvf_lcm::target_set_t law_set(const std::string& law, std::vector<std::string> names = {},
                               std::vector<double> values = {}) {
  psvf_lcm::target_set_t t{};
  t.utime = now_utime();
  t.trial_id = 9;
  for (double& c : t.c_tau) c = 0.3;
  t.num_goals = 2;
  t.goal_sizes = {1, 1};
  t.num_goal_poses = 2;
  t.goal_positions = {{0.5, 0.2, 0.4}, {0.5, -0.2, 0.4}};
  t.goal_orientations = {{0, 0, 0, 1}, {0, 0, 0, 1}};
  t.law = law;
  t.num_params = int(names.size());
  t.param_names = names;
  t.param_values = values;
  return t;
}

}  // namespace

TEST(RuntimeAssist, LawFromTheTargetSetRunsAndPublishesIntent) {
  Rig r;
  r.send(channels::kTargetSet, law_set("hindsight", {"kappa", "beta"}, {0.5, 40.0}));
  ASSERT_NE(r.node.law(), nullptr);
  EXPECT_EQ(r.node.law()->name(), "hindsight");
  EXPECT_EQ(r.node.law()->params().kappa, 0.5);
  EXPECT_EQ(r.node.posterior()->params().beta, 40.0);
  r.gamepad({0, 0, 0, 0, 0, 0});
  r.pose({0.3, 0.0, 0.4});
  ASSERT_TRUE(r.tick());
  ASSERT_EQ(r.intents.size(), 1u);
  EXPECT_EQ(r.intents.back().law, "hindsight");
  EXPECT_EQ(r.intents.back().trial_id, 9);
  EXPECT_EQ(r.intents.back().twist_seq, r.twists.back().seq);
  EXPECT_NEAR(r.intents.back().posterior[0], 0.5, 1e-12);  // equidistant
  // v = φ + κ Σ P(g) a_g with φ = 0: toward the middle of the two goals, capped at 0.2 m/s
  psvf::assist::Vec6 want = psvf::assist::Vec6::Zero();
  for (int g = 0; g < 2; ++g) {
    Eigen::Vector3d e = Eigen::Vector3d(0.5, g == 0 ? 0.2 : -0.2, 0.4) - Eigen::Vector3d(0.3, 0.0, 0.4);
    Eigen::Vector3d a = 2.0 * e;
    if (a.norm() > 0.2) a *= 0.2 / a.norm();
    want.head<3>() += 0.5 * 0.5 * a;
  }
  EXPECT_TRUE(Eigen::Map<const psvf::assist::Vec6>(r.twists.back().v).isApprox(want, 1e-12));
  // moving toward goal 1 raises its posterior; the same set republished keeps it
  r.pose({0.4, -0.1, 0.4});
  ASSERT_TRUE(r.tick());
  const double p1 = r.intents.back().posterior[1];
  EXPECT_GT(p1, 0.9);
  EXPECT_EQ(r.intents.back().most_likely, 1);
  r.send(channels::kTargetSet, law_set("hindsight", {"kappa", "beta"}, {0.5, 40.0}));
  ASSERT_TRUE(r.tick());
  EXPECT_NEAR(r.intents.back().posterior[1], p1, 1e-12);
  EXPECT_EQ(r.bus.counters().get("laws"), 1);
  // a plain target set (no law) returns to the PSVF: no more intent_t
  psvf_lcm::target_set_t plain{};
  for (double& c : plain.c_tau) c = 0.3;
  r.send(channels::kTargetSet, plain);
  EXPECT_EQ(r.node.law(), nullptr);
  const std::size_t k = r.intents.size();
  ASSERT_TRUE(r.tick());
  EXPECT_EQ(r.intents.size(), k);
}

TEST(RuntimeAssist, BadLawOrParametersAreRejectedAndCounted) {
  Rig r;
  r.send(channels::kTargetSet, law_set("nope"));
  r.send(channels::kTargetSet, law_set("blend", {"kappa"}, {1.0}));       // not a blend parameter
  r.send(channels::kTargetSet, law_set("blend", {"alpha_max"}, {2.0}));   // out of range
  EXPECT_EQ(r.node.law(), nullptr);
  EXPECT_EQ(r.bus.counters().get("fixture.bad_law"), 3);
  EXPECT_EQ(r.bus.counters().get("drop.PSVF_TARGET_SET.out_of_range"), 3);
  auto t = law_set("blend");
  t.goal_sizes = {1, 2};  // sizes do not add up to num_goal_poses
  r.send(channels::kTargetSet, t);
  auto u = law_set("blend");
  u.goal_orientations[0] = {0, 0, 0, 2};  // not a unit quaternion
  r.send(channels::kTargetSet, u);
  auto w = law_set("");  // goals without a law
  r.send(channels::kTargetSet, w);
  EXPECT_EQ(r.bus.counters().get("drop.PSVF_TARGET_SET.out_of_range"), 6);
  EXPECT_EQ(r.node.law(), nullptr);
  r.send(channels::kTargetSet, law_set("blend", {"alpha_max"}, {0.5}));
  ASSERT_NE(r.node.law(), nullptr);
  EXPECT_EQ(r.node.law()->params().alpha_max, 0.5);
}
