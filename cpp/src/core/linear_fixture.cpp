#include "psvf/core/linear_fixture.hpp"

#include <cmath>
#include <string>

#include "check.hpp"
#include "psvf/core/no_malloc.hpp"

namespace psvf {

namespace {
constexpr double kRankTol = 1e-10;  // column j is dependent when ‖δ_j'‖ ≤ kRankTol·‖δ_j‖

void require_delta(const Eigen::MatrixXd& delta) {
  const auto n = delta.rows(), k = delta.cols();
  if (n < 2 || k < 1 || k >= n)
    detail::fail("delta: expected shape (n, k) with 0 < k < n, got " + detail::shape_of(n, k));
  detail::require_finite(delta, "delta");
}
}  // namespace

LinearFixture::LinearFixture(const Eigen::MatrixXd& delta, double c_tau, double c)
    : n_(static_cast<int>(delta.rows())), k_(static_cast<int>(delta.cols())), c_(c) {
  require_delta(delta);
  if (!std::isfinite(c) || c < 0.0) detail::fail("c: expected a finite admittance >= 0, got " + std::to_string(c));
  basis_.setZero(n_, k_);
  candidate_.setZero(n_, k_);
  projector_.setZero(n_, n_);
  f_delta_.setZero(n_);
  if (!orthonormalise(delta))
    detail::fail("delta: the " + detail::shape_of(n_, k_) +
                 " fixture matrix is rank deficient (its columns must be linearly independent)");
  set_c_tau(c_tau);
}

LinearFixture::LinearFixture(const Eigen::MatrixXd& delta, const Eigen::VectorXd& c_tau, double c)
    : LinearFixture(delta, 1.0, c) {
  set_c_tau(c_tau);
}

bool LinearFixture::orthonormalise(const Eigen::Ref<const Eigen::MatrixXd>& delta) noexcept {
  for (int i = 0; i < k_; ++i) {
    auto qi = candidate_.col(i);
    qi = delta.col(i);
    const double len0 = qi.norm();
    for (int pass = 0; pass < 2; ++pass)
      for (int l = 0; l < i; ++l) qi.noalias() -= candidate_.col(l).dot(qi) * candidate_.col(l);
    const double len = qi.norm();
    if (!(len0 > 0.0) || !(len > kRankTol * len0)) return false;
    qi /= len;
  }
  basis_ = candidate_;
  projector_.noalias() = basis_ * basis_.transpose();
  return true;
}

Status LinearFixture::set_delta(const Eigen::Ref<const Eigen::MatrixXd>& delta) noexcept {
  PSVF_NO_MALLOC_SCOPE();
  if (delta.rows() != n_ || delta.cols() != k_) return Status::kBadShape;
  if (!delta.allFinite()) return Status::kNonFinite;
  return orthonormalise(delta) ? Status::kOk : Status::kRankDeficient;
}

void LinearFixture::set_c_tau(double c_tau) {
  Eigen::Matrix<double, 1, 1> v;
  v(0) = c_tau;
  detail::require_unit_interval(v, "c_tau");
  c_tau_.setConstant(n_, c_tau);
}

void LinearFixture::set_c_tau(const Eigen::VectorXd& c_tau) {
  if (c_tau.size() != n_)
    detail::fail("c_tau: expected a scalar or a vector of length n = " + std::to_string(n_) +
                 ", got length " + std::to_string(c_tau.size()));
  detail::require_unit_interval(c_tau, "c_tau");
  c_tau_ = c_tau;
}

Status LinearFixture::filter(const Eigen::Ref<const Eigen::VectorXd>& f,
                             Eigen::Ref<Eigen::VectorXd> v) noexcept {
  PSVF_NO_MALLOC_SCOPE();
  if (f.size() != n_ || v.size() != n_) {
    v.setZero();
    return Status::kBadShape;
  }
  if (!f.allFinite()) {
    v.setZero();
    return Status::kNonFinite;
  }
  f_delta_.noalias() = projector_ * f;
  v = c_ * (f_delta_ + c_tau_.cwiseProduct(f - f_delta_));
  return Status::kOk;
}

LinearFixture ortho_impedance(const Eigen::VectorXd& direction, double c_tau, double c) {
  if (direction.size() < 2)
    detail::fail("direction: expected a vector of length n >= 2, got length " +
                 std::to_string(direction.size()));
  detail::require_finite(direction, "direction");
  if (direction.norm() == 0.0) detail::fail("direction: must be non-zero");
  return LinearFixture(Eigen::MatrixXd(direction), c_tau, c);
}

LinearFixture ortho_impedance(const Eigen::VectorXd& direction, const Eigen::VectorXd& c_tau,
                              double c) {
  LinearFixture f = ortho_impedance(direction, 1.0, c);
  f.set_c_tau(c_tau);
  return f;
}

}  // namespace psvf
