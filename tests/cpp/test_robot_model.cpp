// RobotModel: URDF -> KDL chain; FK against an independent DH implementation, Jacobian against finite
// differences, clear errors for bad files, frames and joint vectors.
#include <cstdio>
#include <fstream>
#include <functional>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "psvf/robot/robot_model.hpp"
#include "robot_test_util.hpp"

using psvf::RobotModel;

namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(RobotModel, WamStructureAndLimits) {
  RobotModel wam(psvf::robot_urdf_path("wam"));
  EXPECT_EQ(wam.n_joints(), 7);
  EXPECT_EQ(wam.tip_frame(), "palm");
  EXPECT_EQ(wam.base_frame(), "base_link");
  EXPECT_EQ(wam.joint_names().front(), "j1");
  EXPECT_EQ(wam.joint_names().back(), "j7");
  for (int i = 0; i < 7; ++i) {
    EXPECT_LT(wam.q_min()(i), wam.q_max()(i));
    EXPECT_GT(wam.qd_max()(i), 0.0);
    EXPECT_GT(wam.tau_max()(i), 0.0);
    EXPECT_GT(wam.armature()(i), 0.0);
  }
  EXPECT_DOUBLE_EQ(wam.q_min()(3), -0.9);  // elbow range from Barrett's manual
  EXPECT_DOUBLE_EQ(wam.tau_max()(6), 5.0);
}

TEST(RobotModel, WamFkEqualsDhTableAtRandomConfigurations) {
  RobotModel wam(psvf::robot_urdf_path("wam"));
  psvf::Kinematics kin(wam);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-M_PI, M_PI);
  const int palm = wam.frame_index("palm"), plate = wam.frame_index("toolplate");
  double worst_p = 0.0, worst_r = 0.0;
  for (int trial = 0; trial < 500; ++trial) {
    Eigen::VectorXd q(7);
    for (int i = 0; i < 7; ++i) q(i) = u(rng);  // any angles: FK is defined beyond the limits too
    Eigen::Isometry3d T, Tp;
    ASSERT_EQ(kin.fk(q, palm, T), psvf::Status::kOk);
    ASSERT_EQ(kin.fk(q, plate, Tp), psvf::Status::kOk);
    const Eigen::Isometry3d ref = psvf::test::wam_dh_fk(q, true), ref_plate = psvf::test::wam_dh_fk(q, false);
    worst_p = std::max({worst_p, (T.translation() - ref.translation()).norm(),
                        (Tp.translation() - ref_plate.translation()).norm()});
    worst_r = std::max({worst_r, psvf::test::angle_between(T, ref), psvf::test::angle_between(Tp, ref_plate)});
  }
  EXPECT_LT(worst_p, 1e-9);
  EXPECT_LT(worst_r, 1e-9);
  // The palm is 0.9909 m above the shoulder with the arm straight up (0.55 + 0.3 + 0.0609 + 0.08).
  const Eigen::Isometry3d up = wam.fk(Eigen::VectorXd::Zero(7), "palm");
  EXPECT_NEAR(up.translation().z(), 0.9909, 1e-12);
}

TEST(RobotModel, JacobianEqualsFiniteDifferencesAtEveryFrame) {
  for (const char* robot : {"wam", "denso"}) {
    RobotModel m(psvf::robot_urdf_path(robot));
    psvf::Kinematics kin(m);
    std::mt19937 rng(11);
    const int n = m.n_joints();
    const double h = 1e-6;
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::VectorXd q = psvf::test::random_q(m, rng);
      for (int f = 1; f < static_cast<int>(m.frame_names().size()); ++f) {
        psvf::Jacobian6 J(6, n);
        ASSERT_EQ(kin.jacobian(q, f, J), psvf::Status::kOk);
        for (int j = 0; j < n; ++j) {
          Eigen::VectorXd qp = q, qm = q;
          qp(j) += h;
          qm(j) -= h;
          Eigen::Isometry3d Tp, Tm;
          kin.fk(qp, f, Tp);
          kin.fk(qm, f, Tm);
          const Eigen::Vector3d v = (Tp.translation() - Tm.translation()) / (2 * h);
          const Eigen::AngleAxisd aa(Tp.linear() * Tm.linear().transpose());
          const Eigen::Vector3d w = aa.axis() * aa.angle() / (2 * h);
          EXPECT_LT((J.col(j).head<3>() - v).norm(), 1e-7) << robot << " frame " << m.frame_names()[f] << " joint " << j;
          EXPECT_LT((J.col(j).tail<3>() - w).norm(), 1e-7) << robot << " frame " << m.frame_names()[f] << " joint " << j;
        }
      }
    }
  }
}

