// Closed-form cases, properties and validation of the fixture laws (paper eqs. 1-11).
#include <gtest/gtest.h>

#include <random>
#include <stdexcept>
#include <string>

#include "psvf/core/fixture_generators.hpp"
#include "psvf/core/linear_fixture.hpp"
#include "psvf/core/positive_span_fixture.hpp"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using psvf::Method;
using psvf::Status;

MatrixXd cube_columns(const Eigen::Vector3d& center, double half, const Eigen::Vector3d& p, int n) {
  MatrixXd d = MatrixXd::Zero(n, 8);
  int j = 0;
  for (int sx : {-1, 1})
    for (int sy : {-1, 1})
      for (int sz : {-1, 1})
        d.col(j++).head<3>() = center + half * Eigen::Vector3d(sx, sy, sz) - p;
  return d;
}

template <typename F>
std::string thrown_message(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "<no exception>";
}

class BothMethods : public ::testing::TestWithParam<Method> {};

TEST_P(BothMethods, InsideTargetRegionPassesUnchanged) {
  // Robot inside the cube: the 8 vertex vectors positively span R^3 (paper Fig. 2, right).
  const MatrixXd d = cube_columns({0.5, 0.1, -0.2}, 0.1, {0.52, 0.08, -0.19}, 3);
  psvf::PositiveSpanFixture f(3, 0.0, GetParam(), 8);
  std::mt19937 gen(1);
  std::normal_distribution<double> nd;
  VectorXd v(3);
  for (int t = 0; t < 100; ++t) {
    const VectorXd phi = VectorXd::NullaryExpr(3, [&] { return nd(gen); });
    ASSERT_EQ(f.filter(phi, d, v), Status::kOk);
    EXPECT_LT((v - phi).norm(), 1e-12 * phi.norm());
  }
}

TEST_P(BothMethods, CTauOneIsTheIdentity) {
  std::mt19937 gen(2);
  std::normal_distribution<double> nd;
  psvf::PositiveSpanFixture f(6, 1.0, GetParam(), 64);
  VectorXd v(6);
  for (int t = 0; t < 100; ++t) {
    const MatrixXd d = MatrixXd::NullaryExpr(6, 1 + t % 40, [&] { return nd(gen); });
    const VectorXd phi = VectorXd::NullaryExpr(6, [&] { return nd(gen); });
    ASSERT_EQ(f.filter(phi, d, v), Status::kOk);
    EXPECT_LT((v - phi).norm(), 1e-14 * phi.norm());
  }
}

TEST_P(BothMethods, CTauZeroRemovesTheResidual) {
  std::mt19937 gen(3);
  std::normal_distribution<double> nd;
  psvf::PositiveSpanFixture f(6, 0.0, GetParam(), 64);
  VectorXd v(6);
  for (int t = 0; t < 100; ++t) {
    const MatrixXd d = MatrixXd::NullaryExpr(6, 1 + t % 10, [&] { return nd(gen); });
    const VectorXd phi = VectorXd::NullaryExpr(6, [&] { return nd(gen); });
    ASSERT_EQ(f.filter(phi, d, v), Status::kOk);
    EXPECT_LT((v - f.last_projection()).norm(), 1e-15);
    // what is left is orthogonal to the output (a projection)
    EXPECT_NEAR((phi - v).dot(v), 0.0, 1e-12 * phi.squaredNorm());
    EXPECT_LE(v.norm(), phi.norm() * (1 + 1e-12));
  }
}

TEST_P(BothMethods, AwayFromEveryFixtureVectorIsAllResidual) {
  const MatrixXd d = cube_columns({0.5, 0.0, 0.0}, 0.1, Eigen::Vector3d::Zero(), 6);
  VectorXd phi(6);
  phi << -0.3, 0.05, -0.02, 0.4, -0.1, 0.2;  // φ·d_j < 0 for every vertex
  for (int j = 0; j < d.cols(); ++j) ASSERT_LT(phi.dot(d.col(j)), 0.0);
  psvf::PositiveSpanFixture f(6, 0.25, GetParam(), 8);
  VectorXd v(6);
  ASSERT_EQ(f.filter(phi, d, v), Status::kOk);
  EXPECT_LT(f.last_projection().norm(), 1e-15);
  EXPECT_LT((v - 0.25 * phi).norm(), 1e-15);
}

