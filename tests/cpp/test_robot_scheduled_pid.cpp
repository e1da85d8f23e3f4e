// JointPid's inertia-scheduled gains and brake, and CartesianVelocityController's extra joint limits,
// against independent expectations: KDL's joint-space inertia computed here, the closed-form laws,
// and the fixed-gain default staying untouched.
#include <cmath>

#include <gtest/gtest.h>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>

#include "psvf/robot/cartesian_velocity_controller.hpp"
#include "psvf/robot/joint_pid.hpp"
#include "robot_test_util.hpp"

using namespace psvf;

namespace {

Eigen::MatrixXd inertia_with_armature(const RobotModel& model, const Eigen::VectorXd& q) {
  KDL::ChainDynParam dyn(model.chain(), KDL::Vector(0, 0, -9.81));
  KDL::JntArray kq(model.n_joints());
  kq.data = q;
  KDL::JntSpaceInertiaMatrix M(model.n_joints());
  dyn.JntToMass(kq, M);
  Eigen::MatrixXd out = M.data;
  out.diagonal() += model.armature();
  return out;
}

}  // namespace

TEST(ScheduledPid, GainsFollowTheInertiaDiagonalAtEveryPose) {
  RobotModel model(robot_urdf_path("wam"));
  JointPidOptions po;
  po.scheduled_bandwidth_hz = 4.0;
  po.scheduled_damping_ratio = 0.8;
  const JointPidGains g0 = JointPidGains::from_model(model, 4.0);
  JointPid pid(model, g0, po);
  const double w = 2 * M_PI * 4.0;
  Eigen::VectorXd tau(7), qd = Eigen::VectorXd::Zero(7), cmd = Eigen::VectorXd::Zero(7);
  for (int k = 0; k < 5; ++k) {
    Eigen::VectorXd q = test::wam_ready();
    q.array() += 0.3 * std::sin(1.0 + k);
    q(3) = 0.5 + 0.4 * k;  // the elbow changes the shoulder inertia a lot
    ASSERT_EQ(pid.update(cmd, q, qd, tau), Status::kOk);
    const Eigen::VectorXd I = inertia_with_armature(model, q).diagonal();
    for (int i = 0; i < 7; ++i) {
      EXPECT_NEAR(pid.gains().kp(i), I(i) * w * w, 1e-9 * I(i) * w * w);
      EXPECT_NEAR(pid.gains().kd(i), 2 * 0.8 * I(i) * w, 1e-9 * I(i) * w);
      EXPECT_NEAR(pid.gains().ki(i), I(i) * w * w * w / 10, 1e-9 * I(i) * w * w * w);
      EXPECT_EQ(pid.gains().i_limit(i), g0.i_limit(i));
    }
    EXPECT_TRUE(pid.mass_matrix().isApprox(inertia_with_armature(model, q), 1e-12));
  }
}

TEST(ScheduledPid, OffByDefaultKeepsTheGivenGains) {
  RobotModel model(robot_urdf_path("wam"));
  const JointPidGains g0 = JointPidGains::from_model(model);
  CartesianVelocityController ctl(model, g0);
  EXPECT_EQ(ctl.pid().options().scheduled_bandwidth_hz, 0.0);
  EXPECT_FALSE(ctl.limits().enabled);
  Eigen::VectorXd q = test::wam_ready(), qd = Eigen::VectorXd::Zero(7), tau(7);
  Eigen::Matrix<double, 6, 1> v;
  v << 0.05, 0, 0, 0, 0, 0;
  for (int k = 0; k < 10; ++k) ctl.update(v, q, qd, tau);
  EXPECT_EQ(ctl.pid().gains().kp, g0.kp);
  EXPECT_EQ(ctl.pid().gains().kd, g0.kd);
}

TEST(ScheduledPid, BadScheduleOptionsAreNamed) {
  RobotModel model(robot_urdf_path("wam"));
  JointPidOptions po;
  po.scheduled_bandwidth_hz = -1.0;
  try {
    JointPid pid(model, JointPidGains::from_model(model), po);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("scheduled_bandwidth_hz"), std::string::npos);
  }
  po.scheduled_bandwidth_hz = 4.0;
  po.scheduled_damping_ratio = 0.0;
  EXPECT_THROW(JointPid(model, JointPidGains::from_model(model), po), std::invalid_argument);
  CartesianLimitOptions lim;
  lim.joint_margin = -0.1;
  try {
    CartesianVelocityController ctl(model, JointPidGains::from_model(model), "", {}, {}, lim);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("joint_margin"), std::string::npos);
  }
}