TEST(RobotModel, DensoTargetFrameAndChain) {
  RobotModel denso(psvf::robot_urdf_path("denso"));
  EXPECT_EQ(denso.n_joints(), 6);
  EXPECT_EQ(denso.tip_frame(), "target");
  // Straight up: 0.1815 + 0.1635 + 0.305 + 0.1645 + 0.1355 + 0.07 to the flange, target 0.15 further.
  const Eigen::Isometry3d T = denso.fk(Eigen::VectorXd::Zero(6));
  EXPECT_NEAR(T.translation().z(), 1.17, 1e-12);
  EXPECT_NEAR(T.translation().x(), -0.01, 1e-12);
  // A shorter chain chosen by name ends at the flange.
  RobotModel flange(psvf::robot_urdf_path("denso"), "flange");
  EXPECT_EQ(flange.tip_frame(), "flange");
  EXPECT_NEAR(flange.fk(Eigen::VectorXd::Zero(6)).translation().z(), 1.02, 1e-12);
}

TEST(RobotModel, ShortChainWorks) {
  // base -> forearm: a 3-joint chain (shorter than 6; no KDL wdls solver involved anywhere)
  RobotModel arm(psvf::robot_urdf_path("wam"), "upper_arm_link");
  EXPECT_EQ(arm.n_joints(), 3);
  const psvf::Jacobian6 J = arm.jacobian(Eigen::Vector3d(0.1, 0.2, 0.3));
  EXPECT_EQ(J.cols(), 3);
}

TEST(RobotModel, ClearErrors) {
  const std::string wam_path = psvf::robot_urdf_path("wam");
  std::string e = error_of([] { RobotModel m("/nonexistent/robot.urdf"); });
  EXPECT_NE(e.find("/nonexistent/robot.urdf"), std::string::npos) << e;
  EXPECT_NE(e.find("does not exist"), std::string::npos) << e;

  const std::string bad = "/tmp/psvf_robot_test_malformed.urdf";
  std::ofstream(bad) << "<robot name='x'><link name='a'/><joint name='j' type='revolute'><parent link='a'/>";
  e = error_of([&] { RobotModel m(bad); });
  EXPECT_NE(e.find(bad), std::string::npos) << e;
  EXPECT_NE(e.find("malformed"), std::string::npos) << e;
  std::remove(bad.c_str());

  e = error_of([&] { RobotModel m(wam_path, "no_such_frame"); });
  EXPECT_NE(e.find("no_such_frame"), std::string::npos) << e;
  EXPECT_NE(e.find(wam_path), std::string::npos) << e;

  RobotModel wam(wam_path);
  e = error_of([&] { wam.fk(Eigen::VectorXd::Zero(7), "elbow"); });
  EXPECT_NE(e.find("unknown frame 'elbow'"), std::string::npos) << e;
  e = error_of([&] { wam.fk(Eigen::VectorXd::Zero(6)); });
  EXPECT_NE(e.find("q must have 7 entries"), std::string::npos) << e;
  Eigen::VectorXd nan_q = Eigen::VectorXd::Zero(7);
  nan_q(2) = std::nan("");
  e = error_of([&] { wam.jacobian(nan_q); });
  EXPECT_NE(e.find("finite"), std::string::npos) << e;

  // Per-tick variants report instead of throwing.
  psvf::Kinematics kin(wam);
  Eigen::Isometry3d T;
  EXPECT_EQ(kin.fk(Eigen::VectorXd::Zero(6), wam.tip_index(), T), psvf::Status::kBadShape);
  EXPECT_EQ(kin.fk(nan_q, wam.tip_index(), T), psvf::Status::kNonFinite);
  EXPECT_EQ(kin.fk(Eigen::VectorXd::Zero(7), 99, T), psvf::Status::kBadShape);

  e = error_of([] { psvf::robot_urdf_path("hexapod"); });
  EXPECT_NE(e.find("hexapod"), std::string::npos) << e;
}
