// DENSO target positioner: commanded target poses are reached (IK + joint trajectory) and reported.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "psvf/core/rotations.hpp"
#include "psvf/robot/target_positioner.hpp"
#include "robot_test_util.hpp"

using namespace psvf;

namespace {

Eigen::VectorXd denso_ready() {
  Eigen::VectorXd q(6);
  q << 0.0, 0.3, 1.2, 0.0, -0.5, 0.0;
  return q;
}

}  // namespace

TEST(DensoPositioner, BringsTargetToCommandedPosesAndReportsThem) {
  RobotModel denso(robot_urdf_path("denso"));
  TargetPositioner pos(denso, denso_ready(), 0.002);
  Kinematics kin(denso);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Isometry3d start = pos.pose();
  for (int trial = 0; trial < 12; ++trial) {
    // Commanded poses around the ready pose: up to 15 cm and 40° away (the experiment's range).
    Eigen::Isometry3d goal = start;
    goal.translation() += 0.15 * Eigen::Vector3d(u(rng), u(rng), u(rng)) / std::sqrt(3.0);
    const Eigen::Vector3d axis = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    goal.linear() = Eigen::AngleAxisd(0.7 * u(rng), axis).toRotationMatrix() * start.linear();
    const double T = pos.move_to(goal);
    EXPECT_GT(T, 0.0);
    int steps = 0;
    while (!pos.done()) {
      ASSERT_EQ(pos.step(), Status::kOk);
      for (int i = 0; i < 6; ++i) {
        ASSERT_LE(std::abs(pos.qd()(i)), 0.5 * denso.qd_max()(i) * (1 + 1e-9));  // within the limits used
        ASSERT_GE(pos.q()(i), denso.q_min()(i));
        ASSERT_LE(pos.q()(i), denso.q_max()(i));
      }
      ASSERT_LT(++steps, 100000);
    }
    EXPECT_NEAR(steps * 0.002, T, 0.0021);
    const Eigen::Isometry3d& reported = pos.pose();
    EXPECT_LT((reported.translation() - goal.translation()).norm(), 1e-3);
    EXPECT_LT(test::angle_between(reported, goal), 0.5 * M_PI / 180.0);
    // The report is where the arm's target really is.
    Eigen::Isometry3d fk;
    kin.fk(pos.q(), denso.tip_index(), fk);
    EXPECT_LT((fk.translation() - reported.translation()).norm(), 1e-12);
  }
}

TEST(DensoPositioner, TrajectoryIsSmoothInJointSpace) {
  RobotModel denso(robot_urdf_path("denso"));
  TargetPositioner pos(denso, denso_ready(), 0.002);
  Eigen::VectorXd goal = denso_ready();
  goal(0) += 0.8;
  goal(4) -= 0.4;
  pos.move_to_joints(goal);
  Eigen::VectorXd prev = pos.q();
  const Eigen::VectorXd start = pos.q();
  double max_jump = 0.0;
  while (!pos.done()) {
    pos.step();
    max_jump = std::max(max_jump, (pos.q() - prev).cwiseAbs().maxCoeff());
    // Every joint moves on the straight joint-space line from start to goal.
    const double s = (pos.q()(0) - start(0)) / 0.8;
    EXPECT_NEAR(pos.q()(4), start(4) - 0.4 * s, 1e-12);
    prev = pos.q();
  }
  EXPECT_LE(max_jump, 0.5 * denso.qd_max()(0) * 0.002 + 1e-12);
  EXPECT_TRUE(pos.qd().isZero());
  EXPECT_LT((pos.q() - goal).norm(), 1e-15);
}

TEST(DensoPositioner, RejectsUnreachableAndBadPoses) {
  RobotModel denso(robot_urdf_path("denso"));
  TargetPositioner pos(denso, denso_ready(), 0.002);
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() << 3.0, 0.0, 0.5;  // beyond the VS060's reach
  try {
    pos.move_to(far);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no inverse-kinematics solution"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(pos.done());  // still holding where it was
  Eigen::Isometry3d nan_pose = pos.pose();
  nan_pose.translation().x() = std::nan("");
  EXPECT_THROW(pos.move_to(nan_pose), std::invalid_argument);
  Eigen::VectorXd out_of_range = denso_ready();
  out_of_range(1) = 3.0;
  EXPECT_THROW(pos.move_to_joints(out_of_range), std::invalid_argument);
  EXPECT_THROW(TargetPositioner(denso, Eigen::VectorXd::Zero(5)), std::invalid_argument);
  // Options that would make every move fail (or never finish) are refused at construction,
  // naming the option, instead of surfacing later as "no inverse-kinematics solution".
  for (int which = 0; which < 3; ++which) {
    TargetPositionerOptions o;
    if (which == 0) o.ik_restarts = -1;
    if (which == 1) o.ik_position_tolerance = 0.0;
    if (which == 2) o.min_duration = std::nan("");
    try {
      TargetPositioner bad(denso, denso_ready(), 0.002, o);
      ADD_FAILURE() << "expected std::invalid_argument for option " << which;
    } catch (const std::invalid_argument& e) {
      const char* name[] = {"ik_restarts", "ik_position_tolerance", "min_duration"};
      EXPECT_NE(std::string(e.what()).find(name[which]), std::string::npos) << e.what();
    }
  }
}

TEST(DensoPositioner, PositionAndQuaternionInterface) {
  RobotModel denso(robot_urdf_path("denso"));
  TargetPositioner pos(denso, denso_ready(), 0.002);
  const Eigen::Vector3d p = pos.pose().translation() + Eigen::Vector3d(-0.04, 0.06, 0.03);
  const Eigen::Quaterniond q = rotation_exp(Eigen::Vector3d(0.0, 0.25, -0.2)) * pos.orientation();
  pos.move_to(p, q);
  while (!pos.done()) pos.step();
  EXPECT_LT((pos.pose().translation() - p).norm(), 1e-3);
  EXPECT_LT(rotation_angle(pos.orientation(), q), 0.5 * M_PI / 180.0);
  EXPECT_LT(orientation_error(q, pos.orientation()).norm(), 0.5 * M_PI / 180.0);
}