TEST_P(BothMethods, NoFixtureVectorsMeansEverythingIsResidual) {
  psvf::PositiveSpanFixture f(4, 0.5, GetParam(), 4);
  VectorXd phi(4), v(4);
  phi << 1, -2, 3, 0.5;
  ASSERT_EQ(f.filter(phi, MatrixXd(4, 0), v), Status::kOk);
  EXPECT_LT((v - 0.5 * phi).norm(), 1e-15);
  ASSERT_EQ(f.filter(phi, MatrixXd::Zero(4, 3), v), Status::kOk);  // only zero-length columns
  EXPECT_LT((v - 0.5 * phi).norm(), 1e-15);
}

TEST_P(BothMethods, PerDimensionCTau) {
  // δ* = {e1}: φ_Δ = (φ1, 0, 0), φ_τ attenuated per dimension.
  VectorXd c(3);
  c << 0.0, 0.5, 1.0;
  psvf::PositiveSpanFixture f(3, c, GetParam(), 2);
  MatrixXd d = MatrixXd::Zero(3, 1);
  d(0, 0) = 2.0;
  VectorXd phi(3), v(3), expected(3);
  phi << 1.0, 2.0, -4.0;
  expected << 1.0, 1.0, -4.0;
  ASSERT_EQ(f.filter(phi, d, v), Status::kOk);
  EXPECT_LT((v - expected).norm(), 1e-15);
}

