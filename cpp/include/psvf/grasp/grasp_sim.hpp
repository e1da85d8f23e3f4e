#pragma once
/// \file grasp_sim.hpp
/// The offline grasp-pose manifold simulation of paper section III-C: a palm pose driven by
/// random 6-DoF commands through a Positive-Span Virtual Fixture whose columns point from the
/// current pose to the ⌊d/3⌋ most proximal grasp poses (6-D coordinated vectors
/// [p_i − p; rot_scale·log(q_i ⊗ q⁻¹)]), until it is within a tolerance of some grasp pose.
#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <vector>

#include "psvf/core/fixture_generators.hpp"
#include "psvf/core/positive_span_fixture.hpp"
#include "psvf/core/status.hpp"

namespace psvf::grasp {

/// Parameters of one simulated run (units in each comment).
struct GraspSimParams {
  /// Translation per unit command per step (m). A filtered command v moves the palm by
  /// step_size·v[0:3] (m) and rotates it by step_size·v[3:6]/rot_scale (rad, world frame).
  double step_size = 0.0005;
  /// Scale of the rotational rows of the fixture vectors (m per rad).
  double rot_scale = 0.10;
  /// Converged when the palm centre is within this distance (m) of a grasp pose's centre ...
  double position_tolerance = 0.010;
  /// ... and the total rotation angle to that pose's orientation is within this (rad).
  double orientation_tolerance = 0.10;
  /// Units of d in the ⌊d/3⌋ heuristic: centimetres per position unit (100 for metres).
  double cm_per_unit = 100.0;
  /// Most commands applied in one run.
  int max_steps = 10000;

  /// Throws std::invalid_argument naming the first bad field and its value.
  void validate() const;
};

/// Outcome of one run.
struct GraspRunResult {
  /// Commands applied until converged; −1 when not converged within max_steps.
  int steps = -1;
  /// Index of the grasp pose converged to (−1 if none).
  int target = -1;
  /// kOk, or the status of the first failing fixture call (the run stops there).
  Status status = Status::kOk;
  /// Final palm position (m) and orientation.
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};

/// One grasp set, one method and c_τ; runs command sequences from a start pose.
/// Construction validates and allocates; run() neither throws nor allocates.
class GraspSimulator {
 public:
  /// \param[in] positions   grasp-pose palm centres, one per column (3 × m, m ≥ 1), in m
  /// \param[in] quats_xyzw  grasp-pose orientations, scalar-last unit quaternions (4 × m)
  /// \param[in] params      see GraspSimParams
  /// \param[in] method      projection onto the positive span (kGreedy: paper; kCone: exact)
  /// \param[in] c_tau       residual attenuation c_τ in [0, 1]
  GraspSimulator(const Eigen::Matrix3Xd& positions, const Eigen::Matrix4Xd& quats_xyzw,
                 const GraspSimParams& params, Method method, double c_tau);

  /// Applies the commands (6 × N, columns in order; at most max_steps are used) from (p0, q0).
  /// \param[in] p0          start palm position (m)
  /// \param[in] q0          start palm orientation (normalised here)
  /// \param[in] commands    user commands φ, one per column (6 × N)
  /// \param[out] trajectory if not null, 7 × (N+1) or larger: column k is the pose
  ///                        [p; q.x q.y q.z q.w] after k commands, written up to the last step run
  GraspRunResult run(const Eigen::Vector3d& p0, const Eigen::Quaterniond& q0,
                     const Eigen::Ref<const Eigen::MatrixXd>& commands,
                     Eigen::MatrixXd* trajectory = nullptr) noexcept;

  /// Sets c_τ (in [0, 1]); throws std::invalid_argument.
  void set_c_tau(double c_tau);

  /// The grasp poses the proximal heuristic picks at pose (p) (indices, nearest first).
  const std::vector<int>& proximal(const Eigen::Vector3d& p) noexcept;

  /// Index of a grasp pose within both tolerances of (p, q), or −1.
  int converged_to(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) const noexcept;

  int num_poses() const noexcept { return static_cast<int>(positions_.cols()); }
  const GraspSimParams& params() const noexcept { return params_; }

 private:
  Eigen::Matrix3Xd positions_;
  Eigen::Matrix4Xd quats_;
  GraspSimParams params_;
  PositiveSpanFixture fixture_;
  fixtures::ProximalSelector selector_;
  Eigen::Matrix3Xd sel_positions_;  // 3 × m workspace
  Eigen::Matrix4Xd sel_quats_;      // 4 × m workspace
  Eigen::MatrixXd delta_star_;      // 6 × m workspace
  Eigen::VectorXd v_;               // 6
};

/// Runs every (method, c_τ, seed) combination of a sweep on `threads` threads.
/// \param[in] commands   num_seeds command sequences, each 6 × num_steps, stored one after the
///                       other column-major (i.e. a C-ordered (num_seeds, num_steps, 6) array)
/// \param[in] threads    worker threads (≤ 0: std::thread::hardware_concurrency())
/// \return results in order [method][c_tau][seed] (size methods·c_taus·num_seeds)
/// Throws std::invalid_argument on bad arguments (including a non-finite command, which would
/// otherwise end its run with kNonFinite and look like a run that did not converge).
std::vector<GraspRunResult> run_sweep(const Eigen::Matrix3Xd& positions, const Eigen::Matrix4Xd& quats_xyzw,
                                      const GraspSimParams& params, const Eigen::Vector3d& p0,
                                      const Eigen::Quaterniond& q0, const double* commands, int num_seeds,
                                      int num_steps, const std::vector<double>& c_taus,
                                      const std::vector<Method>& methods, int threads);

}  // namespace psvf::grasp
