#pragma once
/// \file assist_law.hpp
/// One interface for the assistance laws: each maps the user's twist command φ (6-D, [m/s, rad/s],
/// at the palm, world frame), the palm pose, the scene's goals and the goal posterior to the
/// command v sent to the arm. A law is made by name (make_law) with an AssistParams; step() runs
/// every tick without allocating or throwing.
#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "psvf/assist/assist_params.hpp"
#include "psvf/core/status.hpp"
#include "psvf/intent/goal_posterior.hpp"

namespace psvf::assist {

using Vec6 = Eigen::Matrix<double, 6, 1>;

/// What a law used in its last step(); fields a law does not use are −1.
struct LawDiagnostics {
  double alpha = -1.0;  ///< arbitration weight of the autonomous twist (blend family)
  double c_tau = -1.0;  ///< residual attenuation (fixture family)
  int goal = -1;        ///< the goal acted on (most likely), −1 for laws that use every goal
  int columns = 0;      ///< fixture vectors used (psvf, psvf_goal)
};

class AssistLaw {
 public:
  virtual ~AssistLaw() = default;
  AssistLaw(const AssistLaw&) = delete;
  AssistLaw& operator=(const AssistLaw&) = delete;

  /// v from φ at the palm pose (p, q); `posterior` must have been updated at this pose (the law
  /// reads its confidence, most likely goal and nearest grasp poses). Never allocates, never throws.
  /// \param[in]  phi        user command φ (dim 6) [m/s, rad/s]
  /// \param[in]  p, q       palm pose [m], unit quaternion
  /// \param[in]  posterior  over the goals this law was made for (same sizes)
  /// \param[out] v          command to the arm (dim 6); zero on any error status
  /// \return kOk; kNonFinite (non-finite φ/p/q, or a result that would not be finite);
  ///         kBadShape (a posterior over other goals)
  Status step(const Vec6& phi, const Eigen::Vector3d& p, const Eigen::Quaterniond& q,
              const intent::GoalPosterior& posterior, Vec6& v) noexcept;

  const std::string& name() const noexcept { return name_; }
  const AssistParams& params() const noexcept { return params_; }
  const LawDiagnostics& diagnostics() const noexcept { return diag_; }
  /// The fixture matrix δ* of the last step, 6 × diagnostics().columns (rotation rows scaled by
  /// rot_scale, as the law filters in that weighted space), for the laws that build one (psvf,
  /// psvf_goal); 6 × 0 for the others. Valid until the next step.
  virtual Eigen::Ref<const Eigen::MatrixXd> fixture_matrix() const noexcept;

 protected:
  AssistLaw(std::string name, const AssistParams& params, const intent::GoalSet& goals);
  /// The law itself; inputs are finite and sized. Writes v and diag_.
  virtual Status compute(const Vec6& phi, const Eigen::Vector3d& p, const Eigen::Quaterniond& q,
                         const intent::GoalPosterior& posterior, Vec6& v) noexcept = 0;
  AssistParams params_;
  LawDiagnostics diag_;

 private:
  std::string name_;
  int num_goals_;
  int total_poses_;
};

/// The eight laws, in the order of docs/assist.md:
/// none, psvf, psvf_goal, line_vf, ortho_impedance, blend, blend_envelope, hindsight.
const std::vector<std::string>& law_names();

/// Makes the law `name` for `goals` (sizes its workspace for them). Validates `params`; throws
/// std::invalid_argument naming an unknown law (with the known names) or a bad parameter.
std::unique_ptr<AssistLaw> make_law(const std::string& name, const AssistParams& params,
                                    const intent::GoalSet& goals);

/// The autonomous twist toward the pose (p*, q*): gain · [p* − p; log(q* ⊗ q⁻¹)], its linear part
/// capped at max_linear_speed and its angular part at max_angular_speed (each keeps its direction).
Vec6 autonomous_twist(const Eigen::Vector3d& p, const Eigen::Quaterniond& q, const Eigen::Vector3d& p_goal,
                      const Eigen::Quaterniond& q_goal, const AssistParams& params) noexcept;

/// psvf_goal's c_τ at confidence `conf`: c_max − (c_max − c_min) · clip((conf − conf_lo)/(conf_hi − conf_lo), 0, 1).
double confidence_c_tau(double conf, const AssistParams& params) noexcept;

}  // namespace psvf::assist
