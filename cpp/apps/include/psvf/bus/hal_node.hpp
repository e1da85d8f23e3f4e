#pragma once
/// \file hal_node.hpp
/// HalNode — devices ↔ bus: joint state out, joint torque in, gamepad out, DENSO.
#include <Eigen/Dense>

#include <memory>
#include <string>

#include "psvf/bus/bus.hpp"
#include "psvf/bus/estop_auth.hpp"
#include "psvf/bus/loop_stats.hpp"
#include "psvf/bus/validate.hpp"
#include "psvf/hal/arm.hpp"
#include "psvf/hal/input_device.hpp"
#include "psvf/hal/target_positioner.hpp"

namespace psvf::bus {

struct HalOptions {
  double period = 0.002;             ///< arm control period, s (the WAM's 500 Hz)
  double command_timeout = 0.02;     ///< no valid joint command for this long → device hold, s
  int positioner_decimation = 10;    ///< publish the target pose every N periods
  std::string stats_file;            ///< JSON loop statistics written at exit ("" = none)
  std::string process = "psvf-hal";  ///< status name
  std::vector<uint8_t> estop_key;    ///< operator's key for e-stop resets (empty: resets refused)
};

/// Runs the devices in real time and connects them to the bus. Joint state is published at
/// the start of each period; the command answering it is applied as soon as it arrives (the
/// simulated arm then advances one period under it). Without an answer by the next period the
/// latest command is kept for up to command_timeout, then the device holds by itself.
/// Latency recorded: state publish → matching command received (the control round trip).
class HalNode {
 public:
  /// Any device may be null (not run). Subscribes WAM_COMMAND, DENSO_COMMAND, PSVF_ESTOP.
  HalNode(Bus& bus, std::unique_ptr<hal::ArmDevice> arm, std::unique_ptr<hal::TargetPositioner> positioner,
          std::unique_ptr<hal::InputDevice> input, HalOptions options);
  /// Runs until SIGINT/SIGTERM, request_stop() or `max_seconds` > 0 elapsed.
  void run(double max_seconds = 0.0);
  /// Makes run() return (thread-safe).
  void request_stop() noexcept { stop_ = true; }
  /// One period (exposed for tests).
  void tick();
  const LoopStats& stats() const noexcept { return stats_; }
  bool estop_latched() const noexcept { return estop_; }

 private:
  Bus& bus_;
  std::unique_ptr<hal::ArmDevice> arm_;
  std::unique_ptr<hal::TargetPositioner> positioner_;
  std::unique_ptr<hal::InputDevice> input_;
  HalOptions opt_;
  StatusPublisher status_;
  EstopAuthority estop_auth_;
  RateMeter rate_;
  LoopStats stats_;
  hal::JointState arm_state_, pos_state_;
  Eigen::VectorXd tau_;
  int64_t tau_recv_ns_ = -1;
  int64_t seq_ = 0;
  int64_t state_pub_ns_ = 0;  // monotonic publish time of state seq_
  int64_t last_tick_ns_ = 0;
  bool estop_ = false;
  bool holding_ = false;
  bool advanced_ = false;     // the arm already advanced through this period
  hal::InputSample sample_;
  bool have_sample_ = false;
  int64_t input_pub_ns_ = 0;
  int64_t input_seq_ = 0;
  psvf_lcm::joint_state_t state_msg_;
  std::vector<std::string> faults_;
  std::atomic<bool> stop_{false};
};

}  // namespace psvf::bus
