#pragma once
// Shared helpers of the robot tests: an independent WAM forward kinematics from Barrett's DH table and
// a closed-loop WAM simulation (controller at 500 Hz, dynamics at 1 kHz).
#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "psvf/robot/arm_sim.hpp"
#include "psvf/robot/cartesian_velocity_controller.hpp"
#include "psvf/robot/robot_model.hpp"
#include "psvf/core/rotations.hpp"

namespace psvf::test {

/// Standard DH (libbarrett wam7w.conf): T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i), then the toolplate
/// (alpha = pi/2) and the Barrett Hand palm 0.08 m along the toolplate z axis.
inline Eigen::Isometry3d wam_dh_fk(const Eigen::VectorXd& q, bool palm = true) {
  const double alpha[7] = {-M_PI / 2, M_PI / 2, -M_PI / 2, M_PI / 2, -M_PI / 2, M_PI / 2, -M_PI / 2};
  const double a[7] = {0, 0, 0.045, -0.045, 0, 0, 0};
  const double d[7] = {0, 0, 0.55, 0, 0.3, 0, 0.0609};
  auto dh = [](double theta, double dd, double aa, double al) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.rotate(Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()));
    T.translate(Eigen::Vector3d(0, 0, dd));
    T.translate(Eigen::Vector3d(aa, 0, 0));
    T.rotate(Eigen::AngleAxisd(al, Eigen::Vector3d::UnitX()));
    return T;
  };
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 7; ++i) T = T * dh(q(i), d[i], a[i], alpha[i]);
  T = T * dh(0.0, 0.0, 0.0, M_PI / 2);  // toolplate
  if (palm) T.translate(Eigen::Vector3d(0, 0, 0.08));
  return T;
}

/// Rotation angle between two poses, rad.
inline double angle_between(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B) {
  return rotation_angle(Eigen::Quaterniond(A.linear()), Eigen::Quaterniond(B.linear()));
}

/// Uniform random joints within the limits shrunk by `margin` rad on each side.
inline Eigen::VectorXd random_q(const RobotModel& m, std::mt19937& rng, double margin = 0.0) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::VectorXd q(m.n_joints());
  for (int i = 0; i < m.n_joints(); ++i) {
    const double lo = m.q_min()(i) + margin, hi = m.q_max()(i) - margin;
    q(i) = lo + (hi - lo) * u(rng);
  }
  return q;
}

/// A non-singular working pose of the WAM (palm in front of the shoulder), rad.
inline Eigen::VectorXd wam_ready() {
  Eigen::VectorXd q(7);
  q << 0.0, 0.6, 0.0, 1.6, 0.0, 0.9, 0.0;
  return q;
}

}  // namespace psvf::test
