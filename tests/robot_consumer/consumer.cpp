// Links psvf::robot from an installed psvf: loads the installed WAM URDF and runs a few control ticks.
// With --expect-robots DIR, also checks that psvf::robot_urdf_path finds the WAM in DIR on its own
// (a shared-library install finds share/psvf/robots relative to its lib/, wherever the prefix is).
#include <cstdio>
#include <cstring>
#include <exception>

#include <psvf/robot/arm_sim.hpp>
#include <psvf/robot/cartesian_velocity_controller.hpp>

int main(int argc, char** argv) {
  if (argc == 3 && !std::strcmp(argv[1], "--expect-robots")) {
    try {
      const std::string found = psvf::robot_urdf_path("wam"), expected = std::string(argv[2]) + "/wam7.urdf";
      if (found != expected) {
        std::printf("robot_urdf_path(\"wam\") = %s, expected %s\n", found.c_str(), expected.c_str());
        return 5;
      }
    } catch (const std::exception& e) {
      std::printf("robot_urdf_path(\"wam\") failed: %s\n", e.what());
      return 6;
    }
  }
  psvf::RobotModel wam(std::string(PSVF_INSTALLED_ROBOTS) + "/wam7.urdf");
  psvf::ArmSim sim(wam, 0.001);
  psvf::CartesianVelocityController ctl(wam, psvf::JointPidGains::from_model(wam));
  Eigen::VectorXd q(7), tau(7);
  q << 0.0, 0.6, 0.0, 1.6, 0.0, 0.9, 0.0;
  sim.set_state(q, Eigen::VectorXd::Zero(7));
  ctl.reset(q);
  Eigen::Matrix<double, 6, 1> twist;
  twist << 0.05, 0.0, 0.0, 0.0, 0.0, 0.1;
  for (int k = 0; k < 100; ++k) {
    if (ctl.update(twist, sim.q(), sim.qd(), tau) != psvf::Status::kOk) return 1;
    sim.step(tau);
    sim.step(tau);
  }
  if (!sim.q().allFinite() || (sim.q() - q).norm() < 1e-3) return 2;
  std::printf("psvf robot consumer ok\n");
  return 0;
}
