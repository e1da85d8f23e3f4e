#pragma once
/// \file positive_span_fixture.hpp
/// The Positive-Span Virtual Fixture law (paper eqs. 2–11):
///   v = φ_Δ + c_τ ⊙ φ_τ,  φ_Δ = D_Δ φ,  φ_τ = φ − φ_Δ,  D_Δ = Δ(ΔᵀΔ)⁺Δᵀ,  Δ = pos_vectors(δ*, φ).
#include <Eigen/Dense>
#include <vector>

#include "psvf/core/status.hpp"

namespace psvf {

/// Tolerances of the greedy selection (DESIGN.md, "Greedy pos_vectors").
struct GreedyTolerances {
  /// A column whose (deflated) length is at most this times its original length,
  /// or whose original length is at most `zero_length`, is skipped.
  double relative_column = 1e-9;
  /// Absolute length at or under which an original column counts as zero (squared lengths are
  /// used, so values below ~1e-154 behave like 1e-154).
  double zero_length = 1e-150;
  /// Selection stops when the largest scalar projection is ≤ this times ‖φ‖.
  double projection = 1e-12;
  /// Selection stops when the residual ‖φ'‖ is ≤ this times ‖φ‖.
  double residual = 1e-12;
};

/// Largest command dimension n a selector, projector or fixture accepts (its workspace holds
/// n × n matrices); checked before allocating.
inline constexpr int kMaxDimension = 1024;
/// Largest capacity (fixture columns m per call) a selector, projector or fixture accepts
/// (its workspace holds a few vectors of this length); checked before allocating.
inline constexpr int kMaxCapacity = 1 << 20;

/// Greedy positive-span vector selection (paper eqs. 6–11) with preallocated workspace.
///
/// Picks, in turn, the column of δ* with the largest scalar projection φ'·d'/‖d'‖, deflates φ'
/// and every remaining column by the picked unit vector, and stops when the largest projection
/// is ≤ 0 (within tolerance), the residual vanishes, or n columns are picked. Projections within
/// 1e-6 (relative) of the largest are a tie, won by the lowest column index. φ_Δ is the
/// projection of φ onto the span of the picked original columns. The result does not change
/// when a column is scaled by a positive factor.
class GreedySelector {
 public:
  /// \param[in] n         command dimension (1 ≤ n ≤ kMaxDimension)
  /// \param[in] capacity  largest number of fixture columns m that select() will take (0 ≤ capacity ≤ kMaxCapacity)
  /// Throws std::invalid_argument on bad sizes. Allocates all workspace here.
  GreedySelector(int n, int capacity, GreedyTolerances tol = {});

  /// Runs the selection. Never allocates, never throws.
  /// \param[in] phi         command φ (dim n)
  /// \param[in] delta_star  fixture vectors δ*, one per column (n × m, m ≤ capacity)
  /// \param[out] phi_delta  projection φ_Δ of φ onto the span of the picked columns (dim n)
  /// \return kOk, or an error status (phi_delta then zero and no columns picked): kBadShape,
  ///         kOverCapacity, kNonFinite (NaN/Inf in φ or δ*, or columns longer than ~1e154)
  Status select(const Eigen::Ref<const Eigen::VectorXd>& phi,
                const Eigen::Ref<const Eigen::MatrixXd>& delta_star,
                Eigen::Ref<Eigen::VectorXd> phi_delta) noexcept;

  /// Number of columns picked by the last select().
  int num_picked() const noexcept { return num_picked_; }
  /// Indices (into δ*) of the picked columns, in pick order; the first num_picked() are valid.
  const std::vector<int>& picked() const noexcept { return picked_; }

  int n() const noexcept { return n_; }
  int capacity() const noexcept { return capacity_; }

  /// For n = 6 a fixed-size implementation is used (on by default); false forces the generic
  /// one (same results; exists so that the benchmark can compare the two).
  void set_fixed_size_fast_path(bool on) noexcept { fast_path_ = on; }

