// Rotations and fixture-set generators.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "psvf/core/fixture_generators.hpp"
#include "psvf/core/rotations.hpp"

namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

Quaterniond random_quat(std::mt19937& gen) {
  std::normal_distribution<double> nd;
  Quaterniond q(nd(gen), nd(gen), nd(gen), nd(gen));
  return q.normalized();
}

TEST(Rotations, LogExpRoundTripAndAngleRange) {
  std::mt19937 gen(11);
  for (int t = 0; t < 1000; ++t) {
    const Quaterniond q = random_quat(gen);
    const Vector3d r = psvf::rotation_log(q);
    EXPECT_LE(r.norm(), M_PI + 1e-12);
    const Quaterniond back = psvf::rotation_exp(r);
    EXPECT_NEAR(std::abs(back.dot(q)), 1.0, 1e-12);  // same rotation (q ~ −q)
    // agrees with Eigen's angle-axis
    const Eigen::AngleAxisd aa(q);
    const double angle = aa.angle() > M_PI ? 2 * M_PI - aa.angle() : aa.angle();
    EXPECT_NEAR(r.norm(), angle, 1e-9);
  }
  // small angles: first-order accurate, exact zero
  EXPECT_EQ(psvf::rotation_log(Quaterniond::Identity()).norm(), 0.0);
  const Vector3d tiny(1e-10, -2e-10, 3e-10);
  EXPECT_LT((psvf::rotation_log(psvf::rotation_exp(tiny)) - tiny).norm(), 1e-22);
  // q and −q give the same rotation vector
  const Quaterniond q(Eigen::AngleAxisd(2.5, Vector3d(1, 2, 3).normalized()));
  Quaterniond neg;
  neg.coeffs() = -q.coeffs();
  EXPECT_LT((psvf::rotation_log(q) - psvf::rotation_log(neg)).norm(), 1e-12);
  EXPECT_LT((psvf::rotation_log(q) - 2.5 * Vector3d(1, 2, 3).normalized()).norm(), 1e-12);
}

TEST(Rotations, OrientationErrorIsWorldFrameAndIntegratesBack) {
  std::mt19937 gen(12);
  for (int t = 0; t < 200; ++t) {
    const Quaterniond q = random_quat(gen), target = random_quat(gen);
    const Vector3d e = psvf::orientation_error(target, q);
    // rotating q by e in the world frame reaches the target
    const Quaterniond reached = psvf::integrate_world(q, e, 1.0);
    EXPECT_LT(psvf::rotation_angle(reached, target), 1e-9);
    EXPECT_NEAR(psvf::rotation_angle(target, q), e.norm(), 1e-9);
  }
  // closed form: target = 90° about z from identity
  const Quaterniond rz(Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitZ()));
  EXPECT_LT((psvf::orientation_error(rz, Quaterniond::Identity()) - Vector3d(0, 0, M_PI / 2)).norm(), 1e-12);
}

TEST(Generators, TowardPointsOrientationsPoses) {
  Eigen::Matrix3Xd pts(3, 2);
  pts << 1, 0, 2, 1, 3, 0;
  const Vector3d p(0.5, 0.5, 0.5);
  Eigen::MatrixXd out(6, 2);
  ASSERT_EQ(psvf::fixtures::toward_points(pts, p, out), psvf::Status::kOk);
  EXPECT_LT((out.col(0) - (Eigen::Matrix<double, 6, 1>() << 0.5, 1.5, 2.5, 0, 0, 0).finished()).norm(), 1e-15);
  Eigen::Matrix4Xd quats(4, 2);
  const Quaterniond rz(Eigen::AngleAxisd(0.4, Vector3d::UnitZ()));
  const Quaterniond rx(Eigen::AngleAxisd(-0.7, Vector3d::UnitX()));
  quats.col(0) = rz.coeffs();  // x y z w
  quats.col(1) = rx.coeffs();
  ASSERT_EQ(psvf::fixtures::toward_orientations(quats, Quaterniond::Identity(), out), psvf::Status::kOk);
  EXPECT_LT((out.col(0).tail<3>() - Vector3d(0, 0, 0.4)).norm(), 1e-12);
  EXPECT_LT((out.col(1).tail<3>() - Vector3d(-0.7, 0, 0)).norm(), 1e-12);
  EXPECT_EQ(out.topRows<3>().norm(), 0.0);
  ASSERT_EQ(psvf::fixtures::toward_poses(pts, quats, p, rz, 0.25, out), psvf::Status::kOk);
  EXPECT_LT((out.col(0).head<3>() - Vector3d(0.5, 1.5, 2.5)).norm(), 1e-15);
  EXPECT_LT(out.col(0).tail<3>().norm(), 1e-12);  // already at the target orientation
  EXPECT_LT((out.col(1).tail<3>() - 0.25 * psvf::orientation_error(rx, rz)).norm(), 1e-12);
  Eigen::MatrixXd wrong(6, 3);
  EXPECT_EQ(psvf::fixtures::toward_points(pts, p, wrong), psvf::Status::kBadShape);
}

