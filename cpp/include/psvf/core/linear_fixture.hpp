#pragma once
/// \file linear_fixture.hpp
/// The line/plane virtual fixture of Bettini et al. (paper eq. 1):
///   v = c (f_δ + c_τ ⊙ f_τ),  f_δ = D_δ f,  f_τ = f − f_δ,  D_δ = δ(δᵀδ)⁻¹δᵀ,
/// for δ of n × k, 0 < k < n, with full column rank. Ortho-impedance is the k = 1 case.
#include <Eigen/Dense>

#include "psvf/core/status.hpp"

namespace psvf {

/// Anisotropic admittance toward a line (k = 1) or a (hyper)plane (k ≥ 2) through the origin.
class LinearFixture {
 public:
  /// \param[in] delta  preferred directions δ, one per column (n × k, 0 < k < n, full column rank)
  /// \param[in] c_tau  attenuation of the residual f_τ, in [0, 1]
  /// \param[in] c      admittance c (output velocity per unit input), finite and ≥ 0
  /// Throws std::invalid_argument naming the bad argument (shape, non-finite, rank deficiency).
  LinearFixture(const Eigen::MatrixXd& delta, double c_tau, double c = 1.0);
  /// \param[in] c_tau  per-dimension attenuation (dim n), each entry in [0, 1]
  LinearFixture(const Eigen::MatrixXd& delta, const Eigen::VectorXd& c_tau, double c = 1.0);

  /// Filters one input. Never allocates, never throws.
  /// \param[in]  f  input (dim n), e.g. force or velocity command
  /// \param[out] v  output c (f_δ + c_τ ⊙ f_τ) (dim n); zero on an error status
  Status filter(const Eigen::Ref<const Eigen::VectorXd>& f, Eigen::Ref<Eigen::VectorXd> v) noexcept;

  /// Replaces δ (same n × k) for a time-varying fixture. Never allocates, never throws.
  /// Returns kBadShape, kNonFinite or kRankDeficient (and keeps the previous δ) on bad input.
  Status set_delta(const Eigen::Ref<const Eigen::MatrixXd>& delta) noexcept;

  /// Sets c_τ (scalar, or dim n), each entry in [0, 1]; throws std::invalid_argument.
  void set_c_tau(double c_tau);
  void set_c_tau(const Eigen::VectorXd& c_tau);

  /// Projector D_δ (n × n), symmetric and idempotent.
  const Eigen::MatrixXd& projector() const noexcept { return projector_; }
  /// Orthonormal basis of span(δ) (n × k).
  const Eigen::MatrixXd& basis() const noexcept { return basis_; }
  const Eigen::VectorXd& c_tau() const noexcept { return c_tau_; }
  double c() const noexcept { return c_; }
  int n() const noexcept { return n_; }
  int k() const noexcept { return k_; }

 private:
  bool orthonormalise(const Eigen::Ref<const Eigen::MatrixXd>& delta) noexcept;
  int n_;
  int k_;
  double c_;
  Eigen::VectorXd c_tau_;
  Eigen::MatrixXd basis_;      // n × k
  Eigen::MatrixXd candidate_;  // n × k workspace for set_delta
  Eigen::MatrixXd projector_;  // n × n
  Eigen::VectorXd f_delta_;    // n
};

/// Ortho-impedance: the k = 1 linear fixture toward a single goal direction.
/// \param[in] direction  goal direction (dim n ≥ 2, non-zero; only its direction matters)
/// \param[in] c_tau      attenuation of the component orthogonal to it, in [0, 1]
/// \param[in] c          admittance
LinearFixture ortho_impedance(const Eigen::VectorXd& direction, double c_tau, double c = 1.0);
LinearFixture ortho_impedance(const Eigen::VectorXd& direction, const Eigen::VectorXd& c_tau,
                              double c = 1.0);

}  // namespace psvf
