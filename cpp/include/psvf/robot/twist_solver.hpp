#pragma once
/// \file twist_solver.hpp
/// Twist → joint velocity: weighted damped least squares with singularity-dependent damping,
/// joint-limit avoidance and joint-velocity limits that scale the solution without turning it.
#include <string>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "psvf/robot/robot_model.hpp"
#include "psvf/core/status.hpp"

namespace psvf {

/// Tuning of TwistSolver.
struct TwistSolverOptions {
  /// σ_ε: smallest singular value of the (weighted) Jacobian below which damping starts, in the
  /// Jacobian's units (m/s or rad/s per rad/s).
  double sigma_threshold = 0.06;
  /// λ_max: damping at σ_min = 0 (same units). The damping is λ² = λ_max² (1 − (σ_min/σ_ε)²) for
  /// σ_min < σ_ε and 0 otherwise, so a bounded solution is kept at and near singular poses.
  double lambda_max = 0.08;
  /// Joints closer than this to a position limit (rad) and moving toward it are weighted down
  /// quadratically (weight (d / margin)²); at the limit the weight is 0 and the joint does not move
  /// further into it.
  double limit_margin = 0.15;
  /// Fraction of the model's qd_max the solution may use (0, 1].
  double velocity_fraction = 1.0;
};

/// Maps a 6-D twist [v; ω] (m/s, rad/s; base frame, v at the origin of the controlled frame) to joint
/// velocities (rad/s). Per call: qd = W Jᵀ (J W Jᵀ + λ² I)⁻¹ twist with W = diag(w) the joint-limit
/// weights (two passes when a joint nears a limit), then qd ← s·qd with s = min(1, min_i qd_max_i/|qd_i|).
/// Never uses KDL's ChainIkSolverVel_wdls; works for any number of joints. solve() never allocates
/// and never throws.
class TwistSolver {
 public:
  /// \param model the arm (must outlive the solver). \param frame controlled frame (default: tip).
  /// \throws std::invalid_argument for an unknown frame or options out of range.
  explicit TwistSolver(const RobotModel& model, const std::string& frame = "",
                       const TwistSolverOptions& options = {});

  /// \param twist (6) [vx vy vz wx wy wz], m/s and rad/s, base frame.
  /// \param q (n) joint positions, rad. \param[out] qd (n) joint velocities, rad/s.
  /// \return kOk; kBadShape / kNonFinite with qd set to zero.
  Status solve(const Eigen::Ref<const Eigen::VectorXd>& twist, const Eigen::Ref<const Eigen::VectorXd>& q,
               Eigen::Ref<Eigen::VectorXd> qd) noexcept;

  /// Smallest singular value of the weighted Jacobian at the last solve (min(6, n)-th largest).
  double last_sigma_min() const noexcept { return sigma_min_; }
  /// Damping λ used at the last solve.
  double last_lambda() const noexcept { return lambda_; }
  /// Velocity-limit scale s ∈ (0, 1] applied at the last solve.
  double last_scale() const noexcept { return scale_; }
  /// Joint-limit weights w (n) of the last solve, each in [0, 1].
  const Eigen::VectorXd& last_weights() const noexcept { return w_; }
  /// Jacobian (6 × n) of the controlled frame at the last solve.
  const Jacobian6& last_jacobian() const noexcept { return J_; }
  /// Index of the controlled frame in model.frame_names().
  int frame_index() const noexcept { return frame_; }
  const TwistSolverOptions& options() const noexcept { return opt_; }
  const RobotModel& model() const noexcept { return model_; }

 private:
  void weighted_dls(const Eigen::Matrix<double, 6, 1>& v, Eigen::Ref<Eigen::VectorXd> qd) noexcept;

  const RobotModel& model_;
  Kinematics kin_;
  TwistSolverOptions opt_;
  int frame_;
  int n_;
  Jacobian6 J_;
  Jacobian6 JW_;
  Eigen::VectorXd w_, sqrt_w_, tmp_n_;
  using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;
  using SmallVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;
  Small A_;
  SmallVec y_;
  Eigen::SelfAdjointEigenSolver<Small> eig_;
  double sigma_min_ = 0.0, lambda_ = 0.0, scale_ = 1.0;
};

}  // namespace psvf