TEST(Generators, TowardPosesEqualsTheNormalisedLogOfEachColumn) {
  // toward_poses takes the logarithm of q_j ⊗ q⁻¹ without normalising q_j or the product (the
  // angle and the axis do not depend on the length): it must equal
  // rot_scale · rotation_log(normalised(q_j) ⊗ normalised(q)⁻¹) for quaternions of any length,
  // for angles near 0 (the series branch) and near π, and for a zero quaternion.
  std::mt19937 gen(5);
  std::uniform_real_distribution<double> len(1e-3, 1e3);
  std::normal_distribution<double> nd;
  constexpr int kCols = 400;
  Eigen::Matrix3Xd pts(3, kCols);
  Eigen::Matrix4Xd quats(4, kCols);
  const Quaterniond q = Quaterniond(random_quat(gen).coeffs() * 3.7);
  for (int j = 0; j < kCols; ++j) {
    pts.col(j) = Vector3d(nd(gen), nd(gen), nd(gen));
    Quaterniond qj = random_quat(gen);
    const double tiny = std::pow(10.0, -4.0 - 12.0 * (j % 7) / 6.0);  // angles 1e-4 ... 1e-16 rad
    if (j % 4 == 1) qj = Quaterniond(psvf::rotation_exp(tiny * Vector3d(nd(gen), nd(gen), nd(gen)).normalized())) * q.normalized();
    if (j % 4 == 2) qj = Quaterniond(psvf::rotation_exp((M_PI - std::max(tiny, 1e-10)) * Vector3d(nd(gen), nd(gen), nd(gen)).normalized())) * q.normalized();
    quats.col(j) = qj.coeffs() * len(gen);
  }
  quats.col(7).setZero();
  const Vector3d p(0.1, -0.2, 0.3);
  Eigen::MatrixXd out(6, kCols);
  ASSERT_EQ(psvf::fixtures::toward_poses(pts, quats, p, q, 0.3, out), psvf::Status::kOk);
  for (int j = 0; j < kCols; ++j) {
    const Eigen::Vector4d c = quats.col(j);
    const Vector3d expected =
        j == 7 ? Vector3d::Zero()
               : Vector3d(0.3 * psvf::rotation_log(Quaterniond(c / c.norm()) * q.normalized().conjugate()));
    EXPECT_LT((out.col(j).tail<3>() - expected).norm(), 1e-12) << "column " << j;
    EXPECT_EQ((out.col(j).head<3>() - (pts.col(j) - p)).norm(), 0.0);
  }
}

TEST(Generators, TowardPosesEveryColumnCountLayoutAndAngle) {
  // The columns go through the arc tangents a chunk at a time: every count (whole chunks, a
  // partial last one, none), strided inputs and outputs (blocks of larger matrices), and angles
  // from 0 to exactly π (w = 0) must give each column's own 2·atan2(‖vec‖, |w|)·axis.
  std::mt19937 gen(6);
  std::normal_distribution<double> nd;
  const Quaterniond q = random_quat(gen);
  const Vector3d p(-0.3, 0.05, 0.4);
  for (int m = 0; m <= 19; ++m) {
    Eigen::Matrix3Xd pts_big = Eigen::Matrix3Xd::NullaryExpr(3, 2 * m + 1, [&] { return nd(gen); });
    Eigen::Matrix4Xd quats(4, m);
    for (int j = 0; j < m; ++j) {
      const double angle = M_PI * j / std::max(1, m - 1);  // 0 … π, π exactly for the last
      const Vector3d axis = Vector3d(nd(gen), nd(gen), nd(gen)).normalized();
      quats.col(j) = (Quaterniond(Eigen::AngleAxisd(angle, axis)) * q).coeffs();
    }
    Eigen::Map<const Eigen::Matrix3Xd, 0, Eigen::OuterStride<>> pts(pts_big.data(), 3, m, Eigen::OuterStride<>(6));
    Eigen::MatrixXd out_big = Eigen::MatrixXd::Constant(6, m + 3, 7.0);
    ASSERT_EQ(psvf::fixtures::toward_poses(pts, quats, p, q, 0.5, out_big.middleCols(2, m)), psvf::Status::kOk);
    for (int j = 0; j < m; ++j) {
      const Quaterniond qj(quats(3, j), quats(0, j), quats(1, j), quats(2, j));
      const Quaterniond d = qj * q.conjugate();
      const double s = d.vec().norm();
      const double angle = 2.0 * std::atan2(s, std::abs(d.w()));
      const Vector3d axis = s > 0.0 ? Vector3d((d.w() < 0.0 ? -1.0 : 1.0) * d.vec() / s) : Vector3d::Zero();
      EXPECT_LT((out_big.col(2 + j).tail<3>() - 0.5 * angle * axis).norm(), 1e-12) << "m = " << m << ", column " << j;
      EXPECT_EQ((out_big.col(2 + j).head<3>() - (pts.col(j) - p)).norm(), 0.0) << "m = " << m << ", column " << j;
    }
    // columns outside the block are untouched
    EXPECT_TRUE((out_big.leftCols(2).array() == 7.0).all());
    EXPECT_TRUE((out_big.col(m + 2).array() == 7.0).all());
  }
}

