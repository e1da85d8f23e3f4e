#include "psvf/core/positive_span_fixture.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "check.hpp"
#include "command_scale.hpp"
#include "psvf/core/no_malloc.hpp"

namespace psvf {

namespace {

/// The selection key of a column: (p/‖φ‖)²/s where p > 0 and s > rel2·s0, else −1 (for a packet
/// of columns, and for one).
template <typename Packet>
Packet key_of(const Packet& pp, const Packet& ss, const Packet& zz, const Packet& rel2, const Packet& inv) noexcept {
  using namespace Eigen::internal;
  const Packet ok = pand(pcmp_lt(pset1<Packet>(0.0), pp), pcmp_lt(pmul(rel2, zz), ss));
  const Packet q = pmul(pp, inv);
  return pselect(ok, pdiv(pmul(q, q), ss), pset1<Packet>(-1.0));
}
inline double key_of(double p, double s, double z, double rel2, double inv) noexcept {
  const double q = p * inv;
  return (p > 0.0 && s > rel2 * z) ? q * q / s : -1.0;
}

/// key_j = (p_j/‖φ‖)²/s_j where p_j > 0 and s_j > rel2·s0_j, else −1; returns max_j key_j.
/// (p is scaled by 1/‖φ‖ first so that p² can neither underflow nor overflow.)
/// Written with Eigen's packet primitives so that the division and the selection vectorise
/// (Eigen 3.4 does not vectorise Array::select).
template <typename V, typename K>
double selection_keys(const V& dot, const V& sq, const V& s0, double rel2, double inv_phi_norm,
                      K& key) noexcept {
  using namespace Eigen::internal;
  using Packet = packet_traits<double>::type;
  constexpr Eigen::Index kSize = packet_traits<double>::size;
  const Eigen::Index m = dot.size();
  const double* p = dot.data();
  const double* s = sq.data();
  const double* z = s0.data();
  double* out = key.data();
  Eigen::Index j = 0;
  double result = -1.0;
  if (m >= kSize) {
    const Packet r = pset1<Packet>(rel2), inv = pset1<Packet>(inv_phi_norm);
    Packet best = pset1<Packet>(-1.0);
    for (; j + kSize <= m; j += kSize) {
      const Packet k = key_of(ploadu<Packet>(p + j), ploadu<Packet>(s + j), ploadu<Packet>(z + j), r, inv);
      pstoreu(out + j, k);
      best = pmax(best, k);
    }
    result = predux_max(best);
  }
  for (; j < m; ++j) {
    out[j] = key_of(p[j], s[j], z[j], rel2, inv_phi_norm);
    result = std::max(result, out[j]);
  }
  return result;
}

/// The running updates of one pick fused with the keys of the next: sq −= c², dot −= α·c (−∞, a
/// dropped column, stays −∞), then key as in selection_keys, in one pass over the columns.
/// Returns max_j key_j; sets *fragile when some selectable column has sq < fragile·s0 (its running
/// values must then be recomputed, and the keys with them). Element by element the same operations
/// as the separate passes, so the same values (to the bit where no FMA contraction applies).
template <typename V, typename K>
double update_and_select_keys(V& dot, V& sq, const V& s0, const V& coeff, double alpha, double rel2,
                              double fragile, double inv_phi_norm, K& key, bool* any_fragile) noexcept {
  using namespace Eigen::internal;
  using Packet = packet_traits<double>::type;
  constexpr Eigen::Index kSize = packet_traits<double>::size;
  constexpr double kDropped = -std::numeric_limits<double>::infinity();
  const Eigen::Index m = dot.size();
  double* p = dot.data();
  double* s = sq.data();
  const double* z = s0.data();
  const double* c = coeff.data();
  double* out = key.data();
  Eigen::Index j = 0;
  double result = -1.0;
  bool found = false;
  if (m >= kSize) {
    const Packet zero = pset1<Packet>(0.0), one = pset1<Packet>(1.0), minus_one = pset1<Packet>(-1.0);
    const Packet r = pset1<Packet>(rel2), f = pset1<Packet>(fragile), a = pset1<Packet>(alpha);
    const Packet inv = pset1<Packet>(inv_phi_norm), dropped = pset1<Packet>(kDropped);
    Packet best = minus_one, flags = zero;
    for (; j + kSize <= m; j += kSize) {
      const Packet cc = ploadu<Packet>(c + j), zz = ploadu<Packet>(z + j);
      const Packet ss = psub(ploadu<Packet>(s + j), pmul(cc, cc));
      const Packet pp = psub(ploadu<Packet>(p + j), pmul(a, cc));
      pstoreu(s + j, ss);
      pstoreu(p + j, pp);
      flags = padd(flags, pand(pandnot(pcmp_lt(ss, pmul(f, zz)), pcmp_eq(pp, dropped)), one));
      const Packet k = key_of(pp, ss, zz, r, inv);
      pstoreu(out + j, k);
      best = pmax(best, k);
    }
    result = predux_max(best);
    found = predux(flags) > 0.0;
  }
  for (; j < m; ++j) {
    s[j] -= c[j] * c[j];
    p[j] -= alpha * c[j];
    if (s[j] < fragile * z[j] && p[j] != kDropped) found = true;
    out[j] = key_of(p[j], s[j], z[j], rel2, inv_phi_norm);
    result = std::max(result, out[j]);
  }
  *any_fragile = found;
  return result;
}

void require_sizes(int n, int capacity) {
  if (n < 1) detail::fail("n: the command dimension must be >= 1, got " + std::to_string(n));
  if (n > kMaxDimension)
    detail::fail("n: the command dimension must be <= " + std::to_string(kMaxDimension) + ", got " +
                 std::to_string(n));
  if (capacity < 0)
    detail::fail("capacity: must be >= 0, got " + std::to_string(capacity));
  if (capacity > kMaxCapacity)
    detail::fail("capacity: must be <= " + std::to_string(kMaxCapacity) + ", got " + std::to_string(capacity));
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
  phi_scaled_.setZero(n);
  unit_.setZero(n);
  coeff_.setZero(capacity);
  key_.setZero(capacity);
  verified_.assign(static_cast<size_t>(capacity), 0);
  picked_.assign(static_cast<size_t>(n), -1);
}

// The selection proper, for a fixed (N = 6, the twist fast path) or dynamic command dimension.
template <int N>
Status GreedySelector::run_greedy(const double* phi_data, const double* delta_data,
                                  Eigen::Index outer_stride, int m) noexcept {
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, Eigen::Dynamic>;
  const Eigen::Map<const Vec> phi(phi_data, n_);
  const Eigen::Map<const Mat, 0, Eigen::OuterStride<>> delta_star(delta_data, n_, m,
                                                                    Eigen::OuterStride<>(outer_stride));
  Eigen::Map<Vec> residual(residual_.data(), n_);
  Eigen::Map<Vec> unit(unit_.data(), n_);
  Eigen::Map<Mat> basis(basis_.data(), n_, n_);

  residual = phi;
  const double phi_norm = phi.norm();
  auto s0 = norms0_.head(m);
  s0.noalias() = delta_star.colwise().squaredNorm().transpose();
  if (!detail::all_finite_vector(s0)) return Status::kNonFinite;  // NaN/Inf in δ* (or a length² overflow)
  if (phi_norm == 0.0) return Status::kOk;

  const double rel2 = tol_.relative_column * tol_.relative_column;
  const double zero2 = tol_.zero_length * tol_.zero_length;
  const double proj_tol = tol_.projection * phi_norm;
  const double res_tol = tol_.residual * phi_norm;
  constexpr double kFragile = 1e-6;  // recompute when ‖d'‖² < kFragile·‖d‖²
  constexpr double kTie = 1e-6;       // relative difference of projections treated as a tie
  constexpr double kDropped = -std::numeric_limits<double>::infinity();

  auto sq = sq_.head(m);
  auto dot = dot_.head(m);
  auto coeff = coeff_.head(m);
  sq = s0;
  dot.noalias() = delta_star.transpose() * phi;
  for (int j = 0; j < m; ++j)
    if (!(s0[j] > zero2)) dot[j] = kDropped;  // zero-length column: never selectable
  std::fill_n(verified_.data(), static_cast<unsigned>(m), char{0});

  // Explicit deflated column j (Gram–Schmidt against the k picks, `passes` times) into unit;
  // returns its squared length. Two passes for a new basis vector (orthogonality to working
  // precision); one is enough for the values φ'·d'/‖d'‖, as φ' is already orthogonal to the picks.
  const auto deflate = [&](int j, int k, int passes) {
    unit = delta_star.col(j);
    for (int pass = 0; pass < passes; ++pass)
      for (int l = 0; l < k; ++l) unit.noalias() -= basis.col(l).dot(unit) * basis.col(l);
    return unit.squaredNorm();
  };
  // Replaces the running values of column j by exact ones, dropping it if it is (nearly) in
  // the span of the picks.
  const auto verify = [&](int j, int k) {
    const double s_exact = deflate(j, k, 1);
    verified_[static_cast<size_t>(j)] = 1;
    if (s_exact <= rel2 * s0[j]) {
      dot[j] = kDropped;
      return;
    }
    sq[j] = s_exact;
    dot[j] = residual.dot(unit);
  };

  double dot_scale = phi_norm;  // ‖φ'‖ when dot was last computed directly
  auto key = key_.head(m);
  // key = p²/s for selectable columns (p > 0, not in the span), −1 otherwise: its argmax is the
  // largest scalar projection p/√s. After the first pick it comes with the running updates.
  double k_next = selection_keys(dot, sq, s0, rel2, 1.0 / phi_norm, key);
  for (int k = 0; k < n_; ++k) {
    int best = -1;
    for (bool first = true;; first = false) {
      const double k_max = first ? k_next : selection_keys(dot, sq, s0, rel2, 1.0 / phi_norm, key);
      if (!(k_max > 0.0)) {
        best = -1;
        break;
      }
      // Near-ties (within kTie) go to the lowest index, so duplicated or positively scaled
      // columns resolve deterministically.
      const double threshold = k_max * (1.0 - 2.0 * kTie);
      best = 0;
      while (key[best] < threshold) ++best;  // terminates: some key equals k_max

      if (!verified_[static_cast<size_t>(best)] && sq[best] < kFragile * s0[best]) {
        verify(best, k);  // running values may have lost digits: search again with exact ones
        continue;
      }
      break;
    }
    if (best < 0) break;
    const double s_exact = deflate(best, k, 2);
    if (s_exact <= rel2 * s0[best]) {  // only reachable through rounding: drop and retry
      dot[best] = kDropped;
      k_next = selection_keys(dot, sq, s0, rel2, 1.0 / phi_norm, key);  // the retry's keys
      --k;
      continue;
    }
    const double best_len = std::sqrt(s_exact);
    if (residual.dot(unit) / best_len <= proj_tol) break;  // largest projection ≤ 0: stop

    unit /= best_len;
    basis.col(k) = unit;
    picked_[static_cast<size_t>(k)] = best;
    num_picked_ = k + 1;
    dot[best] = kDropped;
    const double alpha = residual.dot(unit);
    residual.noalias() -= alpha * unit;
    // Keep φ' orthogonal to every pick to working precision (rounding leaves ε‖φ‖ in their span,
    // which would dominate φ'·d once ‖φ'‖ is small).
    for (int l = 0; l <= k; ++l) residual.noalias() -= basis.col(l).dot(residual) * basis.col(l);
    const double res_norm = residual.norm();
    if (k + 1 == n_ || res_norm <= res_tol) break;
    // Running updates: Δ̂_k·d' = Δ̂_k·d, ‖d'‖² −= c², φ'·d' −= (φ'·Δ̂_k) c.
    coeff.noalias() = delta_star.transpose() * basis.col(k);
    std::fill_n(verified_.data(), static_cast<unsigned>(m), char{0});
    bool fragile = true;
    if (res_norm < 1e-3 * dot_scale) {
      sq -= coeff.cwiseAbs2();
      // The running φ'·d' carries an error of order ε‖φ‖‖d‖; once ‖φ'‖ has shrunk far below
      // ‖φ‖ recompute it directly as φ'·d (φ' is orthogonal to every pick), error ε‖φ'‖‖d‖.
      coeff.noalias() = delta_star.transpose() * residual;
      dot = (dot.array() == kDropped).select(dot, coeff);
      dot_scale = res_norm;
    } else {
      k_next = update_and_select_keys(dot, sq, s0, coeff, alpha, rel2, kFragile, 1.0 / phi_norm, key,
                                      &fragile);
    }
    if (fragile) {
      for (int j = 0; j < m; ++j)
        // Far below its original length the running values have lost digits: recompute now,
        // which also drops at once every column that has fallen into the span of the picks.
        if (sq[j] < kFragile * s0[j] && dot[j] != kDropped) verify(j, k + 1);
      k_next = selection_keys(dot, sq, s0, rel2, 1.0 / phi_norm, key);
    }
  }
  return Status::kOk;
}

Status GreedySelector::select(const Eigen::Ref<const Eigen::VectorXd>& phi,
                              const Eigen::Ref<const Eigen::MatrixXd>& delta_star,
                              Eigen::Ref<Eigen::VectorXd> phi_delta) noexcept {
  PSVF_NO_MALLOC_SCOPE();
  num_picked_ = 0;
  const Status st = detail::screen_projection(n_, capacity_, phi, delta_star, phi_delta.size());
  phi_delta.setZero();
  if (st != Status::kOk) return st;
  const int m = static_cast<int>(delta_star.cols());
  if (m == 0) return Status::kOk;
  // φ_Δ is homogeneous of degree 1 in φ: run on φ·2^−e when ‖φ‖ would over- or underflow.
  const int e = detail::command_exponent(phi);
  const double* phi_data = phi.data();
  if (e != 0) {
    detail::scale_by_power_of_two(phi, -e, phi_scaled_);
    phi_data = phi_scaled_.data();
  }
  const Status run = n_ == 6 && fast_path_ ? run_greedy<6>(phi_data, delta_star.data(), delta_star.outerStride(), m)
                             : run_greedy<Eigen::Dynamic>(phi_data, delta_star.data(),
                                                          delta_star.outerStride(), m);
  if (run != Status::kOk) return run;
  detail::phi_delta_from_residual(phi, phi_scaled_, e, residual_, phi_delta);
  return run;
}

// ---------------------------------------------------------------------------------------------
// PositiveSpanFixture

PositiveSpanFixture::PositiveSpanFixture(int n, double c_tau, Method method, int capacity)
    // A placeholder c_tau of the right length (n is checked first, by the selectors), then the
    // scalar's own check and message.
    : PositiveSpanFixture(n, Eigen::VectorXd::Zero(std::clamp(n, 1, kMaxDimension)), method, capacity) {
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
  PSVF_NO_MALLOC_SCOPE();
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
