#pragma once
/// \file robot_model.hpp
/// A serial robot arm loaded from a URDF: urdfdom parses the file, kdl_parser turns it into a KDL tree
/// and the chain from a base frame to a tip frame (both chosen by link name) is kept with the joint
/// limits, damping and friction of its joints. Forward kinematics and the geometric Jacobian are
/// available at every frame of the chain.
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>

#include "psvf/core/status.hpp"

namespace psvf {

/// 6 × n geometric Jacobian, rows [v; ω] (m/s and rad/s per rad/s of joint velocity).
using Jacobian6 = Eigen::Matrix<double, 6, Eigen::Dynamic>;

/// Immutable description of a serial arm: the KDL chain base → tip and its joints' limits.
/// Construction validates everything and throws std::invalid_argument naming the file and frame;
/// the members used per tick are const and allocation-free (see Kinematics).
class RobotModel {
 public:
  /// Loads `urdf_path` and extracts the chain from link `base` to link `tip`.
  /// \param urdf_path path of a URDF file.
  /// \param tip  tip link name; empty: the leaf link farthest (in joints) from the root.
  /// \param base base link name; empty: the URDF's root link.
  /// \throws std::invalid_argument if the file is missing or malformed, a frame does not exist, or a
  ///         joint of the chain is not revolute/continuous/prismatic/fixed or lacks limits.
  explicit RobotModel(const std::string& urdf_path, const std::string& tip = "",
                      const std::string& base = "");

  /// Same as the constructor, from URDF text; `source_name` names it in error messages.
  static RobotModel from_string(const std::string& urdf_xml, const std::string& tip = "",
                                const std::string& base = "",
                                const std::string& source_name = "<string>");

  /// Number of moving joints n of the chain.
  int n_joints() const noexcept { return n_; }
  /// Names of the moving joints, base to tip (n entries).
  const std::vector<std::string>& joint_names() const noexcept { return joint_names_; }
  /// Frames of the chain, base first: the base link, then every link of the chain (n_frames entries).
  const std::vector<std::string>& frame_names() const noexcept { return frame_names_; }
  /// Index into frame_names() of `frame`; throws std::invalid_argument naming the frame and the file.
  int frame_index(const std::string& frame) const;
  /// Index of the tip frame (the default frame of fk/jacobian).
  int tip_index() const noexcept { return static_cast<int>(frame_names_.size()) - 1; }
  /// Base link name.
  const std::string& base_frame() const noexcept { return frame_names_.front(); }
  /// Tip link name.
  const std::string& tip_frame() const noexcept { return frame_names_.back(); }
  /// Where the model came from (file path or source name).
  const std::string& source() const noexcept { return source_; }
  /// The robot's name in the URDF.
  const std::string& name() const noexcept { return name_; }

  /// Joint position limits (n), rad (m for prismatic joints). Continuous joints: ±inf.
  const Eigen::VectorXd& q_min() const noexcept { return q_min_; }
  const Eigen::VectorXd& q_max() const noexcept { return q_max_; }
  /// Joint velocity limits (n), rad/s, from the URDF <limit velocity>.
  const Eigen::VectorXd& qd_max() const noexcept { return qd_max_; }
  /// Joint torque limits (n), N·m, from the URDF <limit effort>.
  const Eigen::VectorXd& tau_max() const noexcept { return tau_max_; }
  /// Viscous joint damping (n), N·m·s/rad, from <dynamics damping>.
  const Eigen::VectorXd& damping() const noexcept { return damping_; }
  /// Coulomb joint friction (n), N·m, from <dynamics friction>.
  const Eigen::VectorXd& friction() const noexcept { return friction_; }
  /// Reflected motor (rotor) inertia (n), kg·m², from the psvf extension attribute
  /// <dynamics armature="..."/> (0 when absent); added to the diagonal of the joint-space inertia.
  const Eigen::VectorXd& armature() const noexcept { return armature_; }

