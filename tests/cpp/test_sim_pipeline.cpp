// The in-process experiment pipeline (psvf_sim): kinematic palm, success/timeout, fixture effect.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <stdexcept>

#include "psvf/sim/palm_plant.hpp"
#include "psvf/sim/teleop_pipeline.hpp"

namespace {
using psvf::sim::KinematicPalm;
using psvf::sim::TeleopPipeline;
using psvf::sim::TrialState;
using Vec6 = Eigen::Matrix<double, 6, 1>;

constexpr double kPi = 3.14159265358979323846;

Eigen::Matrix3Xd sphere_points(double r, int n) {
  // deterministic spread on the sphere (golden-angle spiral)
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n, rho = std::sqrt(1 - z * z), a = i * 2.399963229728653;
    p.col(i) << r * rho * std::cos(a), r * rho * std::sin(a), r * z;
  }
  return p;
}

Eigen::Matrix4Xd quats_at_angle(double angle, int n) {
  Eigen::Matrix3Xd axes = sphere_points(1.0, n);
  Eigen::Matrix4Xd q(4, n);
  for (int i = 0; i < n; ++i) {
    Eigen::Quaterniond r(Eigen::AngleAxisd(angle, axes.col(i).normalized()));
    q.col(i) = r.coeffs();
  }
  return q;
}

struct KinematicTrial : ::testing::Test {
  Eigen::Matrix<double, 6, 6> m = Eigen::Matrix<double, 6, 6>::Identity();
  TeleopPipeline pipe{std::make_unique<KinematicPalm>(0.04), m, 0.03, 500};
  Eigen::Matrix3Xd pts = sphere_points(0.12, 16);
  Eigen::Matrix4Xd qs = quats_at_angle(40 * kPi / 180, 16);
  bool begin(const Eigen::Vector3d& start, const Eigen::Quaterniond& q0, double c_tau, double timeout) {
    return pipe.begin_trial(start, q0, Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), pts, qs,
                            Vec6::Constant(c_tau), timeout, 0.12, 40 * kPi / 180);
  }
};

TEST(KinematicPalm, ZeroLagIntegratesTheTwistExactly) {
  KinematicPalm palm(0.0);
  ASSERT_TRUE(palm.move_to(Eigen::Vector3d(1, 2, 3), Eigen::Quaterniond::Identity()));
  Vec6 tw;
  tw << 0.1, -0.2, 0.05, 0, 0, 0.5;
  for (int k = 0; k < 500; ++k) ASSERT_EQ(palm.step(tw, 0.002), psvf::Status::kOk);
  EXPECT_NEAR((palm.position() - Eigen::Vector3d(1.1, 1.8, 3.05)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(palm.orientation().angularDistance(Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()))),
              0.0, 1e-9);
  EXPECT_EQ(palm.step(Vec6::Constant(NAN), 0.002), psvf::Status::kNonFinite);
  EXPECT_THROW(KinematicPalm(-1.0), std::invalid_argument);
}

TEST(KinematicPalm, LagFollowsTheFirstOrderResponse) {
  KinematicPalm palm(0.04);
  palm.move_to(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity());
  Vec6 tw = Vec6::Zero();
  tw[0] = 1.0;
  for (int k = 0; k < 50; ++k) palm.step(tw, 0.002);  // 0.1 s
  EXPECT_NEAR(palm.joint_velocities()[0], 1.0 - std::exp(-0.1 / 0.04), 1e-12);
}

TEST_F(KinematicTrial, SucceedsOnEnteringTheRegion) {
  ASSERT_TRUE(begin(Eigen::Vector3d(-0.3, 0, 0), Eigen::Quaterniond::Identity(), 1.0, 6.0));
  EXPECT_EQ(pipe.state(), TrialState::kRunning);
  Vec6 u = Vec6::Zero();
  u[0] = 0.1;
  TrialState s = TrialState::kRunning;
  int periods = 0;
  while (s == TrialState::kRunning && periods < 1000) {
    s = pipe.step(u);
    ++periods;
  }
  ASSERT_EQ(s, TrialState::kSuccess);
  // x(t) = v (t − τ(1 − e^{−t/τ})) = 0.18 m  →  t ≈ 1.84 s
  const double t = pipe.success_time();
  EXPECT_NEAR(0.1 * (t - 0.04 * (1 - std::exp(-t / 0.04))), 0.18, 0.1 * 0.004);
  EXPECT_LE((pipe.plant().position()).norm(), 0.12);
  EXPECT_EQ(pipe.step(u), TrialState::kSuccess);  // finished trials do not move
}

