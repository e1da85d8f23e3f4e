// A HAL process with a lab's own arm backend: registers DampedArm with the HAL's factory under
// "lab-damped-arm", builds it by name as psvf-hal does, and runs it on the bus (joint state out on
// WAM_STATE, joint torque in on WAM_COMMAND) for --duration seconds. It listens to its own state
// messages and exits 0 only if they arrived with the backend's joint count.
//   custom_arm_backend [--lcm-url URL] [--duration S] [--joints N]
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <string>

#include <psvf/bus/hal_node.hpp>
#include <psvf/hal/factory.hpp>

#include "damped_arm.hpp"

int main(int argc, char** argv) {
  std::string url;
  double duration = 1.0;
  int joints = 7;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--lcm-url")) url = argv[i + 1];
    else if (!std::strcmp(argv[i], "--duration")) duration = std::stod(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--joints")) joints = std::stoi(argv[i + 1]);
    else {
      std::fprintf(stderr, "custom_arm_backend: error: unknown option %s\n", argv[i]);
      return 2;
    }
  }
  try {
    psvf::hal::register_arm_backend("lab-damped-arm", [joints](const psvf::hal::ArmOptions&) {
      return std::make_unique<lab::DampedArm>(joints, 0.5, 2.0);
    });
    psvf::hal::ArmOptions options;
    options.backend = "lab-damped-arm";
    auto arm = psvf::hal::make_arm(options);

    psvf::bus::Bus bus(url);
    long states = 0, wrong_size = 0;
    bus.subscribe<psvf_lcm::joint_state_t>(psvf::bus::channels::kWamState,
                                           [&](const psvf_lcm::joint_state_t& m, int64_t) {
                                             ++(m.num_joints == joints ? states : wrong_size);
                                             return psvf::bus::Reject::kNone;
                                           });
    psvf::bus::HalOptions hal_options;
    hal_options.process = "lab-hal";
    psvf::bus::HalNode node(bus, std::move(arm), nullptr, nullptr, hal_options);
    node.run(duration);
    bus.handle_pending();
    std::printf("custom arm backend: %ld joint states of %d joints (%ld of another size)\n", states, joints,
                wrong_size);
    if (states == 0 || wrong_size != 0) return 1;
    std::printf("psvf custom arm backend ok\n");
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "custom_arm_backend: error: %s\n", e.what());
    return 2;
  }
}
