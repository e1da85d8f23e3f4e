// Twist -> joint velocity -> joint PID -> arm dynamics on the WAM model: tracking of palm twists, holding
// still under gravity, bounded behaviour at the singular q = 0, joint limits, bad input.
#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "psvf/robot/arm_sim.hpp"
#include "psvf/robot/cartesian_velocity_controller.hpp"
#include "psvf/robot/joint_pid.hpp"
#include "psvf/robot/twist_solver.hpp"
#include <kdl/chaindynparam.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>
#include "robot_test_util.hpp"

using namespace psvf;

namespace {

struct Loop {
  RobotModel model{robot_urdf_path("wam")};
  ArmSim sim{model, 0.001};
  CartesianVelocityController ctl{model, JointPidGains::from_model(model)};
  Kinematics kin{model};
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(7);
  psvf::Jacobian6 J = psvf::Jacobian6::Zero(6, 7);

  explicit Loop(const Eigen::VectorXd& q0) {
    sim.set_state(q0, Eigen::VectorXd::Zero(7));
    ctl.reset(q0);
  }
  /// One 500 Hz control tick: controller, then two 1 kHz dynamics steps.
  Status tick(const Eigen::Matrix<double, 6, 1>& twist) {
    const Status s = ctl.update(twist, sim.q(), sim.qd(), tau);
    sim.step(tau);
    sim.step(tau);
    return s;
  }
  Eigen::Matrix<double, 6, 1> palm_twist() {
    kin.jacobian(sim.q(), model.tip_index(), J);
    return J * sim.qd();
  }
  Eigen::Vector3d palm_position() {
    Eigen::Isometry3d T;
    kin.fk(sim.q(), model.tip_index(), T);
    return T.translation();
  }
};

}  // namespace

TEST(WamControl, ReachesCommandedPalmTwistWithin150msAndHoldsIt) {
  std::vector<Eigen::Matrix<double, 6, 1>> twists(4);
  twists[0] << 0.05, -0.04, 0.03, 0.1, -0.15, 0.2;   // mixed translation and rotation
  twists[1] << 0.1, 0.0, 0.0, 0.0, 0.0, 0.0;         // pure translation, m/s
  twists[2] << 0.0, 0.0, 0.0, 0.0, 0.0, 0.3;         // pure rotation, rad/s
  twists[3] << 0.0, 0.06, -0.05, 0.15, 0.0, 0.0;
  Eigen::VectorXd other(7);
  other << 0.5, -1.2, 0.3, 2.0, -0.5, 1.0, 0.2;  // a second non-singular pose, arm reaching back
  for (const Eigen::VectorXd& q0 : {test::wam_ready(), other}) {
    for (const auto& v : twists) {
      Loop loop(q0);
      double worst_after = 0.0, worst_steady = 0.0;
      for (int k = 1; k <= 500; ++k) {  // 1 s at 500 Hz
        ASSERT_EQ(loop.tick(v), Status::kOk);
        const double rel = (loop.palm_twist() - v).norm() / v.norm();
        if (k >= 75) worst_after = std::max(worst_after, rel);      // from 150 ms on
        if (k >= 150) worst_steady = std::max(worst_steady, rel);   // from 300 ms on: steady state
      }
      EXPECT_LT(worst_after, 0.05) << v.transpose() << " from " << q0.transpose();
      EXPECT_LT(worst_steady, 0.02) << v.transpose() << " from " << q0.transpose();
      EXPECT_DOUBLE_EQ(loop.ctl.solver().last_scale(), 1.0);  // not velocity-limited: a real tracking test
      EXPECT_DOUBLE_EQ(loop.ctl.solver().last_lambda(), 0.0);  // and undamped: a non-singular pose
    }
  }
}

