#pragma once
/// \file sim_devices.hpp
/// Simulated devices stepping in real time: the WAM (psvf::ArmSim rigid-body dynamics under the
/// commanded torques, with a device-level JointPid hold) and the DENSO target positioner
/// (psvf::TargetPositioner's IK + joint trajectories), placed in the WAM's world frame.
#include <Eigen/Geometry>
#include <memory>
#include <string>

#include "psvf/robot/arm_sim.hpp"
#include "psvf/hal/arm.hpp"
#include "psvf/hal/target_positioner.hpp"
#include "psvf/robot/joint_pid.hpp"
#include "psvf/robot/robot_model.hpp"
#include "psvf/robot/target_positioner.hpp"

namespace psvf::hal {

/// Simulated Barrett WAM: torques in, joint state out. hold() brakes and holds with a JointPid
/// servoed at the dynamics rate, as the WAM's pucks do below the 500 Hz bus loop.
class SimWam : public ArmDevice {
 public:
  /// Home pose of the WAM (rad): elbow bent, palm in front of the base, away from singularities.
  static Eigen::VectorXd home();
  /// \param[in] robot        URDF name or path ("wam")
  /// \param[in] q0           initial joints (dim n, rad); empty: home()
  /// \param[in] sim_rate_hz  dynamics integration rate, Hz (≥ 500); the device hold runs at it too
  SimWam(const std::string& robot = "wam", const Eigen::VectorXd& q0 = {}, double sim_rate_hz = 2000.0);
  std::string name() const override { return "sim-wam"; }
  int num_joints() const override { return model_->n_joints(); }
  const JointLimits& limits() const override { return limits_; }
  Status command_torque(const Eigen::Ref<const Eigen::VectorXd>& tau) noexcept override;
  void hold() noexcept override;
  void advance(double dt) noexcept override;
  void read(JointState& out) noexcept override;
  const ArmSim& sim() const noexcept { return *sim_; }
  const RobotModel& model() const noexcept { return *model_; }

 private:
  std::unique_ptr<RobotModel> model_;
  std::unique_ptr<ArmSim> sim_;
  std::unique_ptr<JointPid> hold_pid_;
  JointLimits limits_;
  Eigen::VectorXd tau_, zero_;
  bool holding_ = false;
  bool braking_ = false;
};

/// Simulated DENSO VS060 carrying the grasp target, its base at `base` in the world frame.
class SimDenso : public TargetPositioner {
 public:
  /// Home joints of the DENSO (rad).
  static Eigen::VectorXd home();
  /// Default base: 1.2 m in front of the WAM, facing it (rotated π about z).
  static Eigen::Isometry3d default_base();
  /// \param[in] robot   URDF name or path ("denso")
  /// \param[in] q0      initial joints (rad); empty: home()
  /// \param[in] period  trajectory step, s (the HAL period)
  /// \param[in] base    DENSO base in the world (WAM base) frame
  SimDenso(const std::string& robot = "denso", const Eigen::VectorXd& q0 = {}, double period = 0.002,
           const Eigen::Isometry3d& base = default_base());
  std::string name() const override { return "sim-denso"; }
  int num_joints() const override { return model_->n_joints(); }
  Status command_pose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) noexcept override;
  void stop() noexcept override;
  void advance(double dt) noexcept override;
  void read(JointState& out) noexcept override;
  void target_pose(Eigen::Vector3d& p, Eigen::Quaterniond& q) noexcept override;
  bool moving() const noexcept override { return !positioner_->done(); }

 private:
  std::unique_ptr<RobotModel> model_;
  std::unique_ptr<psvf::TargetPositioner> positioner_;
  Eigen::Isometry3d base_;
  double period_;
  double carry_ = 0.0;
};

}  // namespace psvf::hal
