// GraspSimulator::run() — the per-step loop of the grasp simulation — never touches the heap.
// This binary counts every heap allocation: global operator new, and the C allocator (Eigen
// allocates with malloc), by interposing glibc's entry points.
#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <functional>
#include <new>
#include <random>
#include <string>

#include "psvf/grasp/grasp_sim.hpp"

#include "alloc_counter.hpp"

namespace {

long count_during(const std::function<void()>& f) {
  AllocationCounter counter;
  f();
  return counter.count();
}

TEST(GraspAlloc, CounterSeesEigenAndStdAllocations) {
  volatile int n = 50;
  double sink = 0.0;
  const long c = count_during([&] {
    Eigen::VectorXd v = Eigen::VectorXd::Ones(n);
    std::vector<double> w(static_cast<std::size_t>(n), 1.0);
    sink = v.sum() + w[3];
  });
  EXPECT_GE(c, 2);
  EXPECT_EQ(sink, 51.0);
}

class GraspRunAllocation : public ::testing::TestWithParam<psvf::Method> {};

TEST_P(GraspRunAllocation, RunNeverAllocates) {
  // 200 grasp poses on a sphere of radius 0.1 m with random orientations; 4000 random commands
  // from 0.3 m away, with a trajectory buffer: the whole run must not allocate.
  const int m = 200, steps = 4000;
  std::mt19937 gen(3);
  std::normal_distribution<double> nd;
  std::uniform_real_distribution<double> ud(-0.5, 0.5);
  Eigen::Matrix3Xd pos(3, m);
  Eigen::Matrix4Xd quat(4, m);
  for (int i = 0; i < m; ++i) {
    Eigen::Vector3d d(nd(gen), nd(gen), nd(gen));
    pos.col(i) = 0.1 * d.normalized();
    Eigen::Vector4d q(nd(gen), nd(gen), nd(gen), nd(gen));
    quat.col(i) = q.normalized();
  }
  Eigen::MatrixXd cmd(6, steps);
  for (int k = 0; k < steps; ++k)
    for (int r = 0; r < 6; ++r) cmd(r, k) = ud(gen);
  Eigen::MatrixXd traj(7, steps + 1);
  psvf::grasp::GraspSimParams prm;
  prm.step_size = 0.001;
  for (double c : {0.0, 0.5, 1.0}) {
    psvf::grasp::GraspSimulator sim(pos, quat, prm, GetParam(), c);
    psvf::grasp::GraspRunResult r;
    const long n = count_during(
        [&] { r = sim.run(Eigen::Vector3d(0.3, 0.0, 0.0), Eigen::Quaterniond::Identity(), cmd, &traj); });
    EXPECT_EQ(n, 0) << "c_tau=" << c;
    EXPECT_EQ(r.status, psvf::Status::kOk);
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, GraspRunAllocation, ::testing::Values(psvf::Method::kGreedy, psvf::Method::kCone),
                         [](const auto& info) { return std::string(psvf::to_string(info.param)); });

}  // namespace