TEST_P(BothMethods, ErrorStatusesZeroTheOutput) {
  psvf::PositiveSpanFixture f(3, 0.5, GetParam(), 4);
  VectorXd phi = VectorXd::Ones(3), v = VectorXd::Ones(3);
  MatrixXd d = MatrixXd::Identity(3, 3);
  VectorXd nan_phi = phi;
  nan_phi[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(f.filter(nan_phi, d, v), Status::kNonFinite);
  EXPECT_EQ(v.norm(), 0.0);
  MatrixXd inf_d = d;
  inf_d(2, 1) = std::numeric_limits<double>::infinity();
  v.setOnes();
  EXPECT_EQ(f.filter(phi, inf_d, v), Status::kNonFinite);
  EXPECT_EQ(v.norm(), 0.0);
  EXPECT_EQ(f.filter(VectorXd::Ones(4), d, v), Status::kBadShape);
  EXPECT_EQ(f.filter(phi, MatrixXd::Identity(4, 3), v), Status::kBadShape);
  EXPECT_EQ(f.filter(phi, MatrixXd::Ones(3, 5), v), Status::kOverCapacity);
  VectorXd v2(2);
  EXPECT_EQ(f.filter(phi, d, v2), Status::kBadShape);
  v.setOnes();
  EXPECT_EQ(f.filter(phi, d, v), Status::kOk);
  EXPECT_LT((v - phi).norm(), 1e-15);
}

TEST_P(BothMethods, CommandScaleDoesNotMatterEvenWhereItsNormOverflows) {
  // φ_Δ is homogeneous in φ: a command inside the cone of {e1, e2} passes unchanged and one
  // away from it is all residual, whatever its magnitude, down to subnormals and up to 1e300
  // (where ‖φ‖² over- or underflows).
  psvf::PositiveSpanFixture f(3, 0.0, GetParam(), 4);
  MatrixXd d = MatrixXd::Zero(3, 2);
  d(0, 0) = 1.0;
  d(1, 1) = 2.0;
  VectorXd inside(3), away(3), mixed(3), v(3);
  inside << 3.0, 4.0, 0.0;
  away << -3.0, -4.0, 0.0;
  mixed << 3.0, -4.0, 5.0;  // φ_Δ = (3, 0, 0)
  for (double a : {1e-310, 1e-200, 1e-160, 1.0, 1e160, 1e200, 1e300}) {
    ASSERT_EQ(f.filter(a * inside, d, v), Status::kOk) << a;
    EXPECT_LT((v / a - inside).norm(), 1e-14) << a;
    ASSERT_EQ(f.filter(a * away, d, v), Status::kOk) << a;
    EXPECT_EQ(v.norm(), 0.0) << a;
    ASSERT_EQ(f.filter(a * mixed, d, v), Status::kOk) << a;
    EXPECT_LT((v / a - Eigen::Vector3d(3.0, 0.0, 0.0)).norm(), 1e-14) << a;
  }
}

INSTANTIATE_TEST_SUITE_P(Core, BothMethods, ::testing::Values(Method::kGreedy, Method::kCone),
                         [](const auto& info) { return std::string(psvf::to_string(info.param)); });

TEST(Greedy, PicksInOrderAndStopsAtNonPositiveProjection) {
  // δ* = [e2, 0, e1, 3 e1 + e2]; φ = (1, -1, 1): the largest scalar projection is e1's (1 vs
  // 2/√10 ≈ 0.63); then φ' = (0, -1, 1) projects negatively on every deflated column: stop.
  MatrixXd d(3, 4);
  d << 0, 0, 1, 3,
       1, 0, 0, 1,
       0, 0, 0, 0;
  VectorXd phi(3), pd(3);
  phi << 1, -1, 1;
  psvf::GreedySelector g(3, 4);
  ASSERT_EQ(g.select(phi, d, pd), Status::kOk);
  ASSERT_EQ(g.num_picked(), 1);
  EXPECT_EQ(g.picked()[0], 2);
  EXPECT_LT((pd - Eigen::Vector3d(1, 0, 0)).norm(), 1e-15);
  // φ = (1, 2, 5): e2 first (2 > 5/√10 ≈ 1.58 ... no: (3+2)/√10 = 1.58 < 2), then the deflated
  // 3e1+e2 (= 3e1) and e1 tie: the lower index wins.
  phi << 1, 2, 5;
  ASSERT_EQ(g.select(phi, d, pd), Status::kOk);
  ASSERT_EQ(g.num_picked(), 2);
  EXPECT_EQ(g.picked()[0], 0);
  EXPECT_EQ(g.picked()[1], 2);
  EXPECT_LT((pd - Eigen::Vector3d(1, 2, 0)).norm(), 1e-15);
}

TEST(Greedy, AtMostNPicksAndInvariantToColumnScaling) {
  std::mt19937 gen(4);
  std::normal_distribution<double> nd;
  std::uniform_real_distribution<double> ud(-3.0, 3.0);
  psvf::GreedySelector g(7, 300), h(7, 300);
  VectorXd a(7), b(7);
  for (int t = 0; t < 200; ++t) {
    const int m = 1 + t;
    MatrixXd d = MatrixXd::NullaryExpr(7, m, [&] { return nd(gen); });
    MatrixXd scaled = d;
    for (int j = 0; j < m; ++j) scaled.col(j) *= std::pow(10.0, ud(gen));
    const VectorXd phi = VectorXd::NullaryExpr(7, [&] { return nd(gen); });
    ASSERT_EQ(g.select(phi, d, a), Status::kOk);
    ASSERT_EQ(h.select(phi, scaled, b), Status::kOk);
    ASSERT_LE(g.num_picked(), 7);
    EXPECT_LT((a - b).norm(), 1e-10 * phi.norm());
    EXPECT_LE(a.norm(), phi.norm() * (1 + 1e-12));
  }
}

TEST(Greedy, AColumnDroppedAtItsExactDeflationIsNotPickedAgain) {
  // Column 1's running deflated length after e1 is picked lies just above relative_column times
  // its length, its explicitly deflated one just below: the pick drops it and the selection must
  // go on without it (one pick, φ_Δ = φ's component along e1) instead of trying it again.
  psvf::GreedyTolerances tol;
  tol.relative_column = 0.01;
  for (const bool fast : {true, false}) {
    psvf::GreedySelector g(6, 4, tol);
    g.set_fixed_size_fast_path(fast);
    MatrixXd d = MatrixXd::Zero(6, 2);
    d(0, 0) = 1.0;
    d(0, 1) = 1.156831390475858;
    d(1, 1) = 0.011568892363837641;
    VectorXd phi = VectorXd::Zero(6), out(6);
    phi(0) = 1.0;
    phi(1) = 0.002;
    ASSERT_EQ(g.select(phi, d, out), Status::kOk);
    EXPECT_EQ(g.num_picked(), 1);
    EXPECT_EQ(g.picked()[0], 0);
    VectorXd want = VectorXd::Zero(6);
    want(0) = 1.0;
    EXPECT_LT((out - want).norm(), 1e-15);
  }
}

TEST(Greedy, AndConeTakeColumnsWhoseSquaredLengthsSumPastTheLargestDouble) {
  // Each column's squared length (1e308) is finite, their sum is not: not a non-finite input.
  MatrixXd d = MatrixXd::Zero(6, 2);
  d(0, 0) = 1e154;
  d(1, 1) = 1e154;
  VectorXd phi = VectorXd::Zero(6), out(6);
  phi(0) = 1.0;
  phi(1) = 1.0;
  psvf::GreedySelector g(6, 2);
  ASSERT_EQ(g.select(phi, d, out), Status::kOk);
  EXPECT_LT((out - phi).norm(), 1e-15);
  psvf::ConeProjector c(6, 2);
  ASSERT_EQ(c.project(phi, d, out), Status::kOk);
  EXPECT_LT((out - phi).norm(), 1e-15);
  // while a column whose squared length overflows is refused
  d(2, 1) = 1e300;
  EXPECT_EQ(g.select(phi, d, out), Status::kNonFinite);
  EXPECT_EQ(c.project(phi, d, out), Status::kNonFinite);
}

TEST(Greedy, FixedSizeFastPathMatchesGenericImplementation) {
  std::mt19937 gen(8);
  std::normal_distribution<double> nd;
  psvf::GreedySelector fast(6, 500), generic(6, 500);
  generic.set_fixed_size_fast_path(false);
  VectorXd a(6), b(6);
  for (int t = 0; t < 300; ++t) {
    const int m = (t * 13) % 500;
    MatrixXd d = MatrixXd::NullaryExpr(6, m, [&] { return nd(gen); });
    if (t % 2) d.bottomRows(3).setZero();
    const VectorXd phi = VectorXd::NullaryExpr(6, [&] { return nd(gen); });
    ASSERT_EQ(fast.select(phi, d, a), Status::kOk);
    ASSERT_EQ(generic.select(phi, d, b), Status::kOk);
    ASSERT_EQ(fast.num_picked(), generic.num_picked());
    for (int k = 0; k < fast.num_picked(); ++k) EXPECT_EQ(fast.picked()[k], generic.picked()[k]);
    EXPECT_LT((a - b).norm(), 1e-12 * phi.norm());
  }
}

TEST(Cone, FixedSizeFastPathMatchesGenericImplementation) {
  std::mt19937 gen(9);
  std::normal_distribution<double> nd;
  std::uniform_real_distribution<double> ud(-3.0, 3.0);
  psvf::ConeProjector fast(6, 500), generic(6, 500);
  generic.set_fixed_size_fast_path(false);
  VectorXd a(6), b(6);
  for (int t = 0; t < 300; ++t) {
    const int m = (t * 13) % 500;
    MatrixXd d = MatrixXd::NullaryExpr(6, m, [&] { return nd(gen); });
    if (t % 2) d.bottomRows(3).setZero();            // rank-deficient: columns in a 3-d subspace
    if (t % 3 == 0)
      for (int j = 0; j < m; ++j) d.col(j) *= std::pow(10.0, ud(gen));  // lengths over 6 decades
    VectorXd phi = VectorXd::NullaryExpr(6, [&] { return nd(gen); });
    if (t % 5 == 0) phi *= 1e120;                    // the rescaled path (‖φ‖ out of range)
    ASSERT_EQ(fast.project(phi, d, a), Status::kOk);
    ASSERT_EQ(generic.project(phi, d, b), Status::kOk);
    ASSERT_EQ(fast.num_active(), generic.num_active());
    for (int k = 0; k < fast.num_active(); ++k) EXPECT_EQ(fast.active()[k], generic.active()[k]);
    EXPECT_LT((a - b).norm(), 1e-12 * phi.norm());
    EXPECT_LT((fast.lambda().head(m) - generic.lambda().head(m)).norm(),
              1e-12 * std::max(1.0, generic.lambda().head(m).norm()));
  }
}

TEST(Cone, KktConditionsOnRandomCases) {
  std::mt19937 gen(5);
  std::normal_distribution<double> nd;
  for (int n : {3, 6, 7}) {
    psvf::ConeProjector c(n, 500);
    VectorXd pd(n);
    for (int t = 0; t < 150; ++t) {
      const int m = (t * 37) % 500;
      const MatrixXd d = MatrixXd::NullaryExpr(n, m, [&] { return nd(gen); });
      const VectorXd phi = VectorXd::NullaryExpr(n, [&] { return nd(gen); });
      ASSERT_EQ(c.project(phi, d, pd), Status::kOk);
      const VectorXd lambda = c.lambda().head(m);
      ASSERT_GE(m == 0 ? 0.0 : lambda.minCoeff(), 0.0);
      EXPECT_LT((d * lambda - pd).norm(), 1e-12 * phi.norm());
      const VectorXd g = d.transpose() * (phi - pd);  // −∇ of ½‖δ*λ − φ‖²
      for (int j = 0; j < m; ++j) {
        const double scale = d.col(j).norm() * phi.norm();
        EXPECT_LE(g[j], 1e-9 * scale);                       // dual feasibility
        EXPECT_LE(std::abs(lambda[j] * g[j]), 1e-9 * scale * std::max(1.0, lambda[j]));  // complementarity
      }
      EXPECT_LE(pd.norm(), phi.norm() * (1 + 1e-12));
    }
  }
}

TEST(Cone, StaysInTheConeWhereGreedyNeedNot) {
  // Two vectors in the plane, φ outside their cone: the exact projection is the nearer edge.
  MatrixXd d(2, 2);
  d << 1, 1,
       0, 1;
  VectorXd phi(2), pd(2);
  phi << 1, -1;
  psvf::ConeProjector c(2, 2);
  ASSERT_EQ(c.project(phi, d, pd), Status::kOk);
  EXPECT_LT((pd - Eigen::Vector2d(1, 0)).norm(), 1e-15);
  phi << -1, 2;  // nearest point on the ray (1, 1): ((−1 + 2)/2)(1, 1)
  ASSERT_EQ(c.project(phi, d, pd), Status::kOk);
  EXPECT_LT((pd - Eigen::Vector2d(0.5, 0.5)).norm(), 1e-15);
  EXPECT_EQ(c.num_active(), 1);
  EXPECT_EQ(c.active()[0], 1);
}

TEST(LinearFixture, BettiniLineAndPlane) {
  // eq. 1: v = c (D f + c_τ (f − D f)), D = δ(δᵀδ)⁻¹δᵀ, computed here directly.
  std::mt19937 gen(6);
  std::normal_distribution<double> nd;
  for (int k : {1, 2}) {
    const MatrixXd delta = MatrixXd::NullaryExpr(3, k, [&] { return nd(gen); });
    const MatrixXd dd = delta * (delta.transpose() * delta).inverse() * delta.transpose();
    psvf::LinearFixture lf(delta, 0.3, 2.0);
    EXPECT_LT((lf.projector() - dd).norm(), 1e-12);
    VectorXd v(3);
    for (int t = 0; t < 20; ++t) {
      const VectorXd f = VectorXd::NullaryExpr(3, [&] { return nd(gen); });
      ASSERT_EQ(lf.filter(f, v), Status::kOk);
      const VectorXd expected = 2.0 * (dd * f + 0.3 * (f - dd * f));
      EXPECT_LT((v - expected).norm(), 1e-12 * f.norm());
    }
  }
  // line along x: f = (1, 2, 3), c_τ = 0.5, c = 2 -> (2, 2, 3)
  psvf::LinearFixture line(Eigen::Vector3d(4, 0, 0), 0.5, 2.0);
  VectorXd v(3);
  ASSERT_EQ(line.filter(Eigen::Vector3d(1, 2, 3), v), Status::kOk);
  EXPECT_LT((v - Eigen::Vector3d(2, 2, 3)).norm(), 1e-15);
  // plane spanned by non-orthogonal x and x + y: keeps (1, 2, 0), c_τ = 0 drops z
  MatrixXd plane(3, 2);
  plane << 1, 1, 0, 1, 0, 0;
  psvf::LinearFixture pl(plane, 0.0);
  ASSERT_EQ(pl.filter(Eigen::Vector3d(1, 2, 3), v), Status::kOk);
  EXPECT_LT((v - Eigen::Vector3d(1, 2, 0)).norm(), 1e-15);
  // ortho-impedance: the k = 1 case
  psvf::LinearFixture oi = psvf::ortho_impedance(Eigen::Vector3d(0, 0, -2), 0.1);
  ASSERT_EQ(oi.filter(Eigen::Vector3d(1, 2, 3), v), Status::kOk);
  EXPECT_LT((v - Eigen::Vector3d(0.1, 0.2, 3)).norm(), 1e-15);
}

TEST(Validation, ConstructionErrorsNameTheArgument) {
  EXPECT_NE(thrown_message([] { psvf::PositiveSpanFixture(0, 0.5); }).find("n:"), std::string::npos);
  EXPECT_NE(thrown_message([] { psvf::PositiveSpanFixture(3, 0.5, Method::kGreedy, -1); }).find("capacity"),
            std::string::npos);
  EXPECT_NE(thrown_message([] { psvf::PositiveSpanFixture(3, 1.5); }).find("c_tau = 1.5 is outside [0, 1]"),
            std::string::npos);
  EXPECT_NE(thrown_message([] { psvf::PositiveSpanFixture(3, -0.1); }).find("c_tau"), std::string::npos);
  EXPECT_NE(thrown_message([] { psvf::PositiveSpanFixture(3, std::nan("")); }).find("non-finite"),
            std::string::npos);
  EXPECT_NE(thrown_message([] { psvf::PositiveSpanFixture(3, Eigen::Vector2d(0.1, 0.2)); })
                .find("c_tau: expected a scalar or a vector of length n = 3, got length 2"),
            std::string::npos);
  EXPECT_NE(thrown_message([] { psvf::PositiveSpanFixture(3, Eigen::Vector3d(0.1, 2.0, 0.2)); })
                .find("c_tau[1] = 2 is outside [0, 1]"),
            std::string::npos);
  EXPECT_NE(thrown_message([] { psvf::method_from_string("fast"); }).find("method"), std::string::npos);
  EXPECT_EQ(psvf::method_from_string("cone"), Method::kCone);
  MatrixXd rank1(3, 2);
  rank1 << 1, 2, 1, 2, 0, 0;
  EXPECT_NE(thrown_message([&] { psvf::LinearFixture(rank1, 0.5); }).find("rank deficient"), std::string::npos);
  EXPECT_NE(thrown_message([] { psvf::LinearFixture(MatrixXd::Identity(3, 3), 0.5); }).find("0 < k < n"),
            std::string::npos);
  EXPECT_NE(thrown_message([] { psvf::ortho_impedance(Eigen::Vector3d::Zero(), 0.5); }).find("direction"),
            std::string::npos);
  psvf::PositiveSpanFixture f(3, 0.5);
  EXPECT_THROW(f.set_c_tau(2.0), std::invalid_argument);
  EXPECT_EQ(f.c_tau()[0], 0.5);  // unchanged after a rejected value
  psvf::LinearFixture lf(MatrixXd::Identity(3, 1), 0.5);
  EXPECT_EQ(lf.set_delta(rank1.leftCols(1) * 0.0), Status::kRankDeficient);
  EXPECT_EQ(lf.set_delta(MatrixXd::Identity(3, 2)), Status::kBadShape);
}

}  // namespace