TEST(Generators, TowardPosesAtHalfATurnAndForAZeroQuaternionInStridedColumns) {
  // With q the identity the product is q_j itself: w = 0 exactly gives the angle π (atan(∞)), a zero
  // quaternion a zero rotation; the quaternions are read through an outer stride.
  Eigen::Matrix4Xd big = Eigen::Matrix4Xd::Zero(4, 10);
  big.col(0) << 0.0, 0.0, 2.0, 0.0;              // half a turn about z, length 2, w = +0
  big.col(2) << 0.6, -0.8, 0.0, -0.0;            // half a turn, w = −0
  big.col(4) << 0.0, 0.0, 0.0, 0.0;              // zero quaternion
  big.col(6) << 1e-20, 0.0, 0.0, 3.0;            // 6.7e-21 rad about x (the series)
  big.col(8) << 0.0, std::sin(0.25), 0.0, std::cos(0.25);  // 0.5 rad about y
  const Eigen::Map<const Eigen::Matrix4Xd, 0, Eigen::OuterStride<>> quats(big.data(), 4, 5, Eigen::OuterStride<>(8));
  const Eigen::Matrix3Xd pts = Eigen::Matrix3Xd::Zero(3, 5);
  Eigen::MatrixXd out(6, 5);
  ASSERT_EQ(psvf::fixtures::toward_poses(pts, quats, Vector3d::Zero(), Quaterniond::Identity(), 1.0, out),
            psvf::Status::kOk);
  EXPECT_LT((out.col(0).tail<3>() - Vector3d(0, 0, M_PI)).norm(), 1e-15);
  EXPECT_LT((out.col(1).tail<3>() - M_PI * Vector3d(0.6, -0.8, 0.0)).norm(), 1e-15);
  EXPECT_EQ(out.col(2).tail<3>().norm(), 0.0);
  EXPECT_LT((out.col(3).tail<3>() - Vector3d(2e-20 / 3.0, 0, 0)).norm(), 1e-35);
  EXPECT_LT((out.col(4).tail<3>() - Vector3d(0, 0.5, 0)).norm(), 1e-15);
}

TEST(Generators, TowardPosesRefusesANonFiniteEntryAnywhere) {
  // The finiteness screen of the per-tick inputs (contiguous or strided) finds a NaN or an
  // infinity in any column and row.
  std::mt19937 gen(7);
  const Quaterniond q = random_quat(gen);
  constexpr int kCols = 13;
  Eigen::Matrix3Xd pts = Eigen::Matrix3Xd::Random(3, 2 * kCols);
  Eigen::Matrix4Xd quats = Eigen::Matrix4Xd::Random(4, kCols);
  Eigen::MatrixXd out(6, kCols);
  Eigen::Map<const Eigen::Matrix3Xd, 0, Eigen::OuterStride<>> strided(pts.data(), 3, kCols, Eigen::OuterStride<>(6));
  for (const double bad : {std::nan(""), HUGE_VAL, -HUGE_VAL}) {
    for (int j = 0; j < kCols; ++j)
      for (int r = 0; r < 4; ++r) {
        Eigen::Matrix4Xd qb = quats;
        qb(r, j) = bad;
        EXPECT_EQ(psvf::fixtures::toward_poses(pts.leftCols(kCols), qb, Vector3d::Zero(), q, 1.0, out),
                  psvf::Status::kNonFinite) << "quaternion " << j << ", row " << r;
        if (r == 3) continue;
        Eigen::Matrix3Xd pb = pts;
        pb(r, j) = bad;
        EXPECT_EQ(psvf::fixtures::toward_poses(pb.leftCols(kCols), quats, Vector3d::Zero(), q, 1.0, out),
                  psvf::Status::kNonFinite) << "point " << j << ", row " << r;
        pb = pts;
        pb(r, 2 * j) = bad;  // column j of the strided view
        Eigen::Map<const Eigen::Matrix3Xd, 0, Eigen::OuterStride<>> sb(pb.data(), 3, kCols, Eigen::OuterStride<>(6));
        EXPECT_EQ(psvf::fixtures::toward_poses(sb, quats, Vector3d::Zero(), q, 1.0, out), psvf::Status::kNonFinite)
            << "strided point " << j << ", row " << r;
      }
  }
  // and finite large values are not mistaken for non-finite ones (x − x = 0 for every finite x)
  Eigen::Matrix3Xd large = Eigen::Matrix3Xd::Constant(3, kCols, 1e308);
  EXPECT_EQ(psvf::fixtures::toward_poses(large, quats, Vector3d::Zero(), q, 1.0, out), psvf::Status::kOk);
  EXPECT_EQ(psvf::fixtures::toward_poses(strided, quats, Vector3d::Zero(), q, 1.0, out), psvf::Status::kOk);
}

