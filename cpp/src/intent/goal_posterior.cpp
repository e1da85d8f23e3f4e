#include "psvf/intent/goal_posterior.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "../core/check.hpp"
#include "psvf/core/no_malloc.hpp"

namespace psvf::intent {
namespace {
void require(bool ok, const char* field, double value, const char* what) {
  if (ok) return;
  std::ostringstream s;
  s << field << " = " << value << " " << what;
  detail::fail(s.str());
}

bool usable(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) noexcept {
  return p.allFinite() && q.coeffs().allFinite() && q.coeffs().squaredNorm() > 1e-24;
}
}  // namespace

void PosteriorParams::validate() const {
  require(std::isfinite(beta) && beta >= 0.0, "beta", beta, "must be finite and >= 0");
  require(gamma >= 0.0 && gamma <= 1.0, "gamma", gamma, "must be in [0, 1]");
  require(std::isfinite(rot_scale) && rot_scale >= 0.0, "rot_scale", rot_scale, "must be finite and >= 0");
}

GoalPosterior::GoalPosterior(GoalSet goals, PosteriorParams params, const Eigen::VectorXd& prior)
    : goals_(std::move(goals)), params_(params) {
  params_.validate();
  const int n = goals_.size();
  if (n < 1) detail::fail("goals: need at least one goal, got 0");
  if (prior.size() == 0) {
    log_prior_.setConstant(n, -std::log(static_cast<double>(n)));
  } else {
    if (prior.size() != n)
      detail::fail("prior: expected " + std::to_string(n) + " entries (one per goal), got " +
                   std::to_string(prior.size()));
    detail::require_finite(prior, "prior");
    for (int g = 0; g < n; ++g)
      require(prior[g] > 0.0, ("prior[" + std::to_string(g) + "]").c_str(), prior[g], "must be > 0");
    log_prior_ = (prior / prior.sum()).array().log().matrix();
  }
  log_l_ = log_prior_;
  probs_.setZero(n);
  log_probs_.setZero(n);
  d_prev_.setZero(n);
  d_new_.setZero(n);
  nearest_.assign(static_cast<size_t>(n), 0);
  normalise();
}

void GoalPosterior::distances(const Eigen::Vector3d& p, const Eigen::Quaterniond& q_in, double* out,
                              int* nearest) const noexcept {
  const Eigen::Quaterniond q = q_in.normalized();
  const Eigen::Matrix3Xd& pos = goals_.positions();
  const Eigen::Matrix4Xd& quat = goals_.quats();
  const double rs = params_.rot_scale;
  for (int g = 0; g < goals_.size(); ++g) {
    double best = std::numeric_limits<double>::infinity();
    int arg = 0;
    const int b = goals_.begin(g), e = b + goals_.count(g);
    for (int i = b; i < e; ++i) {
      const double dp2 = (pos.col(i) - p).squaredNorm();
      if (!(dp2 < best * best)) continue;  // the rotation term is ≥ 0: this pose cannot be nearer
      const double dp = std::sqrt(dp2);
      // Cheap lower bound first: angle = 2 asin(s) ≥ 2 s with s = sin(angle/2) = √(1 − (q·q_i)²);
      // the margin covers the rounding of 1 − c² (≤ ~1e-8 in s).
      const double c = std::abs(quat.col(i).dot(q.coeffs()));
      const double s = std::sqrt(std::max(0.0, 1.0 - c * c));
      if (!(dp + rs * (2.0 * s - 1e-7) < best)) continue;
      // total angle of q_i ⊗ q⁻¹: 2 atan2(‖vec‖, |w|)
      const Eigen::Quaterniond qi(quat(3, i), quat(0, i), quat(1, i), quat(2, i));
      const Eigen::Quaterniond d = qi * q.conjugate();
      const double dist = dp + rs * 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
      if (dist < best) {
        best = dist;
        arg = i - b;
      }
    }
    out[g] = best;
    if (nearest) nearest[g] = arg;
  }
}

Status GoalPosterior::reset(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) noexcept {
  PSVF_NO_MALLOC_SCOPE();
  if (!usable(p, q)) return Status::kNonFinite;
  distances(p, q, d_prev_.data(), nearest_.data());
  log_l_ = log_prior_;
  initialised_ = true;
  normalise();
  return Status::kOk;
}

Status GoalPosterior::update(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) noexcept {
  PSVF_NO_MALLOC_SCOPE();
  if (!usable(p, q)) return Status::kNonFinite;
  if (!initialised_) return reset(p, q);
  distances(p, q, d_new_.data(), nearest_.data());
  log_l_ = params_.gamma * log_l_ - params_.beta * (d_new_ - d_prev_);
  d_prev_ = d_new_;
  normalise();
  return Status::kOk;
}

void GoalPosterior::normalise() noexcept {
  const double mx = log_l_.maxCoeff(&best_);
  const double lse = mx + std::log((log_l_.array() - mx).exp().sum());
  log_probs_ = log_l_.array() - lse;
  probs_ = log_probs_.array().exp();
}

}  // namespace psvf::intent
