// Google Benchmark of the fixture laws at n = 6, m ∈ {8, 64, 1000}, greedy and cone.
// BM_Filter*: mean time per filter() call; BM_Latency*: per-call latency distribution
// (p50 / p99 / max, ns) of 20 000 individually timed calls, reported as counters.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <random>
#include <vector>

#include "psvf/core/fixture_generators.hpp"
#include "psvf/core/positive_span_fixture.hpp"

namespace {

constexpr int kN = 6;
constexpr int kCommands = 256;

struct Problem {
  Eigen::MatrixXd delta_star;
  Eigen::MatrixXd phis;  // kN × kCommands
};

// Fixture vectors toward a cloud of 6-D target poses around the current one (a mix of
// translational-only, rotational-only and coordinated columns, as in the experiments).
Problem make_problem(int m, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> nd;
  Problem p;
  p.delta_star.resize(kN, m);
  for (int j = 0; j < m; ++j) {
    for (int i = 0; i < kN; ++i) p.delta_star(i, j) = nd(gen);
    if (j % 3 == 0) p.delta_star.col(j).tail<3>().setZero();
    if (j % 3 == 1) p.delta_star.col(j).head<3>().setZero();
  }
  p.phis.resize(kN, kCommands);
  for (int c = 0; c < kCommands; ++c)
    for (int i = 0; i < kN; ++i) p.phis(i, c) = nd(gen);
  return p;
}

template <psvf::Method M>
void BM_Filter(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  const Problem p = make_problem(m, 42);
  psvf::PositiveSpanFixture fixture(kN, 0.2, M, m);
  Eigen::VectorXd v(kN);
  int c = 0;
  for (auto _ : state) {
    fixture.filter(p.phis.col(c), p.delta_star, v);
    benchmark::DoNotOptimize(v.data());
    c = (c + 1) % kCommands;
  }
  state.SetItemsProcessed(state.iterations());
}

template <psvf::Method M>
void BM_Latency(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  const Problem p = make_problem(m, 43);
  psvf::PositiveSpanFixture fixture(kN, 0.2, M, m);
  Eigen::VectorXd v(kN);
  constexpr int kCalls = 20000;
  std::vector<double> ns(kCalls);
  for (auto _ : state) {
    for (int k = 0; k < kCalls; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      fixture.filter(p.phis.col(k % kCommands), p.delta_star, v);
      benchmark::DoNotOptimize(v.data());
      const auto t1 = std::chrono::steady_clock::now();
      ns[static_cast<size_t>(k)] = std::chrono::duration<double, std::nano>(t1 - t0).count();
    }
  }
  std::sort(ns.begin(), ns.end());
  state.counters["p50_ns"] = ns[kCalls / 2];
  state.counters["p99_ns"] = ns[kCalls * 99 / 100];
  state.counters["p999_ns"] = ns[kCalls * 999 / 1000];
  state.counters["max_ns"] = ns.back();
}

// Generic (dynamic-size) implementation at n = 6, to measure the fixed-size fast path against.
void BM_GreedyGeneric(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  const Problem p = make_problem(m, 42);
  psvf::GreedySelector g(kN, m);
  g.set_fixed_size_fast_path(state.range(1) != 0);
  Eigen::VectorXd v(kN);
  int c = 0;
  for (auto _ : state) {
    g.select(p.phis.col(c), p.delta_star, v);
    benchmark::DoNotOptimize(v.data());
    c = (c + 1) % kCommands;
  }
}

// The machine's own timing floor: the same loop around a fixed ~0.5 µs of arithmetic that
// touches no fixture code, so that the maxima above can be read against it.
void BM_LatencyFloor(benchmark::State& state) {
  constexpr int kCalls = 20000;
  std::vector<double> ns(kCalls);
  double x = 1.0;
  for (auto _ : state) {
    for (int k = 0; k < kCalls; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      for (int i = 0; i < 400; ++i) x = x * 1.0000001 + 1e-9;
      benchmark::DoNotOptimize(x);
      const auto t1 = std::chrono::steady_clock::now();
      ns[static_cast<size_t>(k)] = std::chrono::duration<double, std::nano>(t1 - t0).count();
    }
  }
  std::sort(ns.begin(), ns.end());
  state.counters["p50_ns"] = ns[kCalls / 2];
  state.counters["p99_ns"] = ns[kCalls * 99 / 100];
  state.counters["p999_ns"] = ns[kCalls * 999 / 1000];
  state.counters["max_ns"] = ns.back();
}

void BM_TowardPoints(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  Eigen::Matrix3Xd pts = Eigen::Matrix3Xd::Random(3, m);
  Eigen::MatrixXd out(6, m);
  const Eigen::Vector3d p(0.1, 0.2, 0.3);
  for (auto _ : state) {
    psvf::fixtures::toward_points(pts, p, out);
    benchmark::DoNotOptimize(out.data());
  }
}

BENCHMARK(BM_Filter<psvf::Method::kGreedy>)->Name("greedy/filter")->Arg(8)->Arg(64)->Arg(1000);
BENCHMARK(BM_Filter<psvf::Method::kCone>)->Name("cone/filter")->Arg(8)->Arg(64)->Arg(1000);
BENCHMARK(BM_Latency<psvf::Method::kGreedy>)->Name("greedy/latency")->Arg(8)->Arg(64)->Arg(1000)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Latency<psvf::Method::kCone>)->Name("cone/latency")->Arg(8)->Arg(64)->Arg(1000)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LatencyFloor)->Name("floor/latency")->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GreedyGeneric)->Name("greedy/select/fixed6_vs_dynamic")
    ->ArgNames({"m", "fixed"})->Args({8, 1})->Args({8, 0})->Args({64, 1})->Args({64, 0})->Args({1000, 1})->Args({1000, 0});
BENCHMARK(BM_TowardPoints)->Name("toward_points")->Arg(8)->Arg(1000);

}  // namespace

BENCHMARK_MAIN();
