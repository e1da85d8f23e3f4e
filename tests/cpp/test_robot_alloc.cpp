// The per-tick robot calls do not allocate after set-up: global operator new is replaced in this test
// binary and counts allocations while a guard is active. Eigen allocates with malloc, not operator new,
// so malloc and its relatives are interposed as well (glibc: forwarded to __libc_malloc & co.).
#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include <gtest/gtest.h>

#include "psvf/robot/arm_sim.hpp"
#include "psvf/robot/cartesian_velocity_controller.hpp"
#include "psvf/robot/target_positioner.hpp"
#include "robot_test_util.hpp"

#include "alloc_counter.hpp"

namespace {
using Count = AllocationCounter;
}  // namespace

using namespace psvf;

std::vector<double>* volatile g_sink = nullptr;
void* volatile g_raw = nullptr;

TEST(RobotNoAlloc, CounterSeesNewAndMalloc) {
  long after_new = 0, after_eigen = 0;
  {
    Count c;
    g_sink = new std::vector<double>(16);  // operator new twice (the vector and its buffer)
    delete g_sink;
    after_new = c.count();
    Eigen::VectorXd v(32);  // Eigen's aligned_malloc -> malloc
    g_raw = v.data();
    after_eigen = c.count();
  }
  EXPECT_EQ(after_new, 2);
  EXPECT_EQ(after_eigen, 3);
}

TEST(RobotNoAlloc, WamControlTickDoesNotAllocate) {
  RobotModel model(robot_urdf_path("wam"));
  Kinematics kin(model);
  TwistSolver solver(model);
  JointPid pid(model, JointPidGains::from_model(model));
  ArmSim sim(model, 0.001);
  CartesianVelocityController ctl(model, JointPidGains::from_model(model));
  Eigen::VectorXd q = test::wam_ready(), qd = Eigen::VectorXd::Zero(7), tau(7), qd_cmd(7);
  sim.set_state(q, qd);
  ctl.reset(q);
  Eigen::Matrix<double, 6, 1> v;
  v << 0.05, -0.04, 0.03, 0.1, -0.15, 0.2;
  Eigen::Isometry3d T;
  psvf::Jacobian6 J(6, 7);
  // near a joint limit too, so the re-weighting passes run
  Eigen::VectorXd q_lim = q;
  q_lim(3) = model.q_max()(3) - 0.01;
  Eigen::Matrix<double, 6, 1> nan_v = v;
  nan_v(0) = std::nan("");
  const Eigen::Matrix<double, 6, 1> v100 = 100.0 * v;  // arguments built outside the counted scope
  const Eigen::VectorXd q_zero = Eigen::VectorXd::Zero(7);
  {
    Count c;
    for (int k = 0; k < 200; ++k) {
      kin.fk(sim.q(), model.tip_index(), T);
      kin.jacobian(sim.q(), model.tip_index(), J);
      solver.solve(v, sim.q(), qd_cmd);
      solver.solve(v100, q_lim, qd_cmd);
      solver.solve(v, q_zero, qd_cmd);
      pid.update(qd_cmd, sim.q(), sim.qd(), tau);
      pid.gravity_torque(sim.q(), tau);
      ctl.update(k % 50 == 49 ? nan_v : v, sim.q(), sim.qd(), tau);
      sim.step(tau);
      sim.step(tau);
    }
    EXPECT_EQ(c.count(), 0);
  }
}

TEST(RobotNoAlloc, ShortChainAndDensoTicksDoNotAllocate) {
  RobotModel arm(robot_urdf_path("wam"), "forearm_link");  // 4 joints: the n < 6 branch of the solver
  TwistSolver solver(arm);
  Eigen::VectorXd q = Eigen::VectorXd::Constant(4, 0.3), qd(4);
  Eigen::Matrix<double, 6, 1> v;
  v << 0.1, 0.0, 0.05, 0.0, 0.0, 0.1;
  RobotModel denso(robot_urdf_path("denso"));
  Eigen::VectorXd q0(6);
  q0 << 0.0, 0.3, 1.2, 0.0, -0.5, 0.0;
  TargetPositioner pos(denso, q0, 0.002);
  Eigen::VectorXd goal = q0;
  goal(0) += 0.5;
  pos.move_to_joints(goal);  // set-up: may allocate
  {
    Count c;
    for (int k = 0; k < 300; ++k) {
      solver.solve(v, q, qd);
      pos.step();
    }
    EXPECT_EQ(c.count(), 0);
  }
}

TEST(RobotNoAlloc, ScheduledGainsLimitsAndBrakeDoNotAllocate) {
  // The distributed controller's configuration: gains rescheduled from M(q) every tick, extra joint
  // limits, and the brake.
  RobotModel model(robot_urdf_path("wam"));
  JointPidOptions po;
  po.scheduled_bandwidth_hz = 4.0;
  CartesianLimitOptions lim;
  lim.enabled = true;
  lim.velocity_fraction = 0.8;
  TwistSolverOptions so;
  so.velocity_fraction = 0.8;
  CartesianVelocityController ctl(model, JointPidGains::from_model(model, 4.0), "", so, po, lim);
  ArmSim sim(model, 0.001);
  Eigen::VectorXd q = test::wam_ready(), qd = Eigen::VectorXd::Zero(7), tau(7);
  sim.set_state(q, qd);
  Eigen::Matrix<double, 6, 1> v;
  v << 0.05, -0.04, 0.03, 0.1, -0.15, 0.2;
  Eigen::VectorXd q_lim = q;
  q_lim(3) = model.q_max()(3) - 0.01;  // in the joint margin
  const Eigen::Matrix<double, 6, 1> v100 = 100.0 * v;
  {
    Count c;
    for (int k = 0; k < 200; ++k) {
      if (k % 40 < 30) {
        ctl.update(v, sim.q(), sim.qd(), tau);
      } else {
        ctl.brake(sim.q(), sim.qd(), 0.006, tau);
      }
      ctl.update(v100, q_lim, sim.qd(), tau);
      ctl.hold(sim.q());
      sim.step(tau);
      sim.step(tau);
    }
    EXPECT_EQ(c.count(), 0);
  }
}
