// The grasp-manifold simulation loop: closed-form runs, the proximal heuristic, the sweep.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "psvf/grasp/grasp_sim.hpp"

namespace {

using psvf::Method;
using psvf::grasp::GraspSimParams;
using psvf::grasp::GraspSimulator;

Eigen::Matrix4Xd identity_quats(int m) {
  Eigen::Matrix4Xd q = Eigen::Matrix4Xd::Zero(4, m);
  q.row(3).setOnes();
  return q;
}

GraspSimParams params() {
  GraspSimParams p;
  p.step_size = 0.001;
  p.rot_scale = 0.1;
  p.position_tolerance = 0.01;
  p.orientation_tolerance = 0.1;
  p.max_steps = 10000;
  return p;
}

TEST(GraspSim, StraightCommandTowardOneTargetTakesClosedFormSteps) {
  // one target 0.30 m along x, same orientation; the command points straight at it, so the
  // filter passes it unchanged and the palm moves step_size per step: ceil((0.30 − tol)/h) steps
  Eigen::Matrix3Xd pos(3, 1);
  pos << 0.30, 0.0, 0.0;
  const auto prm = params();
  for (Method m : {Method::kGreedy, Method::kCone}) {
    for (double c : {0.0, 0.5, 1.0}) {
      GraspSimulator sim(pos, identity_quats(1), prm, m, c);
      Eigen::MatrixXd cmd = Eigen::MatrixXd::Zero(6, 1000);
      cmd.row(0).setConstant(1.0);
      const auto r = sim.run(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), cmd);
      EXPECT_EQ(r.status, psvf::Status::kOk);
      EXPECT_EQ(r.steps, static_cast<int>(std::ceil((0.30 - prm.position_tolerance) / prm.step_size - 1e-9)));
      EXPECT_EQ(r.target, 0);
      EXPECT_NEAR(r.position.x(), 0.30 - prm.position_tolerance, prm.step_size);
    }
  }
}

TEST(GraspSim, OrthogonalCommandIsRemovedAtZeroCTauAndPassedAtOne) {
  Eigen::Matrix3Xd pos(3, 1);
  pos << 0.30, 0.0, 0.0;
  Eigen::MatrixXd cmd = Eigen::MatrixXd::Zero(6, 500);
  cmd.row(1).setConstant(0.5);  // sideways: orthogonal to the only fixture vector
  Eigen::MatrixXd traj(7, 501);
  GraspSimulator still(pos, identity_quats(1), params(), Method::kGreedy, 0.0);
  auto r = still.run(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), cmd, &traj);
  EXPECT_EQ(r.steps, -1);
  EXPECT_NEAR(r.position.norm(), 0.0, 1e-12);
  GraspSimulator free(pos, identity_quats(1), params(), Method::kGreedy, 1.0);
  r = free.run(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), cmd, &traj);
  EXPECT_EQ(r.steps, -1);
  EXPECT_NEAR(r.position.y(), 500 * 0.5 * params().step_size, 1e-12);
  EXPECT_NEAR(traj(1, 500), r.position.y(), 1e-15);
  EXPECT_NEAR(traj(1, 1), 0.5 * params().step_size, 1e-15);
}

TEST(GraspSim, RotationOnlyTargetConvergesWithinOrientationTolerance) {
  // target at the start position, rotated 0.5 rad about z: the command along the rotational
  // fixture vector turns the palm by step_size·|v_r|/rot_scale per step
  Eigen::Matrix3Xd pos = Eigen::Matrix3Xd::Zero(3, 1);
  Eigen::Matrix4Xd q(4, 1);
  q << 0.0, 0.0, std::sin(0.25), std::cos(0.25);
  auto prm = params();
  GraspSimulator sim(pos, q, prm, Method::kGreedy, 0.0);
  Eigen::MatrixXd cmd = Eigen::MatrixXd::Zero(6, 5000);
  cmd.row(5).setConstant(0.5);
  const auto r = sim.run(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), cmd);
  const double per_step = prm.step_size * 0.5 / prm.rot_scale;  // rad
  EXPECT_EQ(r.steps, static_cast<int>(std::ceil((0.5 - prm.orientation_tolerance) / per_step - 1e-9)));
  EXPECT_NEAR(Eigen::AngleAxisd(r.orientation).angle(), 0.5 - prm.orientation_tolerance, per_step);
}