TEST(WamControl, ZeroCommandWithGravityCompensationHoldsPose) {
  for (const Eigen::VectorXd& q0 : {test::wam_ready(), Eigen::VectorXd((Eigen::VectorXd(7) << 0.5, -1.2, 0.3, 2.0, -0.5, 1.0, 0.2).finished())}) {
    Loop loop(q0);
    const Eigen::Vector3d p0 = loop.palm_position();
    double drift = 0.0;
    for (int k = 0; k < 1000; ++k) {  // 2 s
      loop.tick(Eigen::Matrix<double, 6, 1>::Zero());
      drift = std::max(drift, (loop.palm_position() - p0).norm());
    }
    EXPECT_LT(drift, 1e-3);
  }
  // Without gravity compensation the same arm sags: the test above is not vacuous.
  RobotModel model(robot_urdf_path("wam"));
  ArmSim sim(model, 0.001);
  sim.set_state(test::wam_ready(), Eigen::VectorXd::Zero(7));
  JointPidOptions no_g;
  no_g.gravity_compensation = false;
  no_g.feedforward = false;
  JointPidGains soft = JointPidGains::from_model(model);
  soft.ki.setZero();
  JointPid pid(model, soft, no_g);
  Kinematics kin(model);
  Eigen::Isometry3d T0, T;
  kin.fk(sim.q(), model.tip_index(), T0);
  Eigen::VectorXd tau(7);
  for (int k = 0; k < 1000; ++k) {
    pid.update(Eigen::VectorXd::Zero(7), sim.q(), sim.qd(), tau);
    sim.step(tau);
    sim.step(tau);
  }
  kin.fk(sim.q(), model.tip_index(), T);
  EXPECT_GT((T.translation() - T0.translation()).norm(), 2e-3);
}

TEST(WamControl, BoundedAtAndAroundSingularZeroPose) {
  RobotModel model(robot_urdf_path("wam"));
  TwistSolver solver(model);
  std::mt19937 rng(3);
  std::normal_distribution<double> n01(0.0, 1.0);
  Eigen::VectorXd qd(7);
  for (int trial = 0; trial < 2000; ++trial) {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
    const double spread = trial < 100 ? 0.0 : std::pow(10.0, -4.0 + 3.0 * (trial % 100) / 100.0);
    for (int i = 0; i < 7; ++i) q(i) = std::clamp(spread * n01(rng), model.q_min()(i), model.q_max()(i));
    Eigen::Matrix<double, 6, 1> v;
    for (int i = 0; i < 6; ++i) v(i) = n01(rng);
    v *= std::pow(10.0, -2.0 + 3.0 * (trial % 7) / 6.0);  // 0.01 ... 10 (m/s, rad/s)
    ASSERT_EQ(solver.solve(v, q, qd), Status::kOk);
    ASSERT_TRUE(qd.allFinite());
    for (int i = 0; i < 7; ++i) ASSERT_LE(std::abs(qd(i)), model.qd_max()(i) * (1 + 1e-12));
    if (trial < 100) {
      EXPECT_GT(solver.last_lambda(), 0.0);  // damping active at the singularity
    }
  }
  // Direction kept when scaling down: 100× the twist gives a parallel joint velocity.
  Eigen::VectorXd q = Eigen::VectorXd::Constant(7, 0.01), qd_small(7), qd_big(7);
  Eigen::Matrix<double, 6, 1> v;
  v << 0.02, 0.01, -0.01, 0.05, 0.0, 0.02;
  solver.solve(v, q, qd_small);
  solver.solve(100.0 * v, q, qd_big);
  EXPECT_LT(solver.last_scale(), 1.0);
  EXPECT_GT(qd_small.normalized().dot(qd_big.normalized()), 1.0 - 1e-9);
  // Closed loop started at q = 0: velocities stay within limits and finite.
  Loop loop(Eigen::VectorXd::Zero(7));
  Eigen::Matrix<double, 6, 1> w;
  w << 0.2, 0.1, -0.1, 0.3, -0.2, 0.5;
  for (int k = 0; k < 500; ++k) {
    loop.tick(w);
    ASSERT_TRUE(loop.sim.qd().allFinite());
    ASSERT_TRUE(loop.ctl.qd_command().allFinite());
    for (int i = 0; i < 7; ++i) {
      ASSERT_LE(std::abs(loop.ctl.qd_command()(i)), model.qd_max()(i) * (1 + 1e-12));
      ASSERT_LE(std::abs(loop.sim.qd()(i)), 1.1 * model.qd_max()(i));
    }
  }
}