TEST(ScheduledPid, BrakeIsGravityMinusInertiaTimesVelocityOverTAndHolds) {
  RobotModel model(robot_urdf_path("wam"));
  JointPidOptions po;
  po.scheduled_bandwidth_hz = 4.0;
  CartesianVelocityController ctl(model, JointPidGains::from_model(model, 4.0), "", {}, po);
  Eigen::VectorXd q = test::wam_ready(), qd(7), tau(7);
  qd << 0.02, -0.03, 0.01, 0.04, -0.02, 0.03, -0.01;  // small: no torque limit reached
  const double T = 0.05;
  ASSERT_EQ(ctl.brake(q, qd, T, tau), Status::kOk);
  // independent g(q): KDL RNE at zero velocity and acceleration
  KDL::ChainIdSolver_RNE rne(model.chain(), KDL::Vector(0, 0, -9.81));
  KDL::JntArray kq(7), z(7), out(7);
  kq.data = q;
  KDL::Wrenches f(model.chain().getNrOfSegments(), KDL::Wrench::Zero());
  rne.CartToJnt(kq, z, z, f, out);
  const Eigen::VectorXd expect = out.data - inertia_with_armature(model, q) * qd / T;
  EXPECT_TRUE(tau.isApprox(expect, 1e-10)) << tau.transpose() << "\n" << expect.transpose();
  EXPECT_FALSE(ctl.pid().saturated().any());
  EXPECT_TRUE(ctl.setpoint().isApprox(q, 0.0));
  EXPECT_TRUE(ctl.qd_command().isZero(0.0));
  // A huge velocity saturates and is clipped to ±tau_max.
  ASSERT_EQ(ctl.brake(q, model.qd_max() * 2.0, 0.006, tau), Status::kOk);
  EXPECT_TRUE(ctl.pid().saturated().any());
  for (int i = 0; i < 7; ++i) EXPECT_LE(std::abs(tau(i)), model.tau_max()(i));
  // Bad inputs: status, zero torque, no throw.
  EXPECT_EQ(ctl.brake(q, qd, 0.0, tau), Status::kNonFinite);
  EXPECT_TRUE(tau.isZero(0.0));
  Eigen::VectorXd bad = q;
  bad(0) = std::nan("");
  EXPECT_EQ(ctl.hold(bad), Status::kNonFinite);
}

TEST(ScheduledPid, LimitsZeroCommandsIntoTheJointMarginAndCapVelocity) {
  RobotModel model(robot_urdf_path("wam"));
  CartesianLimitOptions lim;
  lim.enabled = true;
  lim.joint_margin = 0.05;
  lim.velocity_fraction = 0.5;
  CartesianVelocityController ctl(model, JointPidGains::from_model(model), "", {}, {}, lim);
  Eigen::VectorXd q = test::wam_ready(), qd = Eigen::VectorXd::Zero(7), tau(7);
  q(3) = model.q_max()(3) - 0.02;  // inside the margin (TwistSolver alone would still move it)
  Eigen::Matrix<double, 6, 1> v;
  bool saw = false;
  for (int s = 0; s < 2; ++s) {
    for (int a = 0; a < 6; ++a) {
      v.setZero();
      v(a) = s ? 50.0 : -50.0;  // far beyond the velocity limit
      ctl.update(v, q, qd, tau);
      EXPECT_LE(ctl.qd_command()(3), 0.0);
      EXPECT_TRUE(ctl.velocity_limited() || ctl.qd_command().isZero(0.0));
      for (int i = 0; i < 7; ++i) EXPECT_LE(std::abs(ctl.qd_command()(i)), 0.5 * model.qd_max()(i) + 1e-12);
      saw = saw || ctl.position_limited();
    }
  }
  EXPECT_TRUE(saw);
}
