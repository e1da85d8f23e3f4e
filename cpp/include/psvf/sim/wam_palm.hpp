#pragma once
/// \file wam_palm.hpp
/// The simulated Barrett WAM as a PalmPlant: every control tick the Cartesian velocity controller
/// (twist → joint velocity → joint PID + gravity compensation) computes joint torques from the
/// simulated joint state, and the arm dynamics (ArmSim) integrate them.
#include <Eigen/Dense>
#include <memory>
#include <string>

#include "psvf/robot/arm_sim.hpp"
#include "psvf/robot/cartesian_velocity_controller.hpp"
#include "psvf/sim/palm_plant.hpp"
#include "psvf/robot/robot_model.hpp"

namespace psvf::sim {

/// Options of WamPalm.
struct WamPalmOptions {
  std::string urdf;                 ///< URDF path; empty: the shipped WAM (robot_urdf_path("wam"))
  double control_dt = 0.002;        ///< controller period [s] (the WAM's 500 Hz loop)
  int substeps = 2;                 ///< ArmSim steps per control tick (dynamics at 1 kHz)
  double pid_bandwidth_hz = 5.0;    ///< joint PID bandwidth (JointPidGains::from_model); PID options: the
                                    ///< robot layer's defaults (gravity compensation, feedforward)
  /// IK seed for move_to() (dim 7) [rad]; empty: a non-singular working pose {0, 0.6, 0, 1.6, 0, 0.9, 0}.
  Eigen::VectorXd ik_seed;
};

/// The simulated WAM, palm frame controlled. Not copyable or movable (members refer to the model).
class WamPalm final : public PalmPlant {
 public:
  /// Loads the model and builds controller and simulation. Throws std::invalid_argument on bad options.
  explicit WamPalm(const WamPalmOptions& options = {});
  WamPalm(const WamPalm&) = delete;
  WamPalm& operator=(const WamPalm&) = delete;

  /// Inverse kinematics (KDL LMA via TargetPositioner, seeded at the fixed IK seed, so the result
  /// does not depend on earlier trials), then the arm is set at rest there and the controller holds it.
  bool move_to(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) override;
  /// One control tick: controller update with the twist, then `substeps` dynamics steps.
  /// `dt` must equal the control period (else kBadShape and nothing moves). Never allocates.
  Status step(const Twist& twist, double dt) noexcept override;
  Eigen::Vector3d position() const noexcept override { return pose_.translation(); }
  Eigen::Quaterniond orientation() const noexcept override { return Eigen::Quaterniond(pose_.linear()); }
  int dof() const noexcept override { return model_.n_joints(); }
  const Eigen::VectorXd& joint_positions() const noexcept override { return sim_.q(); }
  const Eigen::VectorXd& joint_velocities() const noexcept override { return sim_.qd(); }

  const RobotModel& model() const noexcept { return model_; }
  CartesianVelocityController& controller() noexcept { return ctrl_; }
  ArmSim& arm() noexcept { return sim_; }

 private:
  WamPalmOptions opt_;
  RobotModel model_;
  CartesianVelocityController ctrl_;
  ArmSim sim_;
  Kinematics kin_;
  int tip_;
  Eigen::VectorXd tau_;
  Eigen::Isometry3d pose_ = Eigen::Isometry3d::Identity();
};

}  // namespace psvf::sim
