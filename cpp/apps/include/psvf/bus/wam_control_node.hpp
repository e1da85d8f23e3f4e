#pragma once
/// \file wam_control_node.hpp
/// WamControlNode — twist → joint velocity → PID at the arm's rate, with the safety rules.
#include <Eigen/Dense>

#include <memory>
#include <string>

#include "psvf/bus/bus.hpp"
#include "psvf/bus/estop_auth.hpp"
#include "psvf/bus/loop_stats.hpp"
#include "psvf/bus/validate.hpp"
#include "psvf/robot/cartesian_velocity_controller.hpp"
#include "psvf/robot/joint_pid.hpp"
#include "psvf/robot/robot_model.hpp"
#include "psvf/robot/twist_solver.hpp"

namespace psvf::bus {

struct WamControlOptions {
  std::string robot = "wam";           ///< URDF name or path
  std::string frame = "palm";          ///< controlled frame
  double period = 0.002;               ///< control period, s
  double twist_timeout = 0.1;          ///< no valid twist for this long → zero velocity and hold, s (≤ 0.1)
  /// Twists whose utime (sender's clock) is more than this older or newer than the receiver's
  /// clock are dropped as stale (replayed, delayed or corrupt), and a fresh twist's watchdog
  /// window starts at its utime, not at its arrival, s. 0 = not checked (hosts without
  /// synchronised clocks; the watchdog then runs on the arrival time only).
  double max_twist_age = 0.1;
  TwistLimits twist_limits;            ///< twists asking for more are dropped
  Eigen::Vector3d workspace_min = Eigen::Vector3d(-0.2, -0.8, -0.1);  ///< palm box, world frame, m
  Eigen::Vector3d workspace_max = Eigen::Vector3d(1.0, 0.8, 1.2);
  double joint_margin = 0.05;          ///< joints stop this far (rad) from their position limits
  double velocity_fraction = 0.8;      ///< fraction of qd_max the controller may command
  double brake_time_constant = 0.006;  ///< stopping: joint velocities decay with this time constant, s
  double pid_bandwidth_hz = 4.0;       ///< per-joint bandwidth of the scheduled PID gains, Hz
  std::string stats_file;              ///< JSON loop statistics written at exit
  std::string process = "psvf-wam-control";
  std::vector<uint8_t> estop_key;      ///< operator's key for e-stop resets (empty: resets refused)
};

/// A thin wrapper around psvf::CartesianVelocityController (the class the in-process pipeline
/// runs), one command per received joint state. The controller is built with (see controller_config()):
/// JointPidGains::from_model(pid_bandwidth_hz), JointPidOptions{dt = period,
/// scheduled_bandwidth_hz = pid_bandwidth_hz} (gains rescheduled every tick from the diagonal of
/// M(q) plus armature), TwistSolverOptions{velocity_fraction} and CartesianLimitOptions{enabled,
/// joint_margin, velocity_fraction}. Stopping (twist timeout, e-stop) uses its brake() —
/// τ = g(q) − M(q) q̇ / T — then hold() where the arm came to rest.
/// Enforces, not trusting any sender: the twist watchdog, field validation, joint
/// position/velocity/torque limits, the workspace box and the latched e-stop.
/// Latency recorded: state received → command published.
class WamControlNode {
 public:
  /// The controller configuration the node uses for `options`.
  struct ControllerConfig {
    JointPidGains gains;
    TwistSolverOptions solver;
    JointPidOptions pid;
    CartesianLimitOptions limits;
  };
  static ControllerConfig controller_config(const RobotModel& model, const WamControlOptions& options);
  WamControlNode(Bus& bus, WamControlOptions options);
  /// Handles messages until SIGINT/SIGTERM, request_stop() or `max_seconds` > 0 elapsed.
  void run(double max_seconds = 0.0);
  /// Makes run() return (thread-safe).
  void request_stop() noexcept { stop_ = true; }
  int8_t mode() const noexcept { return mode_; }
  bool estop_latched() const noexcept { return estop_; }
  const LoopStats& stats() const noexcept { return stats_; }
  const RobotModel& model() const noexcept { return *model_; }
  /// The controller (its state after the last tick).
  const CartesianVelocityController& controller() const noexcept { return *ctrl_; }

 private:
  Reject on_state(const psvf_lcm::joint_state_t& m, int64_t recv_utime);
  Reject on_twist(const psvf_lcm::twist_cmd_t& m, int64_t recv_utime);
  Reject on_estop(const psvf_lcm::estop_t& m, int64_t recv_utime);
  Bus& bus_;
  WamControlOptions opt_;
  std::unique_ptr<RobotModel> model_;
  std::unique_ptr<Kinematics> kin_;
  std::unique_ptr<CartesianVelocityController> ctrl_;
  StatusPublisher status_;
  EstopAuthority estop_auth_;
  RateMeter rate_;
  LoopStats stats_;
  int palm_index_ = 0;
  int n_ = 0;
  Eigen::VectorXd q_, qd_, tau_;
  Eigen::VectorXd twist_;
  Eigen::Matrix<double, 6, 1> twist_v_ = Eigen::Matrix<double, 6, 1>::Zero();
  int64_t twist_seq_ = -1;
  int64_t twist_utime_ = 0;
  int64_t twist_recv_ns_ = -1;
  int64_t last_used_twist_seq_ = -1;
  int64_t reset_ns_ = 0;
  bool estop_ = false;
  bool braking_ = false;
  int8_t mode_ = 0;
  int64_t seq_ = 0;
  int64_t last_state_ns_ = 0;
  bool hal_locked_ = false;    // locked on to the HAL instance hal_instance_
  int64_t hal_instance_ = 0;
  static constexpr double kStateTimeout = 0.1;  // s without a state: "no joint state"; the lock may move
  psvf_lcm::joint_command_t cmd_;
  psvf_lcm::pose_t palm_;
  std::vector<std::string> faults_;
  std::atomic<bool> stop_{false};
};

}  // namespace psvf::bus
