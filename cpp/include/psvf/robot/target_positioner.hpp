#pragma once
/// \file target_positioner.hpp
/// Moves the tip frame of an arm (the DENSO's `target`, the cylinder the WAM reaches for) to commanded
/// poses: inverse kinematics by KDL's Levenberg–Marquardt position solver, then a synchronised quintic
/// joint-space trajectory within the joint velocity and acceleration limits, stepped at a fixed period.
/// The arm is position-controlled (an industrial arm tracking its joint trajectory), so the joints
/// follow the trajectory exactly; the reported pose is the forward kinematics of the joints.
#include <memory>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "psvf/robot/robot_model.hpp"
#include "psvf/core/status.hpp"

namespace KDL {
class ChainIkSolverPos_LMA;
}

namespace psvf {

/// Tuning of TargetPositioner.
struct TargetPositionerOptions {
  double velocity_fraction = 0.5;  ///< share of the model's qd_max used by trajectories, (0, 1]
  double qdd_max = 3.0;            ///< joint acceleration bound of trajectories, rad/s²
  double min_duration = 0.2;       ///< shortest trajectory, s
  double ik_position_tolerance = 1e-6;  ///< accepted IK position error, m
  double ik_angle_tolerance = 1e-6;     ///< accepted IK orientation error, rad
  int ik_restarts = 30;            ///< random restarts after the solve seeded at the current joints
  unsigned seed = 1;               ///< restart seeds (deterministic)
};

/// Target positioner. move_to() is set-up work (allocates, throws); step() and pose() are per tick.
class TargetPositioner {
 public:
  /// \param model the arm (must outlive this); the controlled frame is its tip.
  /// \param q0 (n) initial joints, rad (within limits). \param dt step period, s.
  /// \throws std::invalid_argument on bad q0, dt or options.
  TargetPositioner(const RobotModel& model, const Eigen::VectorXd& q0, double dt = 0.002,
                   const TargetPositionerOptions& options = {});
  ~TargetPositioner();
  TargetPositioner(const TargetPositioner&) = delete;
  TargetPositioner& operator=(const TargetPositioner&) = delete;

  /// Solves IK for `pose` (tip in the base frame) within the joint limits and starts a joint-space
  /// trajectory to it from the current joints. \return trajectory duration, s.
  /// \throws std::invalid_argument if the pose is not finite or no IK solution within limits is found.
  double move_to(const Eigen::Isometry3d& pose);
  /// Same, for a position (m, base frame) and an orientation (Eigen::Quaterniond; coeffs() are x, y, z, w).
  double move_to(const Eigen::Vector3d& position, const Eigen::Quaterniond& orientation);
  /// Same, for a target given as joint positions (n), rad. \return duration, s.
  double move_to_joints(const Eigen::VectorXd& q_goal);
  /// IK only: joints (n) reaching `pose` within limits, searched from `q_seed`. \return false if none.
  bool solve_ik(const Eigen::Isometry3d& pose, const Eigen::VectorXd& q_seed, Eigen::VectorXd& q_out);

  /// Advances the trajectory by dt. \return kOk.
  Status step() noexcept;
  /// Teleports the joints (no trajectory). \throws std::invalid_argument on bad q.
  void set_q(const Eigen::VectorXd& q);

  /// Current joints (n), rad.
  const Eigen::VectorXd& q() const noexcept { return q_; }
  /// Current joint velocities along the trajectory (n), rad/s.
  const Eigen::VectorXd& qd() const noexcept { return qd_; }
  /// Current pose of the tip (target) in the base frame (forward kinematics of q()).
  const Eigen::Isometry3d& pose() const noexcept { return pose_; }
  /// Orientation of the tip, the rotation of pose() as a unit quaternion.
  const Eigen::Quaterniond& orientation() const noexcept { return orientation_; }
  /// Commanded pose of the last move_to (FK of the goal joints for move_to_joints).
  const Eigen::Isometry3d& goal_pose() const noexcept { return goal_pose_; }
  /// Goal joints of the current trajectory (n), rad.
  const Eigen::VectorXd& goal_q() const noexcept { return q_goal_; }
  /// Whether the trajectory has finished.
  bool done() const noexcept { return t_ >= duration_; }
  /// Time along the trajectory, s, and its duration, s.
  double trajectory_time() const noexcept { return t_; }
  double duration() const noexcept { return duration_; }
  double dt() const noexcept { return dt_; }
  const RobotModel& model() const noexcept { return model_; }

 private:
  void plan(const Eigen::VectorXd& q_goal);
  void update_pose() noexcept;

  const RobotModel& model_;
  double dt_;
  TargetPositionerOptions opt_;
  Kinematics kin_;
  std::unique_ptr<KDL::ChainIkSolverPos_LMA> ik_;
  Eigen::VectorXd q_, qd_, q_start_, q_goal_;
  Eigen::Isometry3d pose_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d goal_pose_ = Eigen::Isometry3d::Identity();
  Eigen::Quaterniond orientation_ = Eigen::Quaterniond::Identity();
  double t_ = 0.0, duration_ = 0.0;
  unsigned restarts_done_ = 0;
};

}  // namespace psvf