TEST(WamControl, HugeFiniteTwistsGiveFiniteVelocityLimitedJointVelocities) {
  // A finite twist is a valid command whatever its size: the solution must be the velocity-limited
  // one of its direction (the same as for a merely large twist), never inf or NaN.
  RobotModel model(robot_urdf_path("wam"));
  TwistSolver solver(model);
  Eigen::Matrix<double, 6, 1> u;
  u << 0.3, -0.5, 0.2, 0.7, 0.1, -0.4;
  Eigen::VectorXd qd_ref(7), qd(7);
  for (const Eigen::VectorXd& q : {test::wam_ready(), Eigen::VectorXd(Eigen::VectorXd::Zero(7))}) {
    ASSERT_EQ(solver.solve(1e3 * u, q, qd_ref), Status::kOk);
    ASSERT_LT(solver.last_scale(), 1.0);  // the reference is itself velocity-limited
    for (double s : {1e200, 1e308, std::numeric_limits<double>::max()}) {
      ASSERT_EQ(solver.solve(s * u, q, qd), Status::kOk);
      ASSERT_TRUE(qd.allFinite()) << s;
      for (int i = 0; i < 7; ++i) EXPECT_LE(std::abs(qd(i)), model.qd_max()(i) * (1 + 1e-12));
      EXPECT_LT((qd - qd_ref).norm(), 1e-9 * qd_ref.norm()) << s;
      EXPECT_GE(solver.last_scale(), 0.0);
      EXPECT_LT(solver.last_scale(), 1.0);
    }
  }
  // Through the whole controller: finite holding/tracking torques, status ok.
  Loop loop(test::wam_ready());
  for (int k = 0; k < 20; ++k) {
    ASSERT_EQ(loop.tick(1e308 * u), Status::kOk);
    ASSERT_TRUE(loop.tau.allFinite());
    ASSERT_TRUE(loop.ctl.qd_command().allFinite());
  }
}

TEST(WamControl, JointLimitsAreAvoidedAndHardStopsHold) {
  RobotModel model(robot_urdf_path("wam"));
  TwistSolver solver(model);
  Eigen::VectorXd q = test::wam_ready(), qd(7);
  q(3) = model.q_max()(3) - 0.02;  // elbow close to its upper limit
  // A twist whose unconstrained solution drives the elbow further up:
  Eigen::Matrix<double, 6, 1> v = Eigen::Matrix<double, 6, 1>::Zero();
  Kinematics kin(model);
  psvf::Jacobian6 J(6, 7);
  kin.jacobian(q, model.tip_index(), J);
  v = J.col(3) * 0.5;
  ASSERT_EQ(solver.solve(v, q, qd), Status::kOk);
  EXPECT_LT(solver.last_weights()(3), 0.1);
  EXPECT_LT(qd(3), 0.15 * 0.5);  // the unweighted solution would move it at 0.5 rad/s
  // At the limit the joint does not move further into it.
  q(3) = model.q_max()(3);
  solver.solve(v, q, qd);
  EXPECT_LE(qd(3), 0.0);
  // The simulation stops at the hard limit even when pushed with full torque.
  ArmSim sim(model, 0.001);
  q(3) = model.q_max()(3) - 0.01;
  sim.set_state(q, Eigen::VectorXd::Zero(7));
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(7);
  JointPid pid(model, JointPidGains::from_model(model));
  for (int k = 0; k < 500; ++k) {
    pid.gravity_torque(sim.q(), tau);
    tau(3) += model.tau_max()(3);
    sim.step(tau);
    ASSERT_LE(sim.q()(3), model.q_max()(3));
  }
  EXPECT_DOUBLE_EQ(sim.q()(3), model.q_max()(3));
}

TEST(WamControl, BadInputIsReportedAndNeverReachesTheMotors) {
  Loop loop(test::wam_ready());
  Eigen::Matrix<double, 6, 1> nan_twist = Eigen::Matrix<double, 6, 1>::Zero();
  nan_twist(4) = std::nan("");
  for (int k = 0; k < 50; ++k) loop.tick(Eigen::Matrix<double, 6, 1>::Zero());
  const Eigen::Vector3d p0 = loop.palm_position();
  for (int k = 0; k < 250; ++k) EXPECT_EQ(loop.tick(nan_twist), Status::kNonFinite);
  EXPECT_TRUE(loop.tau.allFinite());
  EXPECT_TRUE(loop.ctl.qd_command().isZero());
  EXPECT_LT((loop.palm_position() - p0).norm(), 1e-3);  // held the pose
  EXPECT_EQ(loop.ctl.rejected_count(), 250);

  Eigen::VectorXd tau(7), short_q = Eigen::VectorXd::Zero(6), tau6(6);
  EXPECT_EQ(loop.ctl.update(Eigen::Matrix<double, 6, 1>::Zero(), short_q, short_q, tau), Status::kBadShape);
  EXPECT_TRUE(tau.isZero());
  EXPECT_EQ(loop.ctl.update(Eigen::Matrix<double, 6, 1>::Zero(), loop.sim.q(), loop.sim.qd(), tau6),
            Status::kBadShape);
  Eigen::VectorXd bad_q = loop.sim.q();
  bad_q(0) = INFINITY;
  EXPECT_EQ(loop.ctl.update(Eigen::Matrix<double, 6, 1>::Zero(), bad_q, loop.sim.qd(), tau), Status::kNonFinite);
  EXPECT_TRUE(tau.isZero());
  EXPECT_EQ(loop.sim.step(Eigen::VectorXd::Zero(6)), Status::kBadShape);
  Eigen::VectorXd nan_tau = Eigen::VectorXd::Zero(7);
  nan_tau(1) = std::nan("");
  const Eigen::VectorXd q_before = loop.sim.q();
  EXPECT_EQ(loop.sim.step(nan_tau), Status::kNonFinite);
  EXPECT_EQ(loop.sim.q(), q_before);

  RobotModel model(robot_urdf_path("wam"));
  EXPECT_THROW(TwistSolver(model, "no_such_frame"), std::invalid_argument);
  EXPECT_THROW(ArmSim(model, -1.0), std::invalid_argument);
  JointPidGains g = JointPidGains::from_model(model);
  g.kp.resize(6);
  EXPECT_THROW(JointPid(model, g), std::invalid_argument);
}