TEST(GraspSim, ProximalHeuristicPicksFloorDOverThreeNearest) {
  // poses along x at 0.10, 0.11, ..., 0.59 m; from the origin d = 10 cm -> 3 picks ... d = 2 cm -> 1
  const int m = 50;
  Eigen::Matrix3Xd pos = Eigen::Matrix3Xd::Zero(3, m);
  for (int i = 0; i < m; ++i) pos(0, i) = 0.10 + 0.01 * ((i * 17) % m);  // shuffled order
  GraspSimulator sim(pos, identity_quats(m), params(), Method::kGreedy, 0.0);
  for (double x : {0.0, -0.21, 0.08, -0.49}) {
    const Eigen::Vector3d p(x, 0.0, 0.0);
    const double d_cm = (0.10 - x) * 100.0;
    const int expect = std::max(1, static_cast<int>(std::floor(d_cm / 3.0 + 1e-9)));
    const auto& idx = sim.proximal(p);
    ASSERT_EQ(static_cast<int>(idx.size()), expect) << "x=" << x;
    for (int j = 0; j < expect; ++j) EXPECT_NEAR(pos(0, idx[j]), 0.10 + 0.01 * j, 1e-12) << "x=" << x;
  }
}

TEST(GraspSim, SweepMatchesSingleRunsOnAnyNumberOfThreads) {
  Eigen::Matrix3Xd pos(3, 3);
  pos << 0.10, -0.05, 0.0, 0.0, 0.08, 0.12, 0.0, 0.0, 0.05;
  const int seeds = 3, steps = 3000;
  std::vector<double> cmd(static_cast<std::size_t>(seeds) * steps * 6);
  std::mt19937 gen(12345);
  std::uniform_real_distribution<double> uniform(-0.5, 0.5);
  for (auto& c : cmd) c = uniform(gen);
  const std::vector<double> cs{0.0, 0.3};
  const std::vector<Method> ms{Method::kGreedy, Method::kCone};
  auto prm = params();
  prm.position_tolerance = 0.02;
  prm.orientation_tolerance = 3.2;  // position only
  const auto one = psvf::grasp::run_sweep(pos, identity_quats(3), prm, Eigen::Vector3d::Zero(),
                                          Eigen::Quaterniond::Identity(), cmd.data(), seeds, steps, cs, ms, 1);
  const auto two = psvf::grasp::run_sweep(pos, identity_quats(3), prm, Eigen::Vector3d::Zero(),
                                          Eigen::Quaterniond::Identity(), cmd.data(), seeds, steps, cs, ms, 2);
  ASSERT_EQ(one.size(), ms.size() * cs.size() * seeds);
  int converged = 0;
  for (std::size_t j = 0; j < one.size(); ++j) {
    const std::size_t mi = j / (cs.size() * seeds), ci = (j / seeds) % cs.size(), si = j % seeds;
    GraspSimulator sim(pos, identity_quats(3), prm, ms[mi], cs[ci]);
    const Eigen::Map<const Eigen::MatrixXd> c(cmd.data() + si * 6 * steps, 6, steps);
    const auto r = sim.run(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), c);
    EXPECT_EQ(one[j].steps, r.steps) << j;
    EXPECT_EQ(two[j].steps, r.steps) << j;
    EXPECT_EQ(two[j].target, r.target) << j;
    converged += r.steps >= 0;
  }
  EXPECT_GT(converged, 0);
}

TEST(GraspSim, ValidationNamesTheArgument) {
  Eigen::Matrix3Xd pos = Eigen::Matrix3Xd::Zero(3, 2);
  auto prm = params();
  EXPECT_THROW(GraspSimulator(pos, identity_quats(3), prm, Method::kGreedy, 0.0), std::invalid_argument);
  EXPECT_THROW(GraspSimulator(Eigen::Matrix3Xd(3, 0), identity_quats(0), prm, Method::kGreedy, 0.0),
               std::invalid_argument);
  prm.step_size = -1.0;
  try {
    GraspSimulator sim(pos, identity_quats(2), prm, Method::kGreedy, 0.0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("step_size"), std::string::npos);
  }
  EXPECT_THROW(GraspSimulator(pos, identity_quats(2), params(), Method::kGreedy, 1.5), std::invalid_argument);
}

TEST(GraspSim, BadCommandsReturnAStatus) {
  Eigen::Matrix3Xd pos(3, 1);
  pos << 0.3, 0.0, 0.0;
  GraspSimulator sim(pos, identity_quats(1), params(), Method::kGreedy, 0.0);
  Eigen::MatrixXd cmd = Eigen::MatrixXd::Zero(5, 10);
  EXPECT_EQ(sim.run(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), cmd).status, psvf::Status::kBadShape);
  Eigen::MatrixXd nan_cmd = Eigen::MatrixXd::Zero(6, 10);
  nan_cmd(0, 3) = std::nan("");
  const auto r = sim.run(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), nan_cmd);
  EXPECT_EQ(r.status, psvf::Status::kNonFinite);
  EXPECT_EQ(r.steps, -1);
}

}  // namespace