 private:
  template <int N>
  Status run_greedy(const double* phi, const double* delta, Eigen::Index outer_stride, int m) noexcept;
  int n_;
  int capacity_;
  GreedyTolerances tol_;
  Eigen::MatrixXd basis_;       // n × n, orthonormal unit vectors Δ̂ of the picks so far
  Eigen::VectorXd norms0_;      // capacity, squared original column lengths
  Eigen::VectorXd sq_;          // capacity, squared lengths of the deflated columns
  Eigen::VectorXd dot_;         // capacity, φ'·d' (residual · deflated column); −∞ = dropped
  Eigen::VectorXd coeff_;       // capacity, Δ̂_k·d for the latest pick
  Eigen::VectorXd key_;         // capacity, p²/s for selectable columns (p > 0), else −1
  Eigen::VectorXd residual_;    // n, deflated command φ'
  Eigen::VectorXd phi_scaled_;  // n, φ·2^−e when |φ| is outside [1e-100, 1e100]
  Eigen::VectorXd unit_;        // n, candidate deflated column
  std::vector<char> verified_;  // capacity, sq_/dot_ recomputed explicitly in this pick
  std::vector<int> picked_;     // n
  int num_picked_ = 0;
  bool fast_path_ = true;
};

/// Exact Euclidean projection onto the convex cone of the fixture vectors:
/// λ = argmin_{λ ≥ 0} ‖δ*λ − φ‖² (Lawson–Hanson active-set NNLS), φ_Δ = δ*λ.
class ConeProjector {
 public:
  /// \param[in] n         command dimension (≥ 1)
  /// \param[in] capacity  largest number of fixture columns m (0 ≤ capacity ≤ kMaxCapacity)
  ConeProjector(int n, int capacity);

  /// Solves the NNLS. Never allocates, never throws.
  /// Columns of length ≤ 1e-150 are ignored (λ = 0). Stops when g_j = d_j·r ≤ 1e-12·‖d_j‖·‖r‖
  /// for every zero λ_j (r = φ − δ*λ), when ‖r‖ ≤ 1e-15‖φ‖, or when a step stops decreasing ‖r‖;
  /// so λ ≥ 0, g ≤ 0 and λ_j g_j = 0 hold to rounding (KKT conditions).
  /// \param[in] phi         command φ (dim n)
  /// \param[in] delta_star  fixture vectors δ* (n × m, m ≤ capacity)
  /// \param[out] phi_delta  φ_Δ = δ*λ (dim n)
  Status project(const Eigen::Ref<const Eigen::VectorXd>& phi,
                 const Eigen::Ref<const Eigen::MatrixXd>& delta_star,
                 Eigen::Ref<Eigen::VectorXd> phi_delta) noexcept;

  /// Coefficients λ of the last project() (first num_columns() entries valid, all ≥ 0).
  const Eigen::VectorXd& lambda() const noexcept { return lambda_; }
  /// Number m of fixture columns of the last project() (0 after an error status).
  int num_columns() const noexcept { return num_columns_; }
  /// Number of active-set iterations of the last project().
  int iterations() const noexcept { return iterations_; }
  /// Number of columns with λ > 0 after the last project().
  int num_active() const noexcept { return num_passive_; }
  /// Indices of the columns with λ > 0 (first num_active() valid).
  const std::vector<int>& active() const noexcept { return passive_; }

  int n() const noexcept { return n_; }
  int capacity() const noexcept { return capacity_; }

  /// For n = 6 a fixed-size implementation is used (on by default); false forces the generic
  /// one (same results to rounding; exists so that tests and the benchmark can compare the two).
  void set_fixed_size_fast_path(bool on) noexcept { fast_path_ = on; }

