#pragma once
/// \file corner_mapping.hpp
/// Input DoF → user command φ (paper section III-A): each input DoF moves the palm toward a
/// "corner" — a direction spanning either the three linear or the three angular velocities
/// (e.g. stick up → toward the (1,1,1) corner of the workspace; a trigger pair → a
/// simultaneous yaw, pitch and roll toward the (1,1,1) corner of angular velocity).
#include <Eigen/Dense>
#include <string>
#include <vector>

namespace psvf::hal {

/// φ = M a, M = [d_1 … d_k] with d_i = gain_i · corner_i, a the input DoF (each in [-1, 1]).
class CornerMapping {
 public:
  /// \param[in] corners  6 × k directions (twist space [v; ω]), each column non-zero; a column
  ///                     is normalised and must be purely linear or purely angular
  /// \param[in] linear_gain   m/s at full deflection of a linear DoF (> 0)
  /// \param[in] angular_gain  rad/s at full deflection of an angular DoF (> 0)
  /// Throws std::invalid_argument naming the bad argument.
  CornerMapping(const Eigen::MatrixXd& corners, double linear_gain, double angular_gain);
  /// The default Sixaxis corners: sticks → three orthonormal linear corners with the first
  /// along (1,1,1)/√3 plus one angular corner, triggers → the other two angular corners.
  static CornerMapping sixaxis(double linear_gain = 0.10, double angular_gain = 0.50);
  /// Orthonormal corner basis of R³ with the first vector (1,1,1)/√3: columns
  /// (1,1,1)/√3, (1,−1,0)/√2, (1,1,−2)/√6.
  static Eigen::Matrix3d corner_basis();

  /// φ (dim 6, [m/s; rad/s]) for the input DoF `axes` (dim k); entries beyond k are ignored,
  /// missing ones read 0, non-finite ones make the result zero and return false.
  bool map(const double* axes, int count, Eigen::Ref<Eigen::Matrix<double, 6, 1>> phi) const noexcept;
  /// The mapping matrix M (6 × k), gains included.
  const Eigen::MatrixXd& matrix() const noexcept { return m_; }
  int num_inputs() const noexcept { return static_cast<int>(m_.cols()); }

 private:
  Eigen::MatrixXd m_;
};

}  // namespace psvf::hal