TEST(Generators, ProximalSubsetCountsAndOrder) {
  // points on the x axis at 0.10, 0.20, ..., 1.00 m; from the origin d = 10 cm -> ⌊10/3⌋ = 3
  Eigen::Matrix3Xd pts = Eigen::Matrix3Xd::Zero(3, 10);
  for (int j = 0; j < 10; ++j) pts(0, 9 - j) = 0.1 * (j + 1);
  psvf::fixtures::ProximalSelector sel(10);
  ASSERT_EQ(sel.select(pts, Vector3d::Zero()), 3);
  EXPECT_EQ(sel.indices(), (std::vector<int>{9, 8, 7}));
  // right next to a target: at least one
  ASSERT_EQ(sel.select(pts, Vector3d(0.99, 0, 0)), 1);
  EXPECT_EQ(sel.indices()[0], 0);
  // far away: capped at m
  ASSERT_EQ(sel.select(pts, Vector3d(-5, 0, 0)), 10);
  // units: the same geometry in cm
  ASSERT_EQ(sel.select(pts * 100.0, Vector3d::Zero(), 1.0), 3);
  EXPECT_EQ(sel.select(Eigen::Matrix3Xd::Zero(3, 11), Vector3d::Zero()), 0);  // over capacity
}

TEST(Generators, PathFollowerNearestAheadBehind) {
  Eigen::Matrix3Xd path(3, 3);  // L-shaped: (0,0,0) -> (1,0,0) -> (1,1,0)
  path << 0, 1, 1, 0, 0, 1, 0, 0, 0;
  psvf::fixtures::PathFollower f(path, 0.25, 2, 1);
  EXPECT_DOUBLE_EQ(f.length(), 2.0);
  EXPECT_EQ(f.columns(), 4);
  Eigen::MatrixXd out(6, 4);
  const Vector3d p(0.9, -0.2, 0.1);
  ASSERT_EQ(f.generate(p, out), psvf::Status::kOk);
  // nearest point (0.9, 0, 0), ahead 1.15 -> (1, 0.15, 0), 1.4 -> (1, 0.4, 0), behind 0.65
  EXPECT_LT((out.col(0).head<3>() - (Vector3d(0.9, 0, 0) - p)).norm(), 1e-12);
  EXPECT_LT((out.col(1).head<3>() - (Vector3d(1, 0.15, 0) - p)).norm(), 1e-12);
  EXPECT_LT((out.col(2).head<3>() - (Vector3d(1, 0.4, 0) - p)).norm(), 1e-12);
  EXPECT_LT((out.col(3).head<3>() - (Vector3d(0.65, 0, 0) - p)).norm(), 1e-12);
  EXPECT_EQ(out.bottomRows<3>().norm(), 0.0);
  // beyond the end: clamped to the last vertex
  ASSERT_EQ(f.generate(Vector3d(1, 3, 0), out), psvf::Status::kOk);
  EXPECT_LT((out.col(1).head<3>() - Vector3d(0, -2, 0)).norm(), 1e-12);
  EXPECT_THROW(psvf::fixtures::PathFollower(path, 0.0), std::invalid_argument);
  EXPECT_THROW(psvf::fixtures::PathFollower(path, 0.1, -1), std::invalid_argument);
}

}  // namespace