TEST(ArmSim, FreeFallConservesEnergyWithoutDampingOrFriction) {
  // Independent check of the dynamics: with B = F_c = 0 the arm released from rest swings with
  // kinetic + potential energy conserved up to the integrator's O(dt) error.
  RobotModel model(robot_urdf_path("wam"));
  ArmSimOptions o;
  o.damping = Eigen::VectorXd::Zero(7);
  o.friction = Eigen::VectorXd::Zero(7);
  o.armature = Eigen::VectorXd::Zero(7);
  o.hard_stops = false;
  ArmSim sim(model, 0.0002, o);
  Eigen::VectorXd q0(7);
  q0 << 0.2, 1.2, 0.1, 0.8, 0.1, 0.5, 0.0;
  sim.set_state(q0, Eigen::VectorXd::Zero(7));
  // Potential energy from the KDL chain's inertias: sum m_i g z_com,i via forward kinematics of links.
  auto energy = [&](const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
    KDL::ChainDynParam dyn(model.chain(), KDL::Vector(0, 0, -9.81));
    KDL::JntArray kq(7);
    kq.data = q;
    KDL::JntSpaceInertiaMatrix M(7);
    dyn.JntToMass(kq, M);
    double pe = 0.0;
    Kinematics kin(model);
    for (int s = 0; s < model.n_segments(); ++s) {
      Eigen::Isometry3d T;
      kin.fk(q, s + 1, T);
      const KDL::RigidBodyInertia& I = model.chain().getSegment(s).getInertia();
      const Eigen::Vector3d c(I.getCOG().x(), I.getCOG().y(), I.getCOG().z());
      pe += I.getMass() * 9.81 * (T * c).z();
    }
    return 0.5 * qd.dot(M.data * qd) + pe;
  };
  const double e0 = energy(sim.q(), sim.qd());
  Eigen::VectorXd zero = Eigen::VectorXd::Zero(7);
  for (int k = 0; k < 2500; ++k) sim.step(zero);  // 0.5 s
  EXPECT_GT(sim.qd().norm(), 1.0);  // it really moved
  EXPECT_NEAR(energy(sim.q(), sim.qd()), e0, 0.02 * std::abs(e0) + 0.05);
}

TEST(JointPidGains, DefaultWamGainsKeepThe500HzLoopStableOverTheWorkspace) {
  // Discrete-time margin of the derivative loop: the largest eigenvalue of dt·M(q)⁻¹·K_d (M with the
  // armature) stays well below the explicit-update bound of 2 at random configurations.
  RobotModel model(robot_urdf_path("wam"));
  const JointPidGains g = JointPidGains::from_model(model);
  KDL::ChainDynParam dyn(model.chain(), KDL::Vector(0, 0, -9.81));
  KDL::JntArray q(7);
  KDL::JntSpaceInertiaMatrix M(7);
  std::mt19937 rng(21);
  double worst = 0.0;
  for (int s = 0; s < 300; ++s) {
    q.data = test::random_q(model, rng);
    dyn.JntToMass(q, M);
    Eigen::MatrixXd Ma = M.data;
    Ma.diagonal() += model.armature();
    // eigenvalues of M⁻¹ K_d = those of the symmetric K_d^½ M⁻¹ K_d^½
    const Eigen::VectorXd s_kd = g.kd.cwiseSqrt();
    const Eigen::MatrixXd S = s_kd.asDiagonal() * Ma.inverse() * s_kd.asDiagonal();
    worst = std::max(worst, 0.002 * Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(S).eigenvalues().maxCoeff());
  }
  EXPECT_LT(worst, 1.0);  // 0.745 at these 300 configurations
  EXPECT_GT(worst, 0.1);  // and the gains are not trivially small
}
