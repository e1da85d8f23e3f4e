// Google Benchmark of one assistance tick: the goal-posterior update plus one law step, for every
// law, n = 6, G = 3 goals × 40 grasp poses (the three_table scene's sizes). The palm walks a random
// path near the goals, so the nearest poses and the posterior change every tick.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "psvf/assist/assist_law.hpp"
#include "psvf/intent/goal_posterior.hpp"

namespace {

constexpr int kGoals = 3;
constexpr int kPoses = 40;
constexpr int kPath = 512;

psvf::intent::GoalSet make_goals(std::mt19937& gen) {
  std::normal_distribution<double> nd;
  std::vector<Eigen::Matrix3Xd> p;
  std::vector<Eigen::Matrix4Xd> q;
  for (int g = 0; g < kGoals; ++g) {
    const Eigen::Vector3d centre(0.8, -0.2 + 0.2 * g, 0.25);
    Eigen::Matrix3Xd pg(3, kPoses);
    Eigen::Matrix4Xd qg(4, kPoses);
    for (int j = 0; j < kPoses; ++j) {
      pg.col(j) = centre + 0.08 * Eigen::Vector3d(nd(gen), nd(gen), nd(gen)).normalized();
      qg.col(j) = Eigen::Quaterniond::UnitRandom().coeffs();
    }
    p.push_back(pg);
    q.push_back(qg);
  }
  return psvf::intent::GoalSet(p, q);
}

struct Path {
  std::vector<Eigen::Vector3d> p;
  std::vector<Eigen::Quaterniond> q;
  std::vector<psvf::assist::Vec6> phi;
};

Path make_path(std::mt19937& gen) {
  std::normal_distribution<double> nd;
  Path path;
  Eigen::Vector3d p(0.45, 0.0, 0.35);
  Eigen::Quaterniond q = Eigen::Quaterniond::UnitRandom();
  for (int t = 0; t < kPath; ++t) {
    p += 0.006 * Eigen::Vector3d(nd(gen), nd(gen), nd(gen)) + Eigen::Vector3d(0.0007, 0, -0.0002);
    q = Eigen::Quaterniond(q.coeffs() + 0.02 * Eigen::Vector4d(nd(gen), nd(gen), nd(gen), nd(gen))).normalized();
    psvf::assist::Vec6 phi;
    for (int i = 0; i < 6; ++i) phi[i] = 0.15 * nd(gen);
    path.p.push_back(p);
    path.q.push_back(q);
    path.phi.push_back(phi);
  }
  return path;
}

void BM_AssistTick(benchmark::State& state, const std::string& law_name, psvf::Method method) {
  std::mt19937 gen(42);
  psvf::intent::GoalPosterior post(make_goals(gen));
  psvf::assist::AssistParams params;
  params.method = method;
  auto law = psvf::assist::make_law(law_name, params, post.goals());
  const Path path = make_path(gen);
  post.reset(path.p[0], path.q[0]);
  psvf::assist::Vec6 v;
  int t = 0;
  for (auto _ : state) {
    post.update(path.p[t], path.q[t]);
    law->step(path.phi[t], path.p[t], path.q[t], post, v);
    benchmark::DoNotOptimize(v.data());
    if (++t == kPath) {
      t = 0;
      post.reset(path.p[0], path.q[0]);
    }
  }
  state.counters["poses"] = kGoals * kPoses;
}

void BM_PosteriorUpdate(benchmark::State& state) {
  std::mt19937 gen(42);
  psvf::intent::GoalPosterior post(make_goals(gen));
  const Path path = make_path(gen);
  post.reset(path.p[0], path.q[0]);
  int t = 0;
  for (auto _ : state) {
    post.update(path.p[t], path.q[t]);
    benchmark::DoNotOptimize(post.probs().data());
    if (++t == kPath) t = 0;
  }
}

}  // namespace

BENCHMARK(BM_PosteriorUpdate);
BENCHMARK_CAPTURE(BM_AssistTick, none, std::string("none"), psvf::Method::kGreedy);
BENCHMARK_CAPTURE(BM_AssistTick, psvf_greedy, std::string("psvf"), psvf::Method::kGreedy);
BENCHMARK_CAPTURE(BM_AssistTick, psvf_cone, std::string("psvf"), psvf::Method::kCone);
BENCHMARK_CAPTURE(BM_AssistTick, psvf_goal_greedy, std::string("psvf_goal"), psvf::Method::kGreedy);
BENCHMARK_CAPTURE(BM_AssistTick, psvf_goal_cone, std::string("psvf_goal"), psvf::Method::kCone);
BENCHMARK_CAPTURE(BM_AssistTick, line_vf, std::string("line_vf"), psvf::Method::kGreedy);
BENCHMARK_CAPTURE(BM_AssistTick, ortho_impedance, std::string("ortho_impedance"), psvf::Method::kGreedy);
BENCHMARK_CAPTURE(BM_AssistTick, blend, std::string("blend"), psvf::Method::kGreedy);
BENCHMARK_CAPTURE(BM_AssistTick, blend_envelope, std::string("blend_envelope"), psvf::Method::kGreedy);
BENCHMARK_CAPTURE(BM_AssistTick, hindsight, std::string("hindsight"), psvf::Method::kGreedy);

BENCHMARK_MAIN();
