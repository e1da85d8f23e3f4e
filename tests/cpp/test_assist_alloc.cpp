// The per-tick paths of the intent and assist layers never touch the heap: GoalPosterior::update
// and every law's step(), over G = 3 goals × 40 grasp poses, counted by the interposing allocator.
#include <gtest/gtest.h>

#include <random>

#include "psvf/assist/assist_law.hpp"
#include "psvf/intent/goal_posterior.hpp"

#include "alloc_counter.hpp"

namespace {

psvf::intent::GoalSet random_goals(std::mt19937& gen, int G, int k) {
  std::normal_distribution<double> nd;
  std::vector<Eigen::Matrix3Xd> p;
  std::vector<Eigen::Matrix4Xd> q;
  for (int g = 0; g < G; ++g) {
    Eigen::Matrix3Xd pg(3, k);
    Eigen::Matrix4Xd qg(4, k);
    for (int j = 0; j < k; ++j) {
      for (int i = 0; i < 3; ++i) pg(i, j) = 0.8 + 0.2 * nd(gen);
      for (int i = 0; i < 4; ++i) qg(i, j) = nd(gen);
    }
    p.push_back(pg);
    q.push_back(qg);
  }
  return psvf::intent::GoalSet(p, q);
}

TEST(AssistAlloc, CounterSeesAllocations) {
  long n = 0;
  {
    AllocationCounter c;
    auto goals = std::make_unique<psvf::intent::GoalPosterior>(
        psvf::intent::GoalSet({Eigen::Matrix3Xd::Zero(3, 2)}, {Eigen::Matrix4Xd::Ones(4, 2)}));
    n = c.count();
  }
  EXPECT_GE(n, 1);
}

class LawAllocation : public ::testing::TestWithParam<std::string> {};

TEST_P(LawAllocation, PosteriorUpdateAndStepNeverAllocate) {
  std::mt19937 gen(3);
  std::normal_distribution<double> nd;
  psvf::intent::GoalPosterior post(random_goals(gen, 3, 40));
  psvf::assist::AssistParams params;
  params.method = GetParam() == "psvf" ? psvf::Method::kCone : psvf::Method::kGreedy;
  auto law = psvf::assist::make_law(GetParam(), params, post.goals());
  Eigen::Vector3d p(0.45, 0.0, 0.35);
  Eigen::Quaterniond q = Eigen::Quaterniond::UnitRandom();
  ASSERT_EQ(post.reset(p, q), psvf::Status::kOk);
  psvf::assist::Vec6 phi, v;
  long count = 0;
  int ok = 0;
  double sink = 0.0;
  {
    AllocationCounter c;
    for (int t = 0; t < 200; ++t) {
      for (int i = 0; i < 3; ++i) p[i] += 0.01 * nd(gen);
      q = Eigen::Quaterniond(q.coeffs() + 0.02 * Eigen::Vector4d(nd(gen), nd(gen), nd(gen), nd(gen))).normalized();
      for (int i = 0; i < 6; ++i) phi[i] = 0.2 * nd(gen);
      if (post.update(p, q) == psvf::Status::kOk && law->step(phi, p, q, post, v) == psvf::Status::kOk) ++ok;
      sink += v.sum();
      // bad input goes through the same paths without allocating
      Eigen::Vector3d bad(std::numeric_limits<double>::quiet_NaN(), 0, 0);
      post.update(bad, q);
      law->step(phi, bad, q, post, v);
    }
    count = c.count();
  }
  EXPECT_EQ(count, 0) << GetParam();
  EXPECT_EQ(ok, 200);
  EXPECT_TRUE(std::isfinite(sink));
}

INSTANTIATE_TEST_SUITE_P(AllLaws, LawAllocation, ::testing::ValuesIn(psvf::assist::law_names()),
                         [](const auto& info) { return info.param; });

TEST(AssistLaw, NoneIsIdentityAndBadInputIsZero) {
  std::mt19937 gen(5);
  psvf::intent::GoalPosterior post(random_goals(gen, 2, 5));
  auto law = psvf::assist::make_law("none", {}, post.goals());
  post.reset(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity());
  psvf::assist::Vec6 phi, v;
  phi << 1, 2, 3, 4, 5, 6;
  EXPECT_EQ(law->step(phi, Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), post, v), psvf::Status::kOk);
  EXPECT_EQ(v, phi);
  phi[2] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(law->step(phi, Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), post, v),
            psvf::Status::kNonFinite);
  EXPECT_EQ(v, psvf::assist::Vec6::Zero());
  psvf::intent::GoalPosterior other(random_goals(gen, 3, 5));
  phi.setOnes();
  EXPECT_EQ(law->step(phi, Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), other, v),
            psvf::Status::kBadShape);
}

TEST(AssistLaw, FactoryRejectsUnknownNamesAndBadParameters) {
  std::mt19937 gen(5);
  auto goals = random_goals(gen, 1, 3);
  EXPECT_THROW(psvf::assist::make_law("nope", {}, goals), std::invalid_argument);
  psvf::assist::AssistParams p;
  EXPECT_THROW(p.set("kapa", 1.0), std::invalid_argument);
  EXPECT_THROW(p.set("kappa", 1.0, "blend"), std::invalid_argument);
  p.set("kappa", 2.0, "hindsight");
  EXPECT_EQ(p.get("kappa"), 2.0);
  p.alpha_max = 2.0;
  EXPECT_THROW(psvf::assist::make_law("blend", p, goals), std::invalid_argument);
  EXPECT_THROW(psvf::assist::make_law("none", {}, psvf::intent::GoalSet()), std::invalid_argument);
}

}  // namespace
