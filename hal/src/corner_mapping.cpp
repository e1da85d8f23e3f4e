#include "psvf/hal/corner_mapping.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace psvf::hal {

CornerMapping::CornerMapping(const Eigen::MatrixXd& corners, double linear_gain, double angular_gain) {
  if (corners.rows() != 6 || corners.cols() < 1) {
    std::ostringstream os;
    os << "corners: expected a 6 x k matrix with k >= 1, got " << corners.rows() << " x " << corners.cols();
    throw std::invalid_argument(os.str());
  }
  if (!corners.allFinite()) throw std::invalid_argument("corners: non-finite entry");
  if (!(linear_gain > 0.0) || !std::isfinite(linear_gain))
    throw std::invalid_argument("linear_gain: must be finite and > 0, got " + std::to_string(linear_gain));
  if (!(angular_gain > 0.0) || !std::isfinite(angular_gain))
    throw std::invalid_argument("angular_gain: must be finite and > 0, got " + std::to_string(angular_gain));
  m_ = corners;
  for (int j = 0; j < m_.cols(); ++j) {
    double lin = m_.col(j).head<3>().norm();
    double ang = m_.col(j).tail<3>().norm();
    if (lin > 0.0 && ang > 0.0)
      throw std::invalid_argument("corners: column " + std::to_string(j) + " mixes linear and angular components");
    if (lin == 0.0 && ang == 0.0) throw std::invalid_argument("corners: column " + std::to_string(j) + " is zero");
    m_.col(j) *= (lin > 0.0 ? linear_gain / lin : angular_gain / ang);
  }
}

Eigen::Matrix3d CornerMapping::corner_basis() {
  Eigen::Matrix3d b;
  b.col(0) = Eigen::Vector3d(1, 1, 1) / std::sqrt(3.0);
  b.col(1) = Eigen::Vector3d(1, -1, 0) / std::sqrt(2.0);
  b.col(2) = Eigen::Vector3d(1, 1, -2) / std::sqrt(6.0);
  return b;
}

CornerMapping CornerMapping::sixaxis(double linear_gain, double angular_gain) {
  const Eigen::Matrix3d b = corner_basis();
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(6, 6);
  c.block<3, 1>(0, 0) = b.col(0);  // left stick up     -> linear corner (1,1,1)
  c.block<3, 1>(0, 1) = b.col(1);  // left stick right  -> orthogonal linear corner
  c.block<3, 1>(0, 2) = b.col(2);  // right stick up    -> third linear corner
  c.block<3, 1>(3, 3) = b.col(2);  // right stick right -> angular corner
  c.block<3, 1>(3, 4) = b.col(0);  // R2 - R1           -> yaw+pitch+roll corner (1,1,1)
  c.block<3, 1>(3, 5) = b.col(1);  // L2 - L1           -> orthogonal angular corner
  return CornerMapping(c, linear_gain, angular_gain);
}

bool CornerMapping::map(const double* axes, int count, Eigen::Ref<Eigen::Matrix<double, 6, 1>> phi) const noexcept {
  phi.setZero();
  const int k = static_cast<int>(m_.cols());
  for (int j = 0; j < k && j < count; ++j) {
    if (!std::isfinite(axes[j])) {
      phi.setZero();
      return false;
    }
    phi += m_.col(j) * axes[j];
  }
  return true;
}

}  // namespace psvf::hal
