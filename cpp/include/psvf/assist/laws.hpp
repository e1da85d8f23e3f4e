#pragma once
/// \file laws.hpp
/// The eight assistance laws (docs/assist.md gives each with its equation and source). Make them
/// with make_law(); the classes are public so that C++ users can hold a concrete law.
#include "psvf/assist/assist_law.hpp"
#include "psvf/core/linear_fixture.hpp"
#include "psvf/core/positive_span_fixture.hpp"

namespace psvf::assist {

/// `none`: v = φ.
class NoAssist final : public AssistLaw {
 public:
  NoAssist(const AssistParams& params, const intent::GoalSet& goals);
 private:
  Status compute(const Vec6& phi, const Eigen::Vector3d& p, const Eigen::Quaterniond& q,
                 const intent::GoalPosterior& posterior, Vec6& v) noexcept override;
};

/// `psvf` (the paper's eq. 2) and `psvf_goal`: v = S⁻¹ PSVF(S φ, δ*), S = diag(1, 1, 1, r, r, r) with
/// r = rot_scale, δ* the 6-D pose vectors [p_i − p; r log(q_i ⊗ q⁻¹)] toward the grasp poses of
/// every goal (`psvf`, c_τ fixed) or of the goals with P(g) ≥ rho · max P (`psvf_goal`, c_τ from
/// confidence_c_tau()).
class PositiveSpanLaw final : public AssistLaw {
 public:
  PositiveSpanLaw(bool goal_directed, const AssistParams& params, const intent::GoalSet& goals);
  Eigen::Ref<const Eigen::MatrixXd> fixture_matrix() const noexcept override {
    return delta_star_.leftCols(diag_.columns);
  }
 private:
  Status compute(const Vec6& phi, const Eigen::Vector3d& p, const Eigen::Quaterniond& q,
                 const intent::GoalPosterior& posterior, Vec6& v) noexcept override;
  bool goal_directed_;
  PositiveSpanFixture fixture_;
  Eigen::MatrixXd delta_star_;  // 6 × K
  Eigen::VectorXd phi_, v_;     // 6
};

/// `line_vf` (Bettini et al., paper eq. 1, k = 1): the line fixture along the 6-D pose vector
/// toward the nearest grasp pose of the most likely goal, in the weighted space of PositiveSpanLaw.
/// `ortho_impedance` (Collinger et al.): the same fixture applied to the translation (toward the
/// grasp position) and to the rotation (toward the grasp orientation) separately. A zero direction
/// (palm at the pose) leaves that part unconstrained (c · φ).
class LineLaw final : public AssistLaw {
 public:
  LineLaw(bool ortho, const AssistParams& params, const intent::GoalSet& goals);
 private:
  Status compute(const Vec6& phi, const Eigen::Vector3d& p, const Eigen::Quaterniond& q,
                 const intent::GoalPosterior& posterior, Vec6& v) noexcept override;
  bool ortho_;
  LinearFixture line6_, line3_;
  Eigen::VectorXd in6_, out6_, in3_, out3_;
};

/// `blend` (Dragan & Srinivasa, linear policy blending): v = α a + (1 − α) φ with
/// α = clip((conf − c0)/(c1 − c0), 0, alpha_max); `blend_envelope` (Muelling et al. 2017, Downey
/// et al. 2016): α = alpha_max · clip((r_out − d)/(r_out − r_in), 0, 1) with d the distance to the
/// most likely goal. a: autonomous_twist() toward that goal's nearest grasp pose.
class BlendLaw final : public AssistLaw {
 public:
  BlendLaw(bool envelope, const AssistParams& params, const intent::GoalSet& goals);
 private:
  Status compute(const Vec6& phi, const Eigen::Vector3d& p, const Eigen::Quaterniond& q,
                 const intent::GoalPosterior& posterior, Vec6& v) noexcept override;
  bool envelope_;
};

/// `hindsight` (Javdani et al., RSS 2015, first-order form): v = φ + kappa Σ_g P(g) a_g with a_g
/// the autonomous twist toward goal g's nearest grasp pose — the first-order expansion in the
/// action of the posterior-weighted Q-value of acting toward each goal.
class HindsightLaw final : public AssistLaw {
 public:
  HindsightLaw(const AssistParams& params, const intent::GoalSet& goals);
 private:
  Status compute(const Vec6& phi, const Eigen::Vector3d& p, const Eigen::Quaterniond& q,
                 const intent::GoalPosterior& posterior, Vec6& v) noexcept override;
};

}  // namespace psvf::assist
