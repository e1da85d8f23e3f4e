// Exact projection onto the convex cone of the fixture vectors: Lawson–Hanson active-set NNLS.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "check.hpp"
#include "command_scale.hpp"
#include "psvf/core/no_malloc.hpp"
#include "psvf/core/positive_span_fixture.hpp"

namespace psvf {

namespace {
constexpr double kGradTol = 1e-12;   // stop when max_j g_j/‖d_j‖ ≤ kGradTol·‖r‖, r = φ − δ*λ
constexpr double kResTol = 1e-15;    // ... or when ‖r‖ ≤ kResTol·‖φ‖ (φ in the cone)
constexpr double kRankTol = 1e-13;   // a passive column is dependent when ‖d'‖ ≤ kRankTol·‖d‖
constexpr double kZeroLength = 1e-150;  // columns this short are ignored (λ = 0)

/// colnorm = √colnorm (given squared lengths) and scale = 1/colnorm where colnorm > kZeroLength,
/// else 0, in one vectorised pass (Eigen 3.4 does not vectorise Array::select).
template <typename V>
void lengths_and_inverses(V& colnorm, V& scale) noexcept {
  using namespace Eigen::internal;
  using Packet = packet_traits<double>::type;
  constexpr Eigen::Index kSize = packet_traits<double>::size;
  const Eigen::Index m = colnorm.size();
  double* c = colnorm.data();
  double* out = scale.data();
  Eigen::Index j = 0;
  const Packet zero = pset1<Packet>(0.0), one = pset1<Packet>(1.0), tiny = pset1<Packet>(kZeroLength);
  for (; j + kSize <= m; j += kSize) {
    const Packet len = psqrt(ploadu<Packet>(c + j));
    pstoreu(c + j, len);
    pstoreu(out + j, pselect(pcmp_lt(tiny, len), pdiv(one, len), zero));
  }
  for (; j < m; ++j) {
    c[j] = std::sqrt(c[j]);
    out[j] = c[j] > kZeroLength ? 1.0 / c[j] : 0.0;
  }
}

/// x ⊙= y, and the first index of the largest entry (what Eigen's maxCoeff(&index) returns, for
/// finite entries), by a vectorised maximum and a scan for the first entry equal to it: Eigen's
/// own maxCoeff with an index is a scalar loop whose compare-and-move chain dominated the cone's
/// iterations.
template <typename V>
double scale_and_argmax(V& x, const V& y, Eigen::Index* index) noexcept {
  using namespace Eigen::internal;
  using Packet = packet_traits<double>::type;
  constexpr Eigen::Index kSize = packet_traits<double>::size;
  const Eigen::Index m = x.size();
  double* a = x.data();
  const double* b = y.data();
  double best = -std::numeric_limits<double>::infinity();
  Eigen::Index j = 0;
  if (m >= 2 * kSize) {
    Packet p0 = pset1<Packet>(best), p1 = p0;
    for (; j + 2 * kSize <= m; j += 2 * kSize) {
      const Packet x0 = pmul(ploadu<Packet>(a + j), ploadu<Packet>(b + j));
      const Packet x1 = pmul(ploadu<Packet>(a + j + kSize), ploadu<Packet>(b + j + kSize));
      pstoreu(a + j, x0);
      pstoreu(a + j + kSize, x1);
      p0 = pmax(p0, x0);
      p1 = pmax(p1, x1);
    }
    best = predux_max(pmax(p0, p1));
  }
  for (; j < m; ++j) {
    a[j] *= b[j];
    best = std::max(best, a[j]);
  }
  Eigen::Index i = 0;
  while (i + 1 < m && !(a[i] == best)) ++i;
  *index = i;
  return best;
}
}  // namespace

ConeProjector::ConeProjector(int n, int capacity) : n_(n), capacity_(capacity) {
  if (n < 1) detail::fail("n: the command dimension must be >= 1, got " + std::to_string(n));
  if (n > kMaxDimension)
    detail::fail("n: the command dimension must be <= " + std::to_string(kMaxDimension) + ", got " +
                 std::to_string(n));
  if (capacity < 0) detail::fail("capacity: must be >= 0, got " + std::to_string(capacity));
  if (capacity > kMaxCapacity)
    detail::fail("capacity: must be <= " + std::to_string(kMaxCapacity) + ", got " + std::to_string(capacity));
  lambda_.setZero(capacity);
  colnorm_.setZero(capacity);
  scale_.setZero(capacity);
  grad_.setZero(capacity);
  z_.setZero(n);
  x_.setZero(n);
  qtb_.setZero(n);
  q_.setZero(n, n);
  r_.setZero(n, n);
  residual_.setZero(n);
  phi_scaled_.setZero(n);
  passive_.assign(static_cast<size_t>(n), -1);
  in_passive_.assign(static_cast<size_t>(capacity), 0);
}

// Least squares on the passive columns by twice-iterated modified Gram–Schmidt QR:
// z = argmin ‖A_P z − b‖. Returns false when the passive columns are (numerically) dependent.
// N is the command dimension when fixed (6, the twist fast path) or Eigen::Dynamic.
// Columns 0..qr_valid_−1 of Q, R and Qᵀb are kept from the previous call: they depend only on the
// passive columns up to their own position, which the caller has left in place (it lowers
// qr_valid_ to the first position it changes), so they are exactly what a recomputation gives.
template <int N>
bool ConeProjector::solve_passive(const double* a_data, Eigen::Index outer_stride, int m,
                                  const double* b_data) noexcept {
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, Eigen::Dynamic>;
  const Eigen::Map<const Mat, 0, Eigen::OuterStride<>> a(a_data, n_, m, Eigen::OuterStride<>(outer_stride));
  const Eigen::Map<const Vec> b(b_data, n_);
  Eigen::Map<Mat> q(q_.data(), n_, n_);
  const int k = num_passive_;
  for (int i = qr_valid_; i < k; ++i) {
    const int j = passive_[static_cast<size_t>(i)];
    auto qi = q.col(i);
    qi = a.col(j);
    for (int l = 0; l < i; ++l) r_(l, i) = 0.0;
    for (int pass = 0; pass < 2; ++pass)
      for (int l = 0; l < i; ++l) {
        const double c = q.col(l).dot(qi);
        r_(l, i) += c;
        qi.noalias() -= c * q.col(l);
      }
    const double len = qi.norm();
    if (!(len > kRankTol * colnorm_[j])) {
      qr_valid_ = i;
      return false;
    }
    r_(i, i) = len;
    qi /= len;
  }
  for (int i = qr_valid_; i < k; ++i) qtb_[i] = q.col(i).dot(b);
  qr_valid_ = k;
  for (int i = k - 1; i >= 0; --i) {
    double s = qtb_[i];
    for (int l = i + 1; l < k; ++l) s -= r_(i, l) * z_[l];
    z_[i] = s / r_(i, i);
  }
  return true;
}

// The active-set iterations for a fixed (N = 6, the twist fast path) or dynamic command
// dimension; b = φ·2^−e. Sets solved when λ and the residual b − δ*λ are to be read back.
template <int N>
Status ConeProjector::run_cone(const double* b_data, const double* delta_data, Eigen::Index outer_stride,
                               int m, bool& solved) noexcept {
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, Eigen::Dynamic>;
  const Eigen::Map<const Mat, 0, Eigen::OuterStride<>> delta_star(delta_data, n_, m,
                                                                    Eigen::OuterStride<>(outer_stride));
  const Eigen::Map<const Vec> b(b_data, n_);
  Eigen::Map<Vec> residual(residual_.data(), n_);
  auto colnorm = colnorm_.head(m);
  auto scale = scale_.head(m);
  auto grad = grad_.head(m);
  colnorm.noalias() = delta_star.colwise().squaredNorm().transpose();
  if (!detail::all_finite_vector(colnorm)) return Status::kNonFinite;  // NaN/Inf in δ* (or a length² overflow)
  num_columns_ = m;
  const double b_norm = b.norm();
  if (b_norm == 0.0) return Status::kOk;
  solved = true;
  // ‖d_j‖, and 1/‖d_j‖ for selectable columns; 0 for zero columns and (below) for passive ones.
  lengths_and_inverses(colnorm, scale);
  std::fill_n(in_passive_.data(), static_cast<unsigned>(m), char{0});
  residual = b;
  double r_norm = b_norm;
  qr_valid_ = 0;
  const int max_iter = 3 * (n_ + m) + 30;

  while (iterations_ < max_iter && num_passive_ < n_) {
    // Most positive normalised gradient g_j/‖d_j‖ = d_j·r/‖d_j‖ among the zero coefficients.
    grad.noalias() = delta_star.transpose() * residual;
    Eigen::Index top = 0;
    const double best = scale_and_argmax(grad, scale, &top);  // grad now holds g_j/‖d_j‖
    // KKT satisfied: no zero coefficient whose column makes an angle < 90° − 1e-12 rad with the
    // residual. (Relative to ‖r‖, not ‖φ‖: with nearly parallel columns the optimum can need
    // steps far below ‖φ‖.)
    if (!(best > kGradTol * r_norm) || r_norm <= kResTol * b_norm) break;
    const int t = static_cast<int>(top);

    passive_[static_cast<size_t>(num_passive_)] = t;
    in_passive_[t] = 1;
    scale[t] = 0.0;
    x_[num_passive_] = 0.0;
    ++num_passive_;
    bool converged = false;
    bool first = true;
    while (iterations_ < max_iter) {
      ++iterations_;
      // t is numerically in the span: optimal already
      if (!solve_passive<N>(delta_data, outer_stride, m, b_data)) {
        --num_passive_;
        qr_valid_ = std::min(qr_valid_, num_passive_);
        in_passive_[t] = 0;
        scale[t] = 1.0 / colnorm[t];
        converged = true;
        break;
      }
      bool feasible = true;
      for (int i = 0; i < num_passive_; ++i)
        if (!(z_[i] > 0.0)) feasible = false;
      if (feasible) {
        x_.head(num_passive_) = z_.head(num_passive_);
        break;
      }
      if (first && z_[num_passive_ - 1] <= 0.0) {
        // The entering column cannot carry weight: its gradient was at the noise level.
        --num_passive_;
        qr_valid_ = std::min(qr_valid_, num_passive_);
        in_passive_[t] = 0;
        scale[t] = 1.0 / colnorm[t];
        converged = true;
        break;
      }
      first = false;
      // Step from x toward z until the first coefficient hits zero, then drop the zeros.
      double alpha = 1.0;
      int hit = -1;
      for (int i = 0; i < num_passive_; ++i)
        if (z_[i] <= 0.0) {
          const double a = x_[i] / (x_[i] - z_[i]);
          if (a < alpha || hit < 0) {
            alpha = a;
            hit = i;
          }
        }
      int w = 0;
      for (int i = 0; i < num_passive_; ++i) {
        const double xi = x_[i] + alpha * (z_[i] - x_[i]);
        const int j = passive_[static_cast<size_t>(i)];
        if (i == hit || xi <= 0.0) {
          qr_valid_ = std::min(qr_valid_, i);  // every later position moves
          in_passive_[j] = 0;
          scale[j] = 1.0 / colnorm[j];
          continue;
        }
        passive_[static_cast<size_t>(w)] = j;
        x_[w] = xi;
        ++w;
      }
      num_passive_ = w;
      if (w == 0) break;
    }
    residual = b;
    for (int i = 0; i < num_passive_; ++i)
      residual.noalias() -= x_[i] * delta_star.col(passive_[static_cast<size_t>(i)]);
    if (converged) break;
    const double new_norm = residual.norm();
    if (!(new_norm < r_norm)) break;  // no progress (rounding level): the residual only decreases
    r_norm = new_norm;
  }
  return Status::kOk;
}

Status ConeProjector::project(const Eigen::Ref<const Eigen::VectorXd>& phi,
                              const Eigen::Ref<const Eigen::MatrixXd>& delta_star,
                              Eigen::Ref<Eigen::VectorXd> phi_delta) noexcept {
  PSVF_NO_MALLOC_SCOPE();
  iterations_ = 0;
  num_passive_ = 0;
  num_columns_ = 0;
  const Status screened = detail::screen_projection(n_, capacity_, phi, delta_star, phi_delta.size());
  phi_delta.setZero();
  if (screened != Status::kOk) return screened;
  // φ_Δ and λ are homogeneous of degree 1 in φ: solve for b = φ·2^−e when ‖φ‖ would over- or
  // underflow, and scale back at the end.
  const int e = detail::command_exponent(phi);
  if (e != 0) detail::scale_by_power_of_two(phi, -e, phi_scaled_);
  const int m = static_cast<int>(delta_star.cols());
  lambda_.head(m).setZero();
  if (m == 0) return Status::kOk;
  const double* b = e != 0 ? phi_scaled_.data() : phi.data();
  bool solved = false;
  const Status st = n_ == 6 && fast_path_
                        ? run_cone<6>(b, delta_star.data(), delta_star.outerStride(), m, solved)
                        : run_cone<Eigen::Dynamic>(b, delta_star.data(), delta_star.outerStride(), m, solved);
  if (!solved) return st;
  for (int i = 0; i < num_passive_; ++i)
    lambda_[passive_[static_cast<size_t>(i)]] = e != 0 ? std::ldexp(x_[i], e) : x_[i];
  detail::phi_delta_from_residual(phi, phi_scaled_, e, residual_, phi_delta);
  return Status::kOk;
}

}  // namespace psvf
