#pragma once
// Internal helpers for argument validation at construction time (throwing) — not installed.
#include <Eigen/Dense>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace psvf::detail {

inline std::string shape_of(Eigen::Index rows, Eigen::Index cols) {
  std::ostringstream s;
  s << "(" << rows << ", " << cols << ")";
  return s.str();
}

[[noreturn]] inline void fail(const std::string& what) { throw std::invalid_argument(what); }

/// Throws unless every entry of `x` is finite, naming `name` and the first bad index.
template <typename Derived>
void require_finite(const Eigen::DenseBase<Derived>& x, const char* name) {
  for (Eigen::Index j = 0; j < x.cols(); ++j)
    for (Eigen::Index i = 0; i < x.rows(); ++i)
      if (!std::isfinite(x(i, j))) {
        std::ostringstream s;
        s << name << ": contains a non-finite value (" << x(i, j) << ") at ";
        if (x.cols() == 1) s << "index " << i;
        else s << "row " << i << ", column " << j;
        fail(s.str());
      }
}

/// Whether every entry of a per-tick argument is finite, without branching per entry when the
/// columns are contiguous: x − x is 0 for a finite x and NaN otherwise, and a sum of zeros is 0.
template <int Rows>
bool all_finite(const Eigen::Ref<const Eigen::Matrix<double, Rows, Eigen::Dynamic>>& x) noexcept {
  if (x.outerStride() != x.rows()) return x.allFinite();
  const Eigen::Map<const Eigen::ArrayXd> a(x.data(), x.size());
  return (a - a).sum() == 0.0;
}

/// Whether every entry of a contiguous vector is finite, vectorised the same way.
template <typename V>
bool all_finite_vector(const V& x) noexcept {
  return (x.array() - x.array()).sum() == 0.0;
}

/// Throws unless `c_tau` is finite and each entry lies in [0, 1].
template <typename Derived>
void require_unit_interval(const Eigen::DenseBase<Derived>& c, const char* name) {
  require_finite(c, name);
  for (Eigen::Index i = 0; i < c.size(); ++i)
    if (c(i) < 0.0 || c(i) > 1.0) {
      std::ostringstream s;
      s << name;
      if (c.size() > 1) s << "[" << i << "]";
      s << " = " << c(i) << " is outside [0, 1]";
      fail(s.str());
    }
}

}  // namespace psvf::detail
