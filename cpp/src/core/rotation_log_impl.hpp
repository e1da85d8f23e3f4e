#pragma once
// The rotation logarithm of quaternions of any non-zero length, inline for the per-column loops
// of the fixture generators and the goal posterior, and for rotation_log and rotation_angle.
//
// The angle 2·atan2(‖vec‖, |w|) and the axis vec/‖vec‖ do not depend on the length of the
// quaternion, so neither the product of a target quaternion with the inverse palm orientation nor
// its factors need a normalisation. The arc tangent is taken as atan(s/w) (w = 0 gives atan(∞) =
// π/2; the rounding of the quotient moves the angle by at most an ulp). For the columns of a
// fixture it comes from xsimd's vectorised atan, a few columns at a time: glibc's scalar atan saves
// and restores the rounding mode on every call, and that serialises the loop around it.
#include <cmath>

#include <Eigen/Geometry>
#include <xsimd/xsimd.hpp>

namespace psvf::detail {

/// Total rotation angle 2·atan2(s, w) in [0, π] of a quaternion with ‖vec‖ = s ≥ 0 and |w| = w ≥ 0,
/// not both zero (for one quaternion; the fixture columns use rotation_log_factors).
inline double quat_angle(double s, double w) noexcept {
#if XSIMD_WITH_SSE2 || XSIMD_WITH_NEON64
  return 2.0 * xsimd::atan(xsimd::batch<double>(s / w)).get(0);
#else
  return 2.0 * std::atan(s / w);
#endif
}

/// The factor f with rotation vector = f·vec for a quaternion (vec, w) with w ≥ 0 and ‖vec‖ = s:
/// f = 2·atan(s/w)/s; below 2e-8 rad its series 2/w·(1 − x²/3) in x = s/w; 0 for s = w = 0.
inline double rotation_log_factor(double s, double w) noexcept {
  const double inv_w = 1.0 / w;
  const double x = s * inv_w;
  if (s < 1e-8 * w) return 2.0 * inv_w * (1.0 - x * x * (1.0 / 3.0));
  if (!(s > 0.0)) return 0.0;
  return 2.0 * std::atan(x) / s;
}

/// Columns handled per call of rotation_log_factors (a multiple of every SIMD width).
constexpr int kLogChunk = 8;

/// rotation_log_factor(√s2[i], w[i]) of kLogChunk pairs into f[i], vectorised where xsimd has a
/// double-precision instruction set for this target (SSE2 on every x86-64, NEON on AArch64).
inline void rotation_log_factors(const double* s2, const double* w, double* f) noexcept {
#if XSIMD_WITH_SSE2 || XSIMD_WITH_NEON64
  using Batch = xsimd::batch<double>;
  static_assert(kLogChunk % Batch::size == 0, "kLogChunk must be a multiple of the SIMD width");
  const Batch zero(0.0), one(1.0), two(2.0), third(1.0 / 3.0), small(1e-8);
  for (int i = 0; i < kLogChunk; i += static_cast<int>(Batch::size)) {
    const Batch ss = xsimd::sqrt(Batch::load_unaligned(s2 + i)), ww = Batch::load_unaligned(w + i);
    const Batch inv_w = one / ww;  // lanes where this or x is ∞ or NaN are not selected below
    const Batch x = ss * inv_w;
    const Batch series = two * inv_w * (one - x * x * third);
    const Batch general = two * xsimd::atan(x) / ss;
    xsimd::select(ss < small * ww, series, xsimd::select(ss > zero, general, zero)).store_unaligned(f + i);
  }
#else
  for (int i = 0; i < kLogChunk; ++i) f[i] = rotation_log_factor(std::sqrt(s2[i]), w[i]);
#endif
}

}  // namespace psvf::detail
