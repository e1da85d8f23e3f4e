// Proves that the per-tick calls of the core never touch the heap. This test binary replaces the
// global operator new/delete with counting versions and also interposes the C allocator (malloc,
// calloc, realloc, posix_memalign, aligned_alloc, memalign), because Eigen allocates with malloc,
// not with operator new. Both counters are checked around each call.
#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <new>
#include <random>

#include "psvf/core/fixture_generators.hpp"
#include "psvf/core/linear_fixture.hpp"
#include "psvf/core/positive_span_fixture.hpp"
#include "psvf/core/rotations.hpp"

#include "alloc_counter.hpp"

namespace {

volatile double g_sink = 0.0;

TEST(CoreAlloc, CounterSeesAllocations) {
  // The counters must work, or the zero counts below would prove nothing: an Eigen vector
  // (malloc) and a std::vector (operator new) are both seen.
  long news = 0, mallocs = 0;
  {
    AllocationCounter c;
    Eigen::VectorXd v = Eigen::VectorXd::Constant(100 + static_cast<int>(g_sink), 1.0);
    std::vector<double> w(100 + static_cast<size_t>(g_sink), 2.0);
    g_sink = g_sink + v.sum() + w[7];
    news = c.news();
    mallocs = c.mallocs();
  }
  EXPECT_GE(news, 1);
  EXPECT_GE(mallocs, 1);  // Eigen::VectorXd allocates with malloc
}

class FilterAllocation : public ::testing::TestWithParam<psvf::Method> {};

TEST_P(FilterAllocation, FilterNeverAllocates) {
  const int n = 6, capacity = 1000;
  std::mt19937 gen(7);
  std::normal_distribution<double> nd;
  psvf::PositiveSpanFixture fixture(n, 0.3, GetParam(), capacity);
  Eigen::MatrixXd big(n, capacity);
  for (int j = 0; j < capacity; ++j)
    for (int i = 0; i < n; ++i) big(i, j) = nd(gen);
  Eigen::MatrixXd translational = Eigen::MatrixXd::Zero(n, 8);
  translational.topRows(3) = big.topLeftCorner(3, 8);
  Eigen::VectorXd phi(n), v(n), bad_phi(n), short_v(n - 1), scaled(n);
  bad_phi.setConstant(std::numeric_limits<double>::quiet_NaN());
  Eigen::MatrixXd wrong_rows(n - 1, 8), over(n, capacity + 1);
  wrong_rows.setOnes();
  over.setOnes();

  long count = 0;
  int ok = 0;
  {
    AllocationCounter c;
    for (int trial = 0; trial < 50; ++trial) {
      for (int i = 0; i < n; ++i) phi[i] = std::sin(1.3 * trial + i);
      for (int m : {0, 1, 3, 8, 64, 1000})
        ok += fixture.filter(phi, big.leftCols(m), v) == psvf::Status::kOk;
      ok += fixture.filter(phi, translational, v) == psvf::Status::kOk;
      ok += fixture.filter(bad_phi, big.leftCols(8), v) == psvf::Status::kNonFinite;
      ok += fixture.filter(phi, wrong_rows, v) == psvf::Status::kBadShape;
      ok += fixture.filter(phi, over, v) == psvf::Status::kOverCapacity;
      ok += fixture.filter(phi, big.leftCols(8), short_v) == psvf::Status::kBadShape;
      fixture.greedy().select(phi, big.leftCols(64), v);
      fixture.cone().project(phi, big.leftCols(64), v);
      // commands whose norm would over- or underflow take the rescaled path
      scaled = phi * 1e200;
      ok += fixture.filter(scaled, big.leftCols(8), v) == psvf::Status::kOk;
      scaled = phi * 1e-200;
      ok += fixture.filter(scaled, big.leftCols(8), v) == psvf::Status::kOk;
    }
    count = c.count();
  }
  EXPECT_EQ(count, 0);
  EXPECT_EQ(ok, 50 * 13);
}

INSTANTIATE_TEST_SUITE_P(BothMethods, FilterAllocation,
                         ::testing::Values(psvf::Method::kGreedy, psvf::Method::kCone),
                         [](const auto& info) { return std::string(psvf::to_string(info.param)); });

TEST(CoreAlloc, FixedSizeArgumentsBindWithoutCopies) {
  // Twists as Eigen::Matrix<double, 6, 1> and δ* as Matrix<double, 6, Dynamic> (or a block of a
  // preallocated one) bind to the Ref parameters directly: still no allocation.
  psvf::PositiveSpanFixture fixture(6, 1, psvf::Method::kGreedy, 32);  // an int c_tau converts
  Eigen::Matrix<double, 6, Eigen::Dynamic> delta(6, 32);
  delta.setRandom();
  Eigen::Matrix<double, 6, 1> phi = Eigen::Matrix<double, 6, 1>::Ones(), v;
  long count = 0;
  psvf::Status st = psvf::Status::kBadShape;
  {
    AllocationCounter c;
    st = fixture.filter(phi, delta.leftCols(20), v);
    count = c.count();
  }
  EXPECT_EQ(st, psvf::Status::kOk);
  EXPECT_EQ(count, 0);
  EXPECT_LT((v - phi).norm(), 1e-12);  // c_τ = 1: the identity
}

TEST(CoreAlloc, LinearFixtureGeneratorsAndRotationsNeverAllocate) {
  Eigen::MatrixXd delta(6, 2);
  delta.setRandom();
  psvf::LinearFixture lf(delta, 0.2, 0.5);
  Eigen::MatrixXd delta2(6, 2);
  delta2.setRandom();
  Eigen::VectorXd f = Eigen::VectorXd::Ones(6), v(6);
  Eigen::Matrix3Xd points = Eigen::Matrix3Xd::Random(3, 50);
  Eigen::Matrix4Xd quats = Eigen::Matrix4Xd::Random(4, 50);
  Eigen::MatrixXd out(6, 64);
  psvf::fixtures::ProximalSelector sel(50);
  Eigen::Matrix3Xd path(3, 4);
  path << 0, 1, 1, 2, 0, 0, 1, 1, 0, 0, 0, 0;
  psvf::fixtures::PathFollower follower(path, 0.2, 3, 2);
  Eigen::Quaterniond q(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d p(0.2, 0.1, 0.0);
  long count = 0;
  double sink = 0.0;
  {
    AllocationCounter c;
    for (int t = 0; t < 20; ++t) {
      lf.filter(f, v);
      lf.set_delta(t % 2 ? delta : delta2);
      psvf::fixtures::toward_points(points, p, out.leftCols(50));
      psvf::fixtures::toward_orientations(quats, q, out.leftCols(50));
      psvf::fixtures::toward_poses(points, quats, p, q, 0.3, out.leftCols(50));
      sink += sel.select(points, p);
      follower.generate(p, out.leftCols(follower.columns()));
      sink += psvf::rotation_log(q).norm() + psvf::rotation_angle(q, q);
      sink += psvf::integrate_world(q, p, 0.01).w();
    }
    count = c.count();
  }
  EXPECT_EQ(count, 0);
  EXPECT_GT(sink, 0.0);
}

}  // namespace
