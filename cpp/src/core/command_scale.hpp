#pragma once
// Internal (not installed): exact power-of-two rescaling of a command vector, so that the
// projections, which are homogeneous of degree 1 in φ, can run on a φ whose norm neither
// overflows (|φ_i| above ~1e154) nor underflows (below ~1e-154). No allocation.
#include <Eigen/Dense>
#include <cmath>

#include "psvf/core/status.hpp"

namespace psvf::detail {

/// The shape, capacity and finiteness screening of φ and δ* that both projections start with
/// (δ* is checked through its column lengths by the projection itself).
inline Status screen_projection(int n, int capacity, const Eigen::Ref<const Eigen::VectorXd>& phi,
                                const Eigen::Ref<const Eigen::MatrixXd>& delta_star,
                                Eigen::Index out_size) noexcept {
  if (phi.size() != n || delta_star.rows() != n || out_size != n) return Status::kBadShape;
  if (delta_star.cols() > capacity) return Status::kOverCapacity;
  if (!phi.allFinite()) return Status::kNonFinite;
  return Status::kOk;
}

/// Binary exponent e such that φ·2^−e has its largest |entry| in [0.5, 1), or 0 when φ is
/// already in the range where ‖φ‖ is computed safely (then no rescaling is needed). φ finite.
inline int command_exponent(const Eigen::Ref<const Eigen::VectorXd>& phi) noexcept {
  const double amax = phi.cwiseAbs().maxCoeff();
  if (amax == 0.0 || (amax >= 1e-100 && amax <= 1e100)) return 0;
  int e = 0;
  std::frexp(amax, &e);
  return e;
}

/// out_i = x_i · 2^e (exact unless the result leaves the normal range).
template <typename In, typename Out>
inline void scale_by_power_of_two(const In& x, int e, Out& out) noexcept {
  for (Eigen::Index i = 0; i < x.size(); ++i) out[i] = std::ldexp(x[i], e);
}

/// φ_Δ = φ − r from the residual r of a projection run on φ·2^−e (e = 0: on φ itself);
/// `residual` is overwritten when e ≠ 0.
inline void phi_delta_from_residual(const Eigen::Ref<const Eigen::VectorXd>& phi,
                                    const Eigen::VectorXd& phi_scaled, int e, Eigen::VectorXd& residual,
                                    Eigen::Ref<Eigen::VectorXd> phi_delta) noexcept {
  if (e == 0) {
    phi_delta = phi - residual;
  } else {
    residual = phi_scaled - residual;
    scale_by_power_of_two(residual, e, phi_delta);
  }
}

}  // namespace psvf::detail