  /// The KDL chain base → tip (inertias from the URDF).
  const KDL::Chain& chain() const noexcept { return *chain_; }
  /// Number of KDL segments of the chain (frame_names().size() - 1).
  int n_segments() const noexcept { return static_cast<int>(chain_->getNrOfSegments()); }

  /// Convenience (allocating, throwing) forward kinematics: pose of `frame` in the base frame.
  /// \param q joint positions (n), rad.
  /// \throws std::invalid_argument on a wrong size, non-finite q or unknown frame.
  Eigen::Isometry3d fk(const Eigen::VectorXd& q, const std::string& frame = "") const;
  /// Convenience (allocating, throwing) geometric Jacobian (6 × n) of `frame`, rows [v; ω] in the base
  /// frame, v at the origin of `frame`. Columns of joints beyond `frame` are zero.
  Jacobian6 jacobian(const Eigen::VectorXd& q, const std::string& frame = "") const;

  /// Throws std::invalid_argument naming `what` unless v has n entries, all finite.
  void check_joint_vector(const Eigen::Ref<const Eigen::VectorXd>& v, const char* what) const;

 private:
  RobotModel() = default;
  void load(const std::string& xml, const std::string& tip, const std::string& base);

  std::string source_;
  std::string name_;
  std::shared_ptr<KDL::Chain> chain_;
  int n_ = 0;
  std::vector<std::string> joint_names_;
  std::vector<std::string> frame_names_;
  Eigen::VectorXd q_min_, q_max_, qd_max_, tau_max_, damping_, friction_, armature_;
};

/// Preallocated KDL solvers for one RobotModel: forward kinematics and Jacobians at any frame, per
/// tick, without allocation or exceptions. Not thread-safe (one workspace per thread).
class Kinematics {
 public:
  /// Keeps a reference to `model`, which must outlive this object.
  explicit Kinematics(const RobotModel& model);

  /// Pose of frame `frame_index` (index into model.frame_names()) in the base frame.
  /// \param q joint positions (n), rad. \param[out] pose homogeneous transform (m).
  /// \return kBadShape (wrong size or bad index) / kNonFinite; pose is then identity.
  Status fk(const Eigen::Ref<const Eigen::VectorXd>& q, int frame_index,
            Eigen::Isometry3d& pose) noexcept;
  /// Geometric Jacobian (6 × n, rows [v; ω], base frame, v at the frame's origin) of frame
  /// `frame_index`; columns of joints beyond the frame are zero.
  /// \return kBadShape / kNonFinite; J is then zero.
  Status jacobian(const Eigen::Ref<const Eigen::VectorXd>& q, int frame_index,
                  Eigen::Ref<Jacobian6> J) noexcept;

  const RobotModel& model() const noexcept { return model_; }

 private:
  const RobotModel& model_;
  KDL::ChainFkSolverPos_recursive fk_solver_;
  KDL::ChainJntToJacSolver jac_solver_;
  KDL::JntArray q_;
  KDL::Jacobian jac_;
  std::vector<int> joints_before_;  // moving joints in segments [0, i) for frame i
};

/// Path of a URDF shipped with psvf: "wam" → wam7.urdf, "denso" → vs060.urdf (or any file name in
/// the robots directory). Looks in robot_data_dirs(), in order.
/// \throws std::invalid_argument naming the robot and the directories searched.
std::string robot_urdf_path(const std::string& name);

/// The directories robot_urdf_path() searches, in order: $PSVF_ROBOTS_DIR if set; then, relative
/// to the file holding psvf's robot code (the shared library, the executable it is linked into, or
/// the Python module), `../share/psvf/robots` (an install prefix's `lib/` or `bin/`, and the build
/// tree's `bin/`, `tests/`, `bench/`) and `robots_data` (the Python package); then, for a static
/// library only, `<configured prefix>/share/psvf/robots`. Never the source tree.
std::vector<std::string> robot_data_dirs();

/// Directory of the file (shared library or executable) that holds psvf's robot code; "" if
/// unknown.
std::string robot_data_object_dir();

}  // namespace psvf
