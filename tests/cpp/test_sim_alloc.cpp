// Proves that the per-tick call of the experiment pipeline (TeleopPipeline::step, with the kinematic
// palm and with the simulated WAM) never touches the heap. This test binary replaces the
// global operator new/delete with counting versions and also interposes the C allocator (malloc,
// calloc, realloc, posix_memalign, aligned_alloc, memalign), because Eigen allocates with malloc,
// not with operator new. Both counters are checked around each call.
#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <new>
#include <random>
#include <memory>

#include "psvf/sim/palm_plant.hpp"
#include "psvf/sim/teleop_pipeline.hpp"
#include "psvf/sim/wam_palm.hpp"


#include "alloc_counter.hpp"


namespace {
using Vec6 = Eigen::Matrix<double, 6, 1>;

TEST(SimAlloc, CounterSeesAllocations) {
  long n = 0;
  {
    AllocationCounter c;
    Eigen::VectorXd v = Eigen::VectorXd::Constant(64, 1.0);
    auto w = std::make_unique<std::vector<double>>(64, 2.0);
    n = c.count() + static_cast<long>(v.size() + w->size()) * 0;
  }
  EXPECT_GE(n, 2);
}

void expect_step_never_allocates(std::unique_ptr<psvf::sim::PalmPlant> plant) {
  const Eigen::Matrix<double, 6, 6> m = 0.2 * Eigen::Matrix<double, 6, 6>::Identity();
  psvf::sim::TeleopPipeline pipe(std::move(plant), m, 0.03, 500);
  Eigen::Matrix3Xd pts = Eigen::Matrix3Xd::Random(3, 16) * 0.1;
  pts.colwise() += Eigen::Vector3d(0.7, 0.0, 0.35);
  Eigen::Matrix4Xd qs = Eigen::Matrix4Xd::Random(4, 16);
  const Eigen::Quaterniond q0(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()));
  ASSERT_TRUE(pipe.begin_trial(Eigen::Vector3d(0.45, 0, 0.35), q0, Eigen::Vector3d(0.7, 0, 0.35), q0, pts, qs,
                               Vec6::Constant(0.3), 6.0, 0.12, 0.7));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> d(-0.5, 0.5);
  long allocations = 0;
  int periods = 0;
  for (int k = 0; k < 60 && pipe.state() == psvf::sim::TrialState::kRunning; ++k) {
    Vec6 u;
    for (int i = 0; i < 6; ++i) u[i] = d(rng);
    AllocationCounter c;
    pipe.step(u);
    allocations += c.count();
    ++periods;
  }
  EXPECT_GT(periods, 10);
  EXPECT_EQ(allocations, 0);
}

TEST(SimAlloc, KinematicPipelineStepNeverAllocates) {
  expect_step_never_allocates(std::make_unique<psvf::sim::KinematicPalm>());
}

TEST(SimAlloc, WamPipelineStepNeverAllocates) { expect_step_never_allocates(std::make_unique<psvf::sim::WamPalm>()); }
}  // namespace
