#pragma once
/// \file nodes.hpp
/// The three processes of the distributed runtime as classes (the binaries are thin mains):
///   HalNode         — devices ↔ bus: joint state out, joint torque in, gamepad out, DENSO.
///   WamControlNode  — twist → joint velocity → PID at the arm's rate, with the safety rules.
///   FixtureNode     — each input tick: gamepad → φ, palm pose + target set → δ*, v → bus.
#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <memory>
#include <string>
#include <vector>

#include "psvf/bus/bus.hpp"
#include "psvf/bus/validate.hpp"
#include "psvf/cartesian_velocity_controller.hpp"
#include "psvf/hal/arm.hpp"
#include "psvf/hal/corner_mapping.hpp"
#include "psvf/hal/input_device.hpp"
#include "psvf/hal/target_positioner.hpp"
#include "psvf/joint_pid.hpp"
#include "psvf/positive_span_fixture.hpp"
#include "psvf/robot_model.hpp"
#include "psvf/twist_solver.hpp"

namespace psvf::bus {

/// Loop timing statistics of a node (µs), written as JSON by write_stats().
struct LoopStats {
  SampleStats period_us{200000};          ///< interval between control ticks
  SampleStats jitter_us{200000};          ///< |interval − nominal period|
  SampleStats latency_us{200000};         ///< node-specific latency (see each node)
  SampleStats twist_latency_us{200000};   ///< twist publish → first joint command using it
  /// Writes {"period_us": {...}, ...} with p50/p99/max/mean/count to `path`.
  void write_json(const std::string& path, const Counters& counters, double nominal_period_us) const;
};

// ------------------------------------------------------------------ HAL

struct HalOptions {
  double period = 0.002;             ///< arm control period, s (the WAM's 500 Hz)
  double command_timeout = 0.02;     ///< no valid joint command for this long → device hold, s
  int positioner_decimation = 10;    ///< publish the target pose every N periods
  std::string stats_file;            ///< JSON loop statistics written at exit ("" = none)
  std::string process = "psvf-hal";  ///< status name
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

// ------------------------------------------------------------------ WAM control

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
  psvf_lcm::joint_command_t cmd_;
  psvf_lcm::pose_t palm_;
  std::vector<std::string> faults_;
  std::atomic<bool> stop_{false};
};

// ------------------------------------------------------------------ fixture

struct FixtureOptions {
  double period = 0.03;                ///< input tick, s (paper: 30 ms)
  Eigen::VectorXd c_tau = Eigen::VectorXd::Constant(6, 0.2);  ///< default c_τ until a trial sets it
  Method method = Method::kGreedy;     ///< default method until a target set sets it
  int capacity = 128;                  ///< largest m (points + orientations)
  double input_timeout = 0.1;          ///< older gamepad samples read as zero input, s
  double pose_timeout = 0.1;           ///< older palm poses: no twist is published, s
  bool coordinated = false;            ///< δ* from 6-D poses (points[i], orientations[i]) instead of [δ_t* δ_r*]
  double rot_scale = 1.0;              ///< coordinated: weight of the rotational part
  std::string process = "psvf-fixture";
};

/// The Positive-Span Virtual Fixture as a process: every `period` it maps the latest gamepad
/// sample to φ (CornerMapping), builds δ* from the latest palm pose and the trial's target set
/// (toward_points / toward_orientations, or toward_poses), filters, and publishes the twist
/// and the fixture vectors used.
class FixtureNode {
 public:
  FixtureNode(Bus& bus, hal::CornerMapping mapping, FixtureOptions options);
  void run(double max_seconds = 0.0);
  /// Makes run() return (thread-safe).
  void request_stop() noexcept { stop_ = true; }
  /// One input tick (exposed for tests). Returns false when no twist was published.
  bool tick();

 private:
  Reject on_gamepad(const psvf_lcm::gamepad_t& m, int64_t recv_utime);
  Reject on_palm(const psvf_lcm::pose_t& m, int64_t recv_utime);
  Reject on_target_set(const psvf_lcm::target_set_t& m, int64_t recv_utime);
  Reject on_trial(const psvf_lcm::trial_event_t& m, int64_t recv_utime);
  Bus& bus_;
  hal::CornerMapping mapping_;
  FixtureOptions opt_;
  PositiveSpanFixture greedy_;
  PositiveSpanFixture cone_;
  PositiveSpanFixture* fixture_;  // the one of the trial's method
  StatusPublisher status_;
  RateMeter rate_;
  std::vector<double> axes_;
  int64_t axes_utime_ = 0, axes_recv_ns_ = -1;
  Eigen::Vector3d p_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_ = Eigen::Quaterniond::Identity();
  int64_t pose_utime_ = 0, pose_recv_ns_ = -1;
  Eigen::Matrix3Xd points_;
  Eigen::Matrix4Xd quats_;
  int32_t trial_id_ = -1;
  Eigen::MatrixXd delta_star_;
  Eigen::VectorXd phi_, v_;
  int64_t seq_ = 0;
  psvf_lcm::fixture_vectors_t fv_;
  std::vector<std::string> faults_;
  std::atomic<bool> stop_{false};
};

}  // namespace psvf::bus
