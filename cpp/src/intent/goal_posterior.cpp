#include "psvf/intent/goal_posterior.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "../core/check.hpp"
#include "../core/rotation_log_impl.hpp"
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
  // Poses are screened kChunk at a time by a lower bound computed without branches (so that its
  // square roots vectorise); only those that can beat the nearest so far get the exact angle.
  // Skipping a pose whose bound is not below the best cannot change the minimum or its (first)
  // index, as its distance is at least that bound.
  constexpr int kChunk = 8;
  using Chunk = Eigen::Array<double, kChunk, 1>;
  const Eigen::Quaterniond q = q_in.normalized();
  const Eigen::Matrix3Xd& pos = goals_.positions();
  const Eigen::Matrix4Xd& quat = goals_.quats();
  const double rs = params_.rot_scale;
  Chunk dp2, c;
  for (int g = 0; g < goals_.size(); ++g) {
    double best = std::numeric_limits<double>::infinity();
    int arg = 0;
    const int b = goals_.begin(g), e = b + goals_.count(g);
    for (int i0 = b; i0 < e; i0 += kChunk) {
      const int n = std::min(kChunk, e - i0);
      for (int k = 0; k < n; ++k) {
        dp2[k] = (pos.col(i0 + k) - p).squaredNorm();
        c[k] = std::abs(quat.col(i0 + k).dot(q.coeffs()));
      }
      for (int k = n; k < kChunk; ++k) {
        dp2[k] = std::numeric_limits<double>::infinity();
        c[k] = 1.0;
      }
      // angle = 2 asin(s) ≥ 2 s with s = sin(angle/2) = √(1 − (q·q_i)²); the margin covers the
      // rounding of 1 − c² (≤ ~1e-8 in s).
      const Chunk dp = dp2.sqrt();
      const Chunk bound = dp + rs * (2.0 * (1.0 - c * c).max(0.0).sqrt() - 1e-7);
      for (int k = 0; k < n; ++k) {
        if (!(bound[k] < best)) continue;
        // total angle of q_i ⊗ q⁻¹: 2 atan2(‖vec‖, |w|) (not both zero: q_i ≠ 0 and q is a unit)
        const int i = i0 + k;
        const Eigen::Quaterniond qi(quat(3, i), quat(0, i), quat(1, i), quat(2, i));
        const Eigen::Quaterniond d = qi * q.conjugate();
        const double dist = dp[k] + rs * detail::quat_angle(d.vec().norm(), std::abs(d.w()));
        if (dist < best) {
          best = dist;
          arg = i - b;
        }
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
