#pragma once
/// \file fixture_generators.hpp
/// Fixture-set generators: the columns of δ* (6 × m twists [v; ω]) pointing from the current pose
/// toward targets. Positions in m, rotation vectors in rad, quaternions scalar-last (x, y, z, w).
/// Every per-tick call writes into caller-owned storage and never allocates.
#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <vector>

#include "psvf/core/status.hpp"

namespace psvf::fixtures {

/// Columns [p_i − p; 0 0 0] toward target points.
/// \param[in]  points  target positions p_i (3 × m, m)
/// \param[in]  p       current position (m)
/// \param[out] out     fixture vectors (6 × m); may be a block of a larger matrix
/// \return kBadShape if out is not 6 × m, kNonFinite on NaN/Inf (out then zero), else kOk
Status toward_points(const Eigen::Ref<const Eigen::Matrix3Xd>& points, const Eigen::Vector3d& p,
                     Eigen::Ref<Eigen::MatrixXd> out) noexcept;

/// Columns [0 0 0; log(q_i ⊗ q⁻¹)] toward target orientations (rotation vectors, world frame).
/// \param[in]  quats_xyzw  target orientations, one unit quaternion (x, y, z, w) per column (4 × m)
/// \param[in]  q           current orientation
/// \param[out] out         fixture vectors (6 × m)
Status toward_orientations(const Eigen::Ref<const Eigen::Matrix4Xd>& quats_xyzw,
                           const Eigen::Quaterniond& q, Eigen::Ref<Eigen::MatrixXd> out) noexcept;

/// Coordinated 6-D columns [p_i − p; rot_scale · log(q_i ⊗ q⁻¹)] toward target poses.
/// \param[in]  points      target positions (3 × m, m)
/// \param[in]  quats_xyzw  target orientations (4 × m, x y z w)
/// \param[in]  p, q        current pose
/// \param[in]  rot_scale   metres per radian weighting the rotational part (≥ 0)
/// \param[out] out         fixture vectors (6 × m)
Status toward_poses(const Eigen::Ref<const Eigen::Matrix3Xd>& points,
                    const Eigen::Ref<const Eigen::Matrix4Xd>& quats_xyzw, const Eigen::Vector3d& p,
                    const Eigen::Quaterniond& q, double rot_scale,
                    Eigen::Ref<Eigen::MatrixXd> out) noexcept;

/// The proximal subset of targets used by the grasp simulation: the ⌊d/3⌋ (at least 1) targets
/// nearest to the current position, nearest first, d being the distance in cm to the nearest.
class ProximalSelector {
 public:
  /// \param[in] capacity  largest number of targets m (0 ≤ capacity ≤ kMaxCapacity); allocates all workspace
  explicit ProximalSelector(int capacity);

  /// Selects the subset. Never allocates, never throws.
  /// \param[in] points       target positions (3 × m, m ≤ capacity)
  /// \param[in] p            current position
  /// \param[in] cm_per_unit  centimetres per unit of `points` (100 for metres)
  /// \return number of indices selected (0 when m = 0, m > capacity or input is non-finite)
  int select(const Eigen::Ref<const Eigen::Matrix3Xd>& points, const Eigen::Vector3d& p,
             double cm_per_unit = 100.0) noexcept;

  /// Indices into `points` of the last selection, nearest first (size = last select() result).
  const std::vector<int>& indices() const noexcept { return indices_; }
  int capacity() const noexcept { return capacity_; }

 private:
  int capacity_;
  std::vector<int> order_;
  std::vector<double> dist2_;
  std::vector<int> indices_;
};

/// Path following (paper Fig. 3): columns toward the nearest point of a polyline and toward the
/// points `spacing` apart (arc length) ahead of it — and behind it, for bidirectional following.
/// Points beyond either end of the path are clamped to that end. The spacing sets how tightly the
/// path is followed: closely spaced points give a narrow cone around the path direction.
class PathFollower {
 public:
  /// \param[in] path     polyline vertices (3 × K, K ≥ 1, m), traversed from column 0 to K−1
  /// \param[in] spacing  arc length between consecutive guide points (m, > 0)
  /// \param[in] ahead    guide points ahead of the nearest point (≥ 0)
  /// \param[in] behind   guide points behind it (≥ 0; > 0 for bidirectional following)
  /// Throws std::invalid_argument naming the bad argument.
  PathFollower(const Eigen::Matrix3Xd& path, double spacing, int ahead = 3, int behind = 0);

  /// Number of columns generate() writes: 1 + ahead + behind.
  int columns() const noexcept { return 1 + ahead_ + behind_; }

  /// Writes [g_i − p; 0 0 0] for the guide points g_i: nearest point first, then ahead 1..A,
  /// then behind 1..B. Never allocates, never throws.
  /// \param[in]  p    current position (m)
  /// \param[out] out  fixture vectors (6 × columns())
  Status generate(const Eigen::Vector3d& p, Eigen::Ref<Eigen::MatrixXd> out) noexcept;

  /// Point of the path at arc length s (m), clamped to [0, length()].
  Eigen::Vector3d point_at(double s) const noexcept;
  /// Arc length (m) of the point nearest to p.
  double nearest_arc_length(const Eigen::Vector3d& p) const noexcept;
  /// Total arc length of the path (m).
  double length() const noexcept { return cumulative_[cumulative_.size() - 1]; }
  double spacing() const noexcept { return spacing_; }

 private:
  Eigen::Matrix3Xd path_;
  Eigen::VectorXd cumulative_;  // K, arc length at each vertex
  double spacing_;
  int ahead_;
  int behind_;
};

}  // namespace psvf::fixtures
