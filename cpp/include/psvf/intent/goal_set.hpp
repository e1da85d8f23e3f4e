#pragma once
/// \file goal_set.hpp
/// The goals of a scene: G goals, each a set of k_g grasp poses (positions in m, unit quaternions
/// x, y, z, w), stored contiguously (3 × K and 4 × K, K = Σ k_g) so that per-tick code reads them
/// without allocating.
#include <Eigen/Dense>
#include <vector>

namespace psvf::intent {

class GoalSet {
 public:
  /// An empty set (G = 0).
  GoalSet() = default;
  /// \param[in] positions  per goal, its grasp positions (3 × k_g, k_g ≥ 1) [m]
  /// \param[in] quats      per goal, its grasp orientations (4 × k_g, x y z w, non-zero; normalised here)
  /// Throws std::invalid_argument naming the goal and the argument (sizes, non-finite, zero quaternion).
  GoalSet(const std::vector<Eigen::Matrix3Xd>& positions, const std::vector<Eigen::Matrix4Xd>& quats);

  /// Number of goals G.
  int size() const noexcept { return static_cast<int>(count_.size()); }
  /// Total number of grasp poses K = Σ k_g.
  int total() const noexcept { return static_cast<int>(positions_.cols()); }
  /// Index of goal g's first pose in positions()/quats().
  int begin(int g) const noexcept { return begin_[static_cast<size_t>(g)]; }
  /// Number of poses k_g of goal g.
  int count(int g) const noexcept { return count_[static_cast<size_t>(g)]; }
  /// Largest k_g.
  int max_count() const noexcept;
  /// All grasp positions (3 × K) [m], goal by goal.
  const Eigen::Matrix3Xd& positions() const noexcept { return positions_; }
  /// All grasp orientations (4 × K, unit, x y z w), goal by goal.
  const Eigen::Matrix4Xd& quats() const noexcept { return quats_; }

 private:
  Eigen::Matrix3Xd positions_;
  Eigen::Matrix4Xd quats_;
  std::vector<int> begin_;
  std::vector<int> count_;
};

}  // namespace psvf::intent
