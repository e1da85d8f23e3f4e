// WAM control tick: twist -> joint velocity (TwistSolver) -> joint PID (JointPid, with gravity and
// inverse-dynamics feedforward) -> arm dynamics (ArmSim), and its parts. DESIGN.md target: <= 20 us.
#include <benchmark/benchmark.h>

#include "psvf/robot/arm_sim.hpp"
#include "psvf/robot/cartesian_velocity_controller.hpp"
#include "psvf/robot/robot_model.hpp"
#include "psvf/robot/target_positioner.hpp"

namespace {

struct Wam {
  psvf::RobotModel model{psvf::robot_urdf_path("wam")};
  psvf::ArmSim sim{model, 0.001};
  psvf::CartesianVelocityController ctl{model, psvf::JointPidGains::from_model(model)};
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(7);
  Eigen::Matrix<double, 6, 1> twist;
  Eigen::VectorXd q0 = (Eigen::VectorXd(7) << 0.0, 0.6, 0.0, 1.6, 0.0, 0.9, 0.0).finished();
  Wam() {
    twist << 0.02, -0.015, 0.01, 0.05, -0.05, 0.08;
    reset();
  }
  void reset() {
    sim.set_state(q0, Eigen::VectorXd::Zero(7));
    ctl.reset(q0);
  }
};

Wam& wam() {
  static Wam w;
  return w;
}

// One control tick with one dynamics step (the DESIGN.md definition).
void BM_WamControlTick(benchmark::State& state) {
  Wam& w = wam();
  w.reset();
  long k = 0;
  for (auto _ : state) {
    w.ctl.update(w.twist, w.sim.q(), w.sim.qd(), w.tau);
    w.sim.step(w.tau);
    if (++k % 2000 == 0) w.reset();  // stay in the workspace
  }
  benchmark::DoNotOptimize(w.tau.data());
}
BENCHMARK(BM_WamControlTick);

// The same tick in psvf-wam-control's configuration: gains rescheduled from M(q) every tick (4 Hz),
// extra joint limits on (docs/runtime.md).
void BM_WamControlTickScheduled(benchmark::State& state) {
  Wam& w = wam();
  w.reset();
  psvf::JointPidOptions po;
  po.scheduled_bandwidth_hz = 4.0;
  psvf::TwistSolverOptions so;
  so.velocity_fraction = 0.8;
  psvf::CartesianLimitOptions lim;
  lim.enabled = true;
  lim.velocity_fraction = 0.8;
  psvf::CartesianVelocityController ctl(w.model, psvf::JointPidGains::from_model(w.model, 4.0), "", so, po, lim);
  ctl.reset(w.q0);
  long k = 0;
  for (auto _ : state) {
    ctl.update(w.twist, w.sim.q(), w.sim.qd(), w.tau);
    w.sim.step(w.tau);
    if (++k % 2000 == 0) {
      w.reset();
      ctl.reset(w.q0);
    }
  }
  benchmark::DoNotOptimize(w.tau.data());
}
BENCHMARK(BM_WamControlTickScheduled);

// One 500 Hz control tick with the dynamics at 1 kHz (two steps), as the in-process experiment runs it.
void BM_WamControlTick500HzSim1kHz(benchmark::State& state) {
  Wam& w = wam();
  w.reset();
  long k = 0;
  for (auto _ : state) {
    w.ctl.update(w.twist, w.sim.q(), w.sim.qd(), w.tau);
    w.sim.step(w.tau);
    w.sim.step(w.tau);
    if (++k % 1000 == 0) w.reset();
  }
  benchmark::DoNotOptimize(w.tau.data());
}
BENCHMARK(BM_WamControlTick500HzSim1kHz);

void BM_WamTwistSolve(benchmark::State& state) {
  Wam& w = wam();
  psvf::TwistSolver solver(w.model);
  Eigen::VectorXd qd(7);
  for (auto _ : state) {
    solver.solve(w.twist, w.q0, qd);
    benchmark::DoNotOptimize(qd.data());
  }
}
BENCHMARK(BM_WamTwistSolve);

void BM_WamPid(benchmark::State& state) {
  Wam& w = wam();
  psvf::JointPid pid(w.model, psvf::JointPidGains::from_model(w.model));
  Eigen::VectorXd qd_cmd = Eigen::VectorXd::Constant(7, 0.01), qd = Eigen::VectorXd::Zero(7), tau(7);
  for (auto _ : state) {
    pid.update(qd_cmd, w.q0, qd, tau);
    benchmark::DoNotOptimize(tau.data());
  }
}
BENCHMARK(BM_WamPid);

void BM_WamDynamicsStep(benchmark::State& state) {
  Wam& w = wam();
  psvf::ArmSim sim(w.model, 0.001);
  psvf::JointPid pid(w.model, psvf::JointPidGains::from_model(w.model));
  Eigen::VectorXd g(7);
  pid.gravity_torque(w.q0, g);
  sim.set_state(w.q0, Eigen::VectorXd::Zero(7));
  for (auto _ : state) {
    sim.step(g);
    benchmark::DoNotOptimize(sim.q().data());
  }
}
BENCHMARK(BM_WamDynamicsStep);

void BM_WamFkJacobian(benchmark::State& state) {
  Wam& w = wam();
  psvf::Kinematics kin(w.model);
  Eigen::Isometry3d T;
  psvf::Jacobian6 J(6, 7);
  for (auto _ : state) {
    kin.fk(w.q0, w.model.tip_index(), T);
    kin.jacobian(w.q0, w.model.tip_index(), J);
    benchmark::DoNotOptimize(J.data());
  }
}
BENCHMARK(BM_WamFkJacobian);

void BM_DensoPositionerStep(benchmark::State& state) {
  psvf::RobotModel denso(psvf::robot_urdf_path("denso"));
  Eigen::VectorXd q0(6);
  q0 << 0.0, 0.3, 1.2, 0.0, -0.5, 0.0;
  psvf::TargetPositioner pos(denso, q0, 0.002);
  Eigen::VectorXd goal = q0;
  goal(0) += 1.0;
  for (auto _ : state) {
    if (pos.done()) {
      state.PauseTiming();
      pos.set_q(q0);
      pos.move_to_joints(goal);
      state.ResumeTiming();
    }
    pos.step();
    benchmark::DoNotOptimize(pos.pose().data());
  }
}
BENCHMARK(BM_DensoPositionerStep);

}  // namespace

BENCHMARK_MAIN();
