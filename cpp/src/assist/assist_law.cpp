#include "psvf/assist/assist_law.hpp"

#include <algorithm>
#include <functional>
#include <map>

#include "../core/check.hpp"
#include "psvf/assist/laws.hpp"
#include "psvf/core/no_malloc.hpp"
#include "psvf/core/rotations.hpp"

namespace psvf::assist {

AssistLaw::AssistLaw(std::string name, const AssistParams& params, const intent::GoalSet& goals)
    : params_(params), name_(std::move(name)), num_goals_(goals.size()), total_poses_(goals.total()) {
  params_.validate();
  if (num_goals_ < 1) detail::fail("goals: the law '" + name_ + "' needs at least one goal, got 0");
}

Status AssistLaw::step(const Vec6& phi, const Eigen::Vector3d& p, const Eigen::Quaterniond& q,
                       const intent::GoalPosterior& posterior, Vec6& v) noexcept {
  PSVF_NO_MALLOC_SCOPE();
  diag_ = LawDiagnostics{};
  if (posterior.size() != num_goals_ || posterior.goals().total() != total_poses_) {
    v.setZero();
    return Status::kBadShape;
  }
  if (!phi.allFinite() || !p.allFinite() || !q.coeffs().allFinite() || !(q.coeffs().squaredNorm() > 1e-24)) {
    v.setZero();
    return Status::kNonFinite;
  }
  Status st = compute(phi, p, q.normalized(), posterior, v);
  if (st == Status::kOk && !v.allFinite()) st = Status::kNonFinite;
  if (st != Status::kOk) v.setZero();
  return st;
}

Eigen::Ref<const Eigen::MatrixXd> AssistLaw::fixture_matrix() const noexcept {
  static const Eigen::MatrixXd kNone(6, 0);
  return kNone;
}

const std::vector<std::string>& law_names() {
  static const std::vector<std::string> names = {"none",    "psvf",  "psvf_goal",      "line_vf",
                                                 "ortho_impedance", "blend", "blend_envelope", "hindsight"};
  return names;
}

std::unique_ptr<AssistLaw> make_law(const std::string& name, const AssistParams& params,
                                    const intent::GoalSet& goals) {
  law_keys(name);  // throws for an unknown name, listing the known ones
  if (name == "none") return std::make_unique<NoAssist>(params, goals);
  if (name == "psvf") return std::make_unique<PositiveSpanLaw>(false, params, goals);
  if (name == "psvf_goal") return std::make_unique<PositiveSpanLaw>(true, params, goals);
  if (name == "line_vf") return std::make_unique<LineLaw>(false, params, goals);
  if (name == "ortho_impedance") return std::make_unique<LineLaw>(true, params, goals);
  if (name == "blend") return std::make_unique<BlendLaw>(false, params, goals);
  if (name == "blend_envelope") return std::make_unique<BlendLaw>(true, params, goals);
  return std::make_unique<HindsightLaw>(params, goals);
}

Vec6 autonomous_twist(const Eigen::Vector3d& p, const Eigen::Quaterniond& q, const Eigen::Vector3d& p_goal,
                      const Eigen::Quaterniond& q_goal, const AssistParams& params) noexcept {
  Vec6 a;
  a.head<3>() = params.gain * (p_goal - p);
  a.tail<3>() = params.gain * orientation_error(q_goal, q);
  const double lin = a.head<3>().norm(), ang = a.tail<3>().norm();
  if (lin > params.max_linear_speed) a.head<3>() *= params.max_linear_speed / lin;
  if (ang > params.max_angular_speed) a.tail<3>() *= params.max_angular_speed / ang;
  return a;
}

double confidence_c_tau(double conf, const AssistParams& params) noexcept {
  const double s = std::clamp((conf - params.conf_lo) / (params.conf_hi - params.conf_lo), 0.0, 1.0);
  return params.c_max - (params.c_max - params.c_min) * s;
}

}  // namespace psvf::assist
