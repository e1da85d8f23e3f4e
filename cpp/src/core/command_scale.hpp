#pragma once
// Internal (not installed): exact power-of-two rescaling of a command vector, so that the
// projections, which are homogeneous of degree 1 in φ, can run on a φ whose norm neither
// overflows (|φ_i| above ~1e154) nor underflows (below ~1e-154). No allocation.
#include <Eigen/Dense>
#include <cmath>

namespace psvf::detail {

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

}  // namespace psvf::detail
