#pragma once
/// \file goal_posterior.hpp
/// Which goal the user is reaching for: a recursive log-posterior over the goals of a GoalSet.
///
///   d_g(x) = min_i ( ‖p − p_i‖ + rot_scale · angle(q, q_i) ),  angle ∈ [0, π] the total rotation,
///   L_0(g) = log prior(g),   L_t(g) = γ · L_{t−1}(g) − β · (d_g(x_t) − d_g(x_{t−1})),
///   P_t(g) = softmax(L_t)(g).
///
/// With γ = 1 this is the maximum-entropy goal prediction of Dragan & Srinivasa ("A policy-blending
/// formalism for shared control", IJRR 2013) with the distance to the goal as the cost-to-go: the
/// cost of the path so far is the same for every goal and cancels in the softmax. γ < 1 forgets
/// old evidence geometrically, so that a user who changes their mind is followed.
#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <vector>

#include "psvf/core/status.hpp"
#include "psvf/intent/goal_set.hpp"

namespace psvf::intent {

/// Parameters of the recursion (see docs/assist.md for the defaults' reasoning).
struct PosteriorParams {
  /// β [1/m]: evidence per metre of approach. 30: approaching one goal 0.1 m more than another
  /// (the spacing of closely spaced objects) gives odds e³ ≈ 20 : 1 (P ≈ 0.95).
  double beta = 30.0;
  /// γ in [0, 1]: retention of old evidence per update (1: none forgotten).
  double gamma = 1.0;
  /// [m/rad]: weight of rotation in the distance, as in the 6-D fixture vectors (≥ 0).
  double rot_scale = 0.1;
  /// Throws std::invalid_argument naming the bad field and its value.
  void validate() const;
};

class GoalPosterior {
 public:
  /// \param[in] goals   the goals (G ≥ 1)
  /// \param[in] params  β, γ, rot_scale (validated)
  /// \param[in] prior   prior(g) (dim G, each > 0, normalised here); empty = uniform
  /// Allocates all workspace; throws std::invalid_argument naming the bad argument.
  GoalPosterior(GoalSet goals, PosteriorParams params = {}, const Eigen::VectorXd& prior = {});

  /// Sets x_0 = (p, q) and L_0 = log prior. Never allocates, never throws.
  /// \return kNonFinite (state unchanged) on NaN/Inf in p or q, or a zero q.
  Status reset(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) noexcept;
  /// One step of the recursion with the new pose x_t = (p, q) (the first update() without a
  /// reset() resets at that pose). Never allocates, never throws.
  /// \return kNonFinite (state unchanged) on NaN/Inf in p or q, or a zero q.
  Status update(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) noexcept;

  /// d_g(p, q) for every goal into `out` (dim G) and, if given, the index (within goal g) of
  /// the nearest pose into `nearest` (G entries). Never allocates; q must be non-zero.
  void distances(const Eigen::Vector3d& p, const Eigen::Quaterniond& q, double* out,
                 int* nearest = nullptr) const noexcept;

  /// P_t (dim G).
  const Eigen::VectorXd& probs() const noexcept { return probs_; }
  /// log P_t = L_t − log Σ exp L_t (dim G).
  const Eigen::VectorXd& log_probs() const noexcept { return log_probs_; }
  /// L_t as the recursion keeps it (dim G; not normalised).
  const Eigen::VectorXd& log_odds() const noexcept { return log_l_; }
  /// d_g at the last reset()/update() (dim G).
  const Eigen::VectorXd& last_distances() const noexcept { return d_prev_; }
  /// Index into goals().positions() of goal g's nearest pose at the last reset()/update().
  int nearest_pose(int g) const noexcept { return goals_.begin(g) + nearest_[static_cast<size_t>(g)]; }
  /// argmax_g P_t(g) (lowest index on ties).
  int most_likely() const noexcept { return best_; }
  /// max_g P_t(g).
  double confidence() const noexcept { return probs_[best_]; }
  /// Whether reset() (or a first update()) has set x_0.
  bool initialised() const noexcept { return initialised_; }

  const GoalSet& goals() const noexcept { return goals_; }
  const PosteriorParams& params() const noexcept { return params_; }
  int size() const noexcept { return goals_.size(); }

 private:
  void normalise() noexcept;
  GoalSet goals_;
  PosteriorParams params_;
  Eigen::VectorXd log_prior_;  // G
  Eigen::VectorXd log_l_;      // G
  Eigen::VectorXd probs_;      // G
  Eigen::VectorXd log_probs_;  // G
  Eigen::VectorXd d_prev_;     // G
  Eigen::VectorXd d_new_;      // G
  std::vector<int> nearest_;   // G
  int best_ = 0;
  bool initialised_ = false;
};

}  // namespace psvf::intent
