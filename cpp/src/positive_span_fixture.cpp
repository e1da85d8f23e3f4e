#include "psvf/positive_span_fixture.hpp"

#include <cmath>
#include <string>

#include "check.hpp"

namespace psvf {

namespace {

/// Shape / capacity / finiteness screening shared by the per-tick calls.
Status screen(int n, int capacity, const Eigen::Ref<const Eigen::VectorXd>& phi,
              const Eigen::Ref<const Eigen::MatrixXd>& delta_star, Eigen::Index out_size) noexcept {
  if (phi.size() != n || delta_star.rows() != n || out_size != n) return Status::kBadShape;
  if (delta_star.cols() > capacity) return Status::kOverCapacity;
  if (!phi.allFinite() || !delta_star.allFinite()) return Status::kNonFinite;
  return Status::kOk;
}

void require_sizes(int n, int capacity) {
  if (n < 1) detail::fail("n: the command dimension must be >= 1, got " + std::to_string(n));
  if (capacity < 0)
    detail::fail("capacity: must be >= 0, got " + std::to_string(capacity));
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// GreedySelector
//
// The deflated columns are never formed. With Δ̂_1..Δ̂_k orthonormal, the deflated column is
// d' = d − Σ (Δ̂_l·d) Δ̂_l, so Δ̂_k·d' = Δ̂_k·d, ‖d'‖² drops by (Δ̂_k·d)² and φ'·d' = φ'·d drops by
// (φ'·Δ̂_k)(Δ̂_k·d) at each pick: one dot product per column and pick. A candidate whose deflated
// length has fallen far below its original length (where these updates lose digits) is recomputed
// explicitly by Gram–Schmidt before it can be picked.

GreedySelector::GreedySelector(int n, int capacity, GreedyTolerances tol)
    : n_(n), capacity_(capacity), tol_(tol) {
  require_sizes(n, capacity);
  if (!(tol.relative_column >= 0.0) || !(tol.zero_length >= 0.0) || !(tol.projection >= 0.0) ||
      !(tol.residual >= 0.0))
    detail::fail("tol: every tolerance must be a finite number >= 0");
  basis_.setZero(n, n);
  norms0_.setZero(capacity);
  sq_.setZero(capacity);
  dot_.setZero(capacity);
  residual_.setZero(n);
  unit_.setZero(n);
  active_.assign(static_cast<size_t>(capacity), 0);
  verified_.assign(static_cast<size_t>(capacity), 0);
  picked_.assign(static_cast<size_t>(n), -1);
}

Status GreedySelector::select(const Eigen::Ref<const Eigen::VectorXd>& phi,
                              const Eigen::Ref<const Eigen::MatrixXd>& delta_star,
                              Eigen::Ref<Eigen::VectorXd> phi_delta) noexcept {
  num_picked_ = 0;
  const Status st = screen(n_, capacity_, phi, delta_star, phi_delta.size());
  phi_delta.setZero();
  if (st != Status::kOk) return st;

  const int m = static_cast<int>(delta_star.cols());
  residual_ = phi;
  const double phi_norm = phi.norm();
  if (m == 0 || phi_norm == 0.0) return Status::kOk;

  const double rel2 = tol_.relative_column * tol_.relative_column;
  const double zero2 = tol_.zero_length * tol_.zero_length;
  const double proj_tol = tol_.projection * phi_norm;
  const double res_tol = tol_.residual * phi_norm;
  constexpr double kFragile = 1e-6;  // recompute when ‖d'‖² < kFragile·‖d‖²
  constexpr double kTie = 1e-12;      // relative difference of projections treated as a tie

  for (int j = 0; j < m; ++j) {
    const auto d = delta_star.col(j);
    const double s0 = d.squaredNorm();
    norms0_[j] = s0;
    sq_[j] = s0;
    dot_[j] = phi.dot(d);
    active_[j] = s0 > zero2 ? 1 : 0;
    verified_[j] = 0;
  }

  for (int k = 0; k < n_; ++k) {
    int best = -1;
    double best_len = 0.0;
    for (;;) {
      best = -1;
      double bp = 0.0, bs = 1.0;
      for (int j = 0; j < m; ++j) {
        if (!active_[j]) continue;
        const double s = sq_[j];
        if (s <= rel2 * norms0_[j]) {  // (nearly) in the span of the picks: skip for good
          active_[j] = 0;
          continue;
        }
        const double p = dot_[j];
        if (p <= 0.0) continue;
        // p/√s > bp/√bs (1 + kTie) without square roots (p, bp > 0): near-ties keep the
        // lower index, so duplicated or positively scaled columns resolve deterministically.
        if (best < 0 || p * p * bs > bp * bp * s * (1.0 + 2.0 * kTie)) {
          best = j;
          bp = p;
          bs = s;
        }
      }
      if (best < 0) break;
      // Explicit deflated column (twice-iterated Gram–Schmidt against the picks).
      unit_ = delta_star.col(best);
      for (int pass = 0; pass < 2; ++pass)
        for (int l = 0; l < k; ++l) unit_.noalias() -= basis_.col(l).dot(unit_) * basis_.col(l);
      const double s_exact = unit_.squaredNorm();
      if (s_exact <= rel2 * norms0_[best]) {
        active_[best] = 0;
        continue;
      }
      if (!verified_[best] && bs < kFragile * norms0_[best]) {
        sq_[best] = s_exact;
        dot_[best] = residual_.dot(unit_);
        verified_[best] = 1;
        continue;  // search again with the exact values
      }
      best_len = std::sqrt(s_exact);
      if (residual_.dot(unit_) / best_len <= proj_tol) best = -1;  // largest projection ≤ 0: stop
      break;
    }
    if (best < 0) break;

    unit_ /= best_len;
    basis_.col(k) = unit_;
    picked_[static_cast<size_t>(k)] = best;
    num_picked_ = k + 1;
    active_[best] = 0;
    const double alpha = residual_.dot(unit_);
    residual_.noalias() -= alpha * unit_;
    if (k + 1 == n_ || residual_.norm() <= res_tol) break;
    for (int j = 0; j < m; ++j) {
      if (!active_[j]) continue;
      const double c = unit_.dot(delta_star.col(j));
      dot_[j] -= alpha * c;
      sq_[j] -= c * c;
      verified_[j] = 0;
    }
  }
  phi_delta = phi - residual_;
  return Status::kOk;
}

// ---------------------------------------------------------------------------------------------
// PositiveSpanFixture

PositiveSpanFixture::PositiveSpanFixture(int n, double c_tau, Method method, int capacity)
    : n_(n),
      capacity_(capacity),
      method_(method),
      greedy_(n, capacity),
      cone_(n, capacity) {
  if (method != Method::kGreedy && method != Method::kCone)
    detail::fail("method: expected Method::kGreedy or Method::kCone");
  phi_delta_.setZero(n);
  set_c_tau(c_tau);
}

PositiveSpanFixture::PositiveSpanFixture(int n, const Eigen::VectorXd& c_tau, Method method,
                                         int capacity)
    : n_(n),
      capacity_(capacity),
      method_(method),
      greedy_(n, capacity),
      cone_(n, capacity) {
  if (method != Method::kGreedy && method != Method::kCone)
    detail::fail("method: expected Method::kGreedy or Method::kCone");
  phi_delta_.setZero(n);
  set_c_tau(c_tau);
}

void PositiveSpanFixture::set_c_tau(double c_tau) {
  Eigen::Matrix<double, 1, 1> c;
  c(0) = c_tau;
  detail::require_unit_interval(c, "c_tau");
  c_tau_.setConstant(n_, c_tau);
}

void PositiveSpanFixture::set_c_tau(const Eigen::VectorXd& c_tau) {
  if (c_tau.size() != n_)
    detail::fail("c_tau: expected a scalar or a vector of length n = " + std::to_string(n_) +
                 ", got length " + std::to_string(c_tau.size()));
  detail::require_unit_interval(c_tau, "c_tau");
  c_tau_ = c_tau;
}

Status PositiveSpanFixture::filter(const Eigen::Ref<const Eigen::VectorXd>& phi,
                                   const Eigen::Ref<const Eigen::MatrixXd>& delta_star,
                                   Eigen::Ref<Eigen::VectorXd> v) noexcept {
  if (v.size() != n_) {
    v.setZero();
    phi_delta_.setZero();
    return Status::kBadShape;
  }
  const Status st = method_ == Method::kCone ? cone_.project(phi, delta_star, phi_delta_)
                                             : greedy_.select(phi, delta_star, phi_delta_);
  if (st != Status::kOk) {
    v.setZero();
    return st;
  }
  v = phi_delta_ + c_tau_.cwiseProduct(phi - phi_delta_);
  return Status::kOk;
}

}  // namespace psvf