TEST_F(KinematicTrial, TimesOutAtTheTimeoutTick) {
  ASSERT_TRUE(begin(Eigen::Vector3d(-0.3, 0, 0), Eigen::Quaterniond::Identity(), 1.0, 5.37));
  TrialState s = TrialState::kRunning;
  while (s == TrialState::kRunning) s = pipe.step(Vec6::Zero());
  EXPECT_EQ(s, TrialState::kTimeout);
  EXPECT_NEAR(pipe.time(), 5.37, 0.002 + 1e-9);
  EXPECT_TRUE(std::isnan(pipe.success_time()));
}

TEST_F(KinematicTrial, NeedsTheOrientationTooAndRebuildsDeltaStar) {
  Eigen::Quaterniond q0(Eigen::AngleAxisd(70 * kPi / 180, Eigen::Vector3d::UnitZ()));
  ASSERT_TRUE(begin(Eigen::Vector3d(0.05, 0, 0), q0, 1.0, 6.0));
  EXPECT_EQ(pipe.state(), TrialState::kRunning);  // inside 12 cm but 70° off
  Vec6 u = Vec6::Zero();
  u[5] = -0.5;
  TrialState s = pipe.step(u);
  EXPECT_EQ(pipe.delta_star().cols(), 32);
  // translational columns [p_i − p; 0], rotational [0; log(q_i q⁻¹)]
  EXPECT_NEAR((pipe.delta_star().col(0).head<3>() - (pts.col(0) - Eigen::Vector3d(0.05, 0, 0))).norm(), 0.0, 1e-12);
  EXPECT_EQ(pipe.delta_star().col(0).tail<3>().norm(), 0.0);
  EXPECT_EQ(pipe.delta_star().col(20).head<3>().norm(), 0.0);
  while (s == TrialState::kRunning) s = pipe.step(u);
  ASSERT_EQ(s, TrialState::kSuccess);
  const double t = pipe.success_time();
  EXPECT_NEAR(0.5 * (t - 0.04 * (1 - std::exp(-t / 0.04))), 30 * kPi / 180, 0.5 * 0.004);
}

TEST_F(KinematicTrial, AttenuatesInputAwayFromTheTargetByCTau) {
  Vec6 u = Vec6::Zero();
  u[0] = -0.1;  // away from every boundary point
  for (double c : {0.0, 0.5, 1.0}) {
    ASSERT_TRUE(begin(Eigen::Vector3d(-0.3, 0, 0), Eigen::Quaterniond::Identity(), c, 6.0));
    pipe.step(u);
    EXPECT_NEAR(pipe.v()[0], -0.1 * c, 1e-12) << "c_tau " << c;
    EXPECT_EQ(pipe.phi()[0], -0.1);
  }
}

TEST(TeleopPipeline, ValidatesItsArguments) {
  Eigen::Matrix<double, 6, 6> m = Eigen::Matrix<double, 6, 6>::Identity();
  EXPECT_THROW(TeleopPipeline(std::make_unique<KinematicPalm>(), m, 0.031, 500), std::invalid_argument);
  EXPECT_THROW(TeleopPipeline(nullptr, m, 0.03, 500), std::invalid_argument);
  TeleopPipeline p(std::make_unique<KinematicPalm>(), m, 0.03, 500, psvf::Method::kGreedy, 4);
  EXPECT_EQ(p.ticks_per_input(), 15);
  EXPECT_THROW(p.begin_trial(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), Eigen::Vector3d::Ones(),
                             Eigen::Quaterniond::Identity(), sphere_points(0.1, 3), quats_at_angle(0.5, 3),
                             Vec6::Constant(0.5), 5.0, 0.1, 0.5),
               std::invalid_argument);  // 6 columns > capacity 4
  EXPECT_THROW(p.begin_trial(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), Eigen::Vector3d::Ones(),
                             Eigen::Quaterniond::Identity(), sphere_points(0.1, 2), quats_at_angle(0.5, 2),
                             Vec6::Constant(1.5), 5.0, 0.1, 0.5),
               std::invalid_argument);  // c_tau out of [0, 1]
}
}  // namespace
