#pragma once
/// \file palm_plant.hpp
/// What the in-process shared-control pipeline drives: a robot whose palm follows a
/// commanded twist. Implementations: KinematicPalm (below) and WamPalm (wam_palm.hpp, the
/// simulated WAM through its Cartesian velocity controller).
#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <memory>
#include <string>

#include "psvf/core/status.hpp"

namespace psvf::sim {

/// 6-vector twist [vx vy vz wx wy wz] in the world (WAM base) frame, at the palm [m/s, rad/s].
using Twist = Eigen::Matrix<double, 6, 1>;

/// A robot whose palm follows a commanded twist, stepped on a simulated clock.
class PalmPlant {
 public:
  virtual ~PalmPlant() = default;
  /// Moves the robot to the palm pose (p [m], q) before a trial and brings it to rest.
  /// The resulting state depends only on the pose, not on the history. May allocate.
  /// \return false if the pose cannot be reached.
  virtual bool move_to(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) = 0;
  /// Advances one control tick of length dt [s] with the commanded palm twist. Never allocates.
  virtual Status step(const Twist& twist, double dt) noexcept = 0;
  /// Palm position [m] in the world frame.
  virtual Eigen::Vector3d position() const noexcept = 0;
  /// Palm orientation (unit quaternion) in the world frame.
  virtual Eigen::Quaterniond orientation() const noexcept = 0;
  /// Number of joints reported by joint_positions() / joint_velocities().
  virtual int dof() const noexcept = 0;
  /// Joint positions [rad] (dim dof()).
  virtual const Eigen::VectorXd& joint_positions() const noexcept = 0;
  /// Joint velocities [rad/s] (dim dof()).
  virtual const Eigen::VectorXd& joint_velocities() const noexcept = 0;
};

/// A kinematic palm: its twist follows the command through a first-order lag of time
/// constant `lag` [s] (exact discretisation, α = 1 − exp(−dt/lag)), and its pose integrates
/// the twist (p += v dt, q ← exp(ω dt) ⊗ q). Its "joints" are [p; log q] (dim 6) and their
/// velocities the current twist.
class KinematicPalm final : public PalmPlant {
 public:
  /// \param[in] lag  velocity time constant [s], ≥ 0 (0: the palm follows the command at once)
  explicit KinematicPalm(double lag = 0.04);
  bool move_to(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) override;
  Status step(const Twist& twist, double dt) noexcept override;
  Eigen::Vector3d position() const noexcept override { return p_; }
  Eigen::Quaterniond orientation() const noexcept override { return q_; }
  int dof() const noexcept override { return 6; }
  const Eigen::VectorXd& joint_positions() const noexcept override { return joints_; }
  const Eigen::VectorXd& joint_velocities() const noexcept override { return joint_vel_; }

 private:
  double lag_;
  Eigen::Vector3d p_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_ = Eigen::Quaterniond::Identity();
  Twist vel_ = Twist::Zero();
  Eigen::VectorXd joints_ = Eigen::VectorXd::Zero(6);
  Eigen::VectorXd joint_vel_ = Eigen::VectorXd::Zero(6);
};

/// Names accepted by make_plant(): "kinematic", and "wam" when built with the robot layer.
std::string plant_names();
/// Creates a plant by name; throws std::invalid_argument naming an unknown `name`.
std::unique_ptr<PalmPlant> make_plant(const std::string& name);

}  // namespace psvf::sim
