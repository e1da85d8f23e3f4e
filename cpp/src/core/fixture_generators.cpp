#include "psvf/core/fixture_generators.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "check.hpp"
#include "rotation_log_impl.hpp"
#include "psvf/core/positive_span_fixture.hpp"  // kMaxCapacity
#include "psvf/core/rotations.hpp"

namespace psvf::fixtures {

namespace {
Eigen::Quaterniond quat_of(const Eigen::Ref<const Eigen::Matrix4Xd>& q, Eigen::Index j) {
  return Eigen::Quaterniond(q(3, j), q(0, j), q(1, j), q(2, j));
}
}  // namespace

Status toward_points(const Eigen::Ref<const Eigen::Matrix3Xd>& points, const Eigen::Vector3d& p,
                     Eigen::Ref<Eigen::MatrixXd> out) noexcept {
  if (out.rows() != 6 || out.cols() != points.cols()) return Status::kBadShape;
  if (!points.allFinite() || !p.allFinite()) {
    out.setZero();
    return Status::kNonFinite;
  }
  out.topRows<3>() = points.colwise() - p;
  out.bottomRows<3>().setZero();
  return Status::kOk;
}

Status toward_orientations(const Eigen::Ref<const Eigen::Matrix4Xd>& quats_xyzw,
                           const Eigen::Quaterniond& q, Eigen::Ref<Eigen::MatrixXd> out) noexcept {
  if (out.rows() != 6 || out.cols() != quats_xyzw.cols()) return Status::kBadShape;
  if (!quats_xyzw.allFinite() || !q.coeffs().allFinite()) {
    out.setZero();
    return Status::kNonFinite;
  }
  const Eigen::Quaterniond q_inv = q.normalized().conjugate();
  out.topRows<3>().setZero();
  for (Eigen::Index j = 0; j < quats_xyzw.cols(); ++j)
    out.col(j).tail<3>() = rotation_log(quat_of(quats_xyzw, j).normalized() * q_inv);
  return Status::kOk;
}

Status toward_poses(const Eigen::Ref<const Eigen::Matrix3Xd>& points,
                    const Eigen::Ref<const Eigen::Matrix4Xd>& quats_xyzw, const Eigen::Vector3d& p,
                    const Eigen::Quaterniond& q, double rot_scale,
                    Eigen::Ref<Eigen::MatrixXd> out) noexcept {
  if (points.cols() != quats_xyzw.cols() || out.rows() != 6 || out.cols() != points.cols())
    return Status::kBadShape;
  if (!detail::all_finite<3>(points) || !detail::all_finite<4>(quats_xyzw) || !p.allFinite() ||
      !q.coeffs().allFinite() || !std::isfinite(rot_scale)) {
    out.setZero();
    return Status::kNonFinite;
  }
  const Eigen::Quaterniond q_inv = q.normalized().conjugate();
  // Column j: p_j − p over rot_scale·log(q_j ⊗ q⁻¹), taken without normalising q_j (see
  // rotation_log_impl.hpp), kLogChunk columns at a time so that the arc tangents vectorise.
  using detail::kLogChunk;
  double s2[kLogChunk], w[kLogChunk], f[kLogChunk];
  const Eigen::Index m = points.cols();
  for (Eigen::Index j0 = 0; j0 < m; j0 += kLogChunk) {
    const int c = static_cast<int>(std::min<Eigen::Index>(kLogChunk, m - j0));
    for (int i = 0; i < c; ++i) {
      Eigen::Map<Eigen::Matrix<double, 6, 1>> col(out.col(j0 + i).data());
      const Eigen::Map<const Eigen::Quaterniond> qj(quats_xyzw.col(j0 + i).data());  // x, y, z, w
      const Eigen::Quaterniond d = qj * q_inv;
      col.head<3>() = points.col(j0 + i) - p;
      col.tail<3>() = d.w() < 0.0 ? Eigen::Vector3d(-d.vec()) : Eigen::Vector3d(d.vec());
      s2[i] = col.tail<3>().squaredNorm();
      w[i] = std::abs(d.w());
    }
    for (int i = c; i < kLogChunk; ++i) s2[i] = w[i] = 0.0;  // factor 0, unused
    detail::rotation_log_factors(s2, w, f);
    for (int i = 0; i < c; ++i) {
      auto rot = out.col(j0 + i).tail<3>();
      rot = rot_scale * (f[i] * rot);
    }
  }
  return Status::kOk;
}

// ---------------------------------------------------------------------------------------------

ProximalSelector::ProximalSelector(int capacity) : capacity_(capacity) {
  if (capacity < 0) detail::fail("capacity: must be >= 0, got " + std::to_string(capacity));
  if (capacity > kMaxCapacity)
    detail::fail("capacity: must be <= " + std::to_string(kMaxCapacity) + ", got " + std::to_string(capacity));
  order_.resize(static_cast<size_t>(capacity));
  dist2_.resize(static_cast<size_t>(capacity));
  indices_.reserve(static_cast<size_t>(capacity));
}

int ProximalSelector::select(const Eigen::Ref<const Eigen::Matrix3Xd>& points,
                             const Eigen::Vector3d& p, double cm_per_unit) noexcept {
  indices_.clear();
  const auto m = static_cast<int>(points.cols());
  if (m == 0 || m > capacity_ || !points.allFinite() || !p.allFinite() ||
      !(std::isfinite(cm_per_unit) && cm_per_unit > 0.0))
    return 0;
  int nearest = 0;
  for (int j = 0; j < m; ++j) {
    dist2_[static_cast<size_t>(j)] = (points.col(j) - p).squaredNorm();
    order_[static_cast<size_t>(j)] = j;
    if (dist2_[static_cast<size_t>(j)] < dist2_[static_cast<size_t>(nearest)]) nearest = j;
  }
  const double d_cm = std::sqrt(dist2_[static_cast<size_t>(nearest)]) * cm_per_unit;
  const double kd = std::floor(d_cm / 3.0);
  const int k = kd >= m ? m : std::max(1, static_cast<int>(kd));
  const auto less = [this](int a, int b) {
    const double da = dist2_[static_cast<size_t>(a)], db = dist2_[static_cast<size_t>(b)];
    return da < db || (da == db && a < b);
  };
  std::partial_sort(order_.begin(), order_.begin() + k, order_.begin() + m, less);
  indices_.assign(order_.begin(), order_.begin() + k);  // within reserved capacity
  return k;
}

// ---------------------------------------------------------------------------------------------

PathFollower::PathFollower(const Eigen::Matrix3Xd& path, double spacing, int ahead, int behind)
    : path_(path), spacing_(spacing), ahead_(ahead), behind_(behind) {
  if (path.cols() < 1) detail::fail("path: expected at least one vertex (shape (K, 3), K >= 1)");
  detail::require_finite(path, "path");
  if (!(std::isfinite(spacing) && spacing > 0.0))
    detail::fail("spacing: expected a finite arc length > 0, got " + std::to_string(spacing));
  if (ahead < 0) detail::fail("ahead: must be >= 0, got " + std::to_string(ahead));
  if (behind < 0) detail::fail("behind: must be >= 0, got " + std::to_string(behind));
  cumulative_.setZero(path.cols());
  for (Eigen::Index i = 1; i < path.cols(); ++i)
    cumulative_[i] = cumulative_[i - 1] + (path.col(i) - path.col(i - 1)).norm();
}

Eigen::Vector3d PathFollower::point_at(double s) const noexcept {
  const Eigen::Index k = path_.cols();
  if (k == 1 || !(s > 0.0)) return path_.col(0);
  if (s >= cumulative_[k - 1]) return path_.col(k - 1);
  // first vertex with cumulative > s
  const double* begin = cumulative_.data();
  const Eigen::Index i = std::upper_bound(begin, begin + k, s) - begin;  // 1 ≤ i ≤ k−1
  const double seg = cumulative_[i] - cumulative_[i - 1];
  const double t = seg > 0.0 ? (s - cumulative_[i - 1]) / seg : 0.0;
  return path_.col(i - 1) + t * (path_.col(i) - path_.col(i - 1));
}

double PathFollower::nearest_arc_length(const Eigen::Vector3d& p) const noexcept {
  const Eigen::Index k = path_.cols();
  double best_d2 = (path_.col(0) - p).squaredNorm();
  double best_s = 0.0;
  for (Eigen::Index i = 1; i < k; ++i) {
    const Eigen::Vector3d a = path_.col(i - 1);
    const Eigen::Vector3d ab = path_.col(i) - a;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    const double d2 = (a + t * ab - p).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best_s = cumulative_[i - 1] + t * (cumulative_[i] - cumulative_[i - 1]);
    }
  }
  return best_s;
}

Status PathFollower::generate(const Eigen::Vector3d& p, Eigen::Ref<Eigen::MatrixXd> out) noexcept {
  if (out.rows() != 6 || out.cols() != columns()) return Status::kBadShape;
  out.setZero();
  if (!p.allFinite()) return Status::kNonFinite;
  const double s = nearest_arc_length(p);
  out.col(0).head<3>() = point_at(s) - p;
  for (int i = 1; i <= ahead_; ++i) out.col(i).head<3>() = point_at(s + i * spacing_) - p;
  for (int i = 1; i <= behind_; ++i)
    out.col(ahead_ + i).head<3>() = point_at(s - i * spacing_) - p;
  return Status::kOk;
}

}  // namespace psvf::fixtures