 private:
  template <int N>
  Status run_cone(const double* b, const double* delta, Eigen::Index outer_stride, int m,
                  bool& solved) noexcept;
  template <int N>
  bool solve_passive(const double* a, Eigen::Index outer_stride, int m, const double* b) noexcept;
  int n_;
  int capacity_;
  int iterations_ = 0;
  int num_passive_ = 0;
  int num_columns_ = 0;
  int qr_valid_ = 0;            // leading passive columns whose Q, R, Qᵀb are current
  Eigen::VectorXd lambda_;      // capacity
  Eigen::VectorXd colnorm_;     // capacity, column lengths
  Eigen::VectorXd scale_;       // capacity, 1/‖d_j‖ for selectable columns, 0 otherwise
  Eigen::VectorXd grad_;        // capacity, δ*ᵀ(φ − δ*λ), then scaled by 1/‖d_j‖ (0 when passive)
  Eigen::VectorXd z_;           // n (passive least-squares solution)
  Eigen::VectorXd x_;           // n (current passive coefficients)
  Eigen::VectorXd qtb_;         // n
  Eigen::MatrixXd q_;           // n × n  (Gram–Schmidt basis of passive columns)
  Eigen::MatrixXd r_;           // n × n
  Eigen::VectorXd residual_;    // n
  Eigen::VectorXd phi_scaled_;  // n, φ·2^−e when |φ| is outside [1e-100, 1e100]
  std::vector<int> passive_;    // n
  std::vector<char> in_passive_;  // capacity
  bool fast_path_ = true;
};

/// The Positive-Span Virtual Fixture (paper eq. 2): v = φ_Δ + c_τ ⊙ (φ − φ_Δ).
///
/// Construct once with the dimension, c_τ and a capacity for the number of fixture
/// columns; filter() then runs every tick without allocating or throwing.
class PositiveSpanFixture {
 public:
  /// \param[in] n         command dimension (1 ≤ n ≤ kMaxDimension)
  /// \param[in] c_tau     residual attenuation c_τ, scalar applied to all n dims, in [0, 1]
  /// \param[in] method    kGreedy (paper) or kCone (exact)
  /// \param[in] capacity  largest number of fixture columns m per call (0 ≤ capacity ≤ kMaxCapacity)
  /// Throws std::invalid_argument naming the bad argument.
  PositiveSpanFixture(int n, double c_tau, Method method = Method::kGreedy, int capacity = 64);
  /// \param[in] c_tau     per-dimension attenuation (dim n), each entry in [0, 1]
  PositiveSpanFixture(int n, const Eigen::VectorXd& c_tau, Method method = Method::kGreedy,
                      int capacity = 64);

  /// Filters one command. Never allocates, never throws.
  /// \param[in] phi         user command φ (dim n)
  /// \param[in] delta_star  fixture vectors δ* (n × m, 0 ≤ m ≤ capacity)
  /// \param[out] v          filtered command (dim n); zero on any error status
  Status filter(const Eigen::Ref<const Eigen::VectorXd>& phi,
                const Eigen::Ref<const Eigen::MatrixXd>& delta_star,
                Eigen::Ref<Eigen::VectorXd> v) noexcept;

  /// φ_Δ of the last filter() (dim n; zero after an error status).
  const Eigen::VectorXd& last_projection() const noexcept { return phi_delta_; }

  /// Sets c_τ (scalar or dim n, each in [0, 1]); throws std::invalid_argument.
  void set_c_tau(double c_tau);
  void set_c_tau(const Eigen::VectorXd& c_tau);
  const Eigen::VectorXd& c_tau() const noexcept { return c_tau_; }

  int n() const noexcept { return n_; }
  int capacity() const noexcept { return capacity_; }
  Method method() const noexcept { return method_; }
  GreedySelector& greedy() noexcept { return greedy_; }
  ConeProjector& cone() noexcept { return cone_; }

 private:
  int n_;
  int capacity_;
  Method method_;
  Eigen::VectorXd c_tau_;
  Eigen::VectorXd phi_delta_;
  GreedySelector greedy_;
  ConeProjector cone_;
};

}  // namespace psvf
