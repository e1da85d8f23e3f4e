// WamPalm: the simulated WAM through its Cartesian velocity controller as the pipeline's plant.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "psvf/sim/teleop_pipeline.hpp"
#include "psvf/sim/wam_palm.hpp"

namespace {
using psvf::sim::WamPalm;
using Vec6 = Eigen::Matrix<double, 6, 1>;

Eigen::Quaterniond palm_forward() {  // palm normal (tool z) along +x
  return Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()));
}

TEST(WamPalm, MovesToTheStartPoseAtRest) {
  WamPalm wam;
  const Eigen::Vector3d p(0.45, 0.0, 0.35);
  ASSERT_TRUE(wam.move_to(p, palm_forward()));
  EXPECT_LT((wam.position() - p).norm(), 1e-5);
  EXPECT_LT(wam.orientation().angularDistance(palm_forward()), 1e-5);
  EXPECT_EQ(wam.joint_velocities().norm(), 0.0);
  EXPECT_EQ(wam.dof(), 7);
  // holds the pose with zero twist (gravity compensated PID)
  for (int k = 0; k < 500; ++k) ASSERT_EQ(wam.step(Vec6::Zero(), 0.002), psvf::Status::kOk);
  EXPECT_LT((wam.position() - p).norm(), 2e-3);
  // the same pose gives the same joints whatever came before
  const Eigen::VectorXd q1 = wam.joint_positions();
  ASSERT_TRUE(wam.move_to(Eigen::Vector3d(0.5, 0.1, 0.3), palm_forward()));
  ASSERT_TRUE(wam.move_to(p, palm_forward()));
  WamPalm fresh;
  ASSERT_TRUE(fresh.move_to(p, palm_forward()));
  EXPECT_EQ((wam.joint_positions() - fresh.joint_positions()).norm(), 0.0);
  EXPECT_FALSE(wam.move_to(Eigen::Vector3d(3.0, 0, 0), palm_forward()));  // out of reach
  (void)q1;
}

TEST(WamPalm, TracksACommandedTwist) {
  WamPalm wam;
  const Eigen::Vector3d p(0.45, 0.0, 0.35);
  ASSERT_TRUE(wam.move_to(p, palm_forward()));
  Vec6 tw = Vec6::Zero();
  tw << 0.08, -0.05, 0.03, 0.0, 0.0, 0.3;
  for (int k = 0; k < 500; ++k) wam.step(tw, 0.002);  // 1 s
  // the controller integrates the commanded joint velocity into the setpoint; the palm follows with
  // the arm's tracking lag (PID against inertia and friction), so after 1 s it has moved roughly the
  // commanded distance (the kinematic solution alone is exact to 0.1 mm; the dynamic arm lags by up to
  // ~2 cm on the base joint here)
  const Eigen::Vector3d moved = wam.position() - p;
  EXPECT_NEAR(moved.x(), 0.08, 0.025);
  EXPECT_NEAR(moved.y(), -0.05, 0.025);
  EXPECT_NEAR(moved.z(), 0.03, 0.025);
  EXPECT_GT(moved.normalized().dot(tw.head<3>().normalized()), 0.95);
  const double turned = wam.orientation().angularDistance(palm_forward());
  EXPECT_NEAR(turned, 0.3, 0.06);  // rotation tracked within the arm's lag and coupling
  EXPECT_EQ(wam.step(tw, 0.001), psvf::Status::kBadShape);  // only the control period
}

TEST(WamPalm, DrivesTheTeleopPipeline) {
  Eigen::Matrix<double, 6, 6> m = 0.2 * Eigen::Matrix<double, 6, 6>::Identity();
  psvf::sim::TeleopPipeline pipe(std::make_unique<WamPalm>(), m, 0.03, 500);
  Eigen::Matrix3Xd pts(3, 6);
  pts << 0.12, -0.12, 0, 0, 0, 0,  //
      0, 0, 0.12, -0.12, 0, 0,     //
      0, 0, 0, 0, 0.12, -0.12;
  const Eigen::Vector3d target(0.70, 0.0, 0.35);
  pts.colwise() += target;
  Eigen::Matrix4Xd qs(4, 1);
  qs.col(0) = palm_forward().coeffs();
  ASSERT_TRUE(pipe.begin_trial(Eigen::Vector3d(0.45, 0, 0.35), palm_forward(), target, palm_forward(), pts, qs,
                               Vec6::Constant(0.2), 6.0, 0.12, 0.7));
  Vec6 u = Vec6::Zero();
  u[0] = 0.5;  // 0.1 m/s toward the target along +x
  psvf::sim::TrialState s = psvf::sim::TrialState::kRunning;
  while (s == psvf::sim::TrialState::kRunning) s = pipe.step(u);
  EXPECT_EQ(s, psvf::sim::TrialState::kSuccess);
  EXPECT_GT(pipe.success_time(), 1.2);  // 0.13 m at 0.1 m/s plus the arm's lag
  EXPECT_LT(pipe.success_time(), 1.8);
}
}  // namespace
