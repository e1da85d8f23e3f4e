// TwistSolver: weighted damped least squares with singularity-dependent damping.
#include "psvf/robot/twist_solver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace psvf {

TwistSolver::TwistSolver(const RobotModel& model, const std::string& frame, const TwistSolverOptions& options)
    : model_(model),
      kin_(model),
      opt_(options),
      frame_(model.frame_index(frame)),
      n_(model.n_joints()),
      J_(6, model.n_joints()),
      JW_(6, model.n_joints()),
      w_(Eigen::VectorXd::Ones(model.n_joints())),
      sqrt_w_(Eigen::VectorXd::Ones(model.n_joints())),
      tmp_n_(model.n_joints()),
      A_(std::min(6, model.n_joints()), std::min(6, model.n_joints())),
      y_(std::min(6, model.n_joints())),
      eig_(std::min(6, model.n_joints())) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(opt_.sigma_threshold)) {
    throw std::invalid_argument("TwistSolver: sigma_threshold must be > 0, got " +
                                std::to_string(opt_.sigma_threshold));
  }
  if (!(std::isfinite(opt_.lambda_max) && opt_.lambda_max >= 0.0)) {
    throw std::invalid_argument("TwistSolver: lambda_max must be >= 0, got " + std::to_string(opt_.lambda_max));
  }
  if (!positive(opt_.limit_margin)) {
    throw std::invalid_argument("TwistSolver: limit_margin must be > 0, got " + std::to_string(opt_.limit_margin));
  }
  if (!(positive(opt_.velocity_fraction) && opt_.velocity_fraction <= 1.0)) {
    throw std::invalid_argument("TwistSolver: velocity_fraction must be in (0, 1], got " +
                                std::to_string(opt_.velocity_fraction));
  }
  J_.setZero();
  JW_.setZero();
}

void TwistSolver::weighted_dls(const Eigen::Matrix<double, 6, 1>& v, Eigen::Ref<Eigen::VectorXd> qd) noexcept {
  sqrt_w_ = w_.cwiseSqrt();
  JW_ = J_ * sqrt_w_.asDiagonal();
  const bool wide = n_ >= 6;
  if (wide) {
    A_.noalias() = JW_ * JW_.transpose();
  } else {
    A_.noalias() = JW_.transpose() * JW_;
  }
  eig_.compute(A_);
  const auto& s = eig_.eigenvalues();  // ascending, = σ_i² of JW
  sigma_min_ = std::sqrt(std::max(s(0), 0.0));
  double lambda2 = 0.0;
  if (sigma_min_ < opt_.sigma_threshold) {
    const double r = sigma_min_ / opt_.sigma_threshold;
    lambda2 = opt_.lambda_max * opt_.lambda_max * (1.0 - r * r);
  }
  lambda_ = std::sqrt(lambda2);
  const auto& U = eig_.eigenvectors();
  if (wide) {
    y_.noalias() = U.transpose() * v;
  } else {
    tmp_n_.noalias() = JW_.transpose() * v;
    y_.noalias() = U.transpose() * tmp_n_;
  }
  for (int i = 0; i < y_.size(); ++i) {
    const double d = std::max(s(i), 0.0) + lambda2;
    y_(i) = d > 1e-12 ? y_(i) / d : 0.0;
  }
  if (wide) {
    // qd = W^½ JWᵀ U y
    Eigen::Matrix<double, 6, 1> u = U * y_;
    qd.noalias() = JW_.transpose() * u;
  } else {
    qd.noalias() = U * y_;
  }
  qd.array() *= sqrt_w_.array();
}

Status TwistSolver::solve(const Eigen::Ref<const Eigen::VectorXd>& twist, const Eigen::Ref<const Eigen::VectorXd>& q,
                          Eigen::Ref<Eigen::VectorXd> qd) noexcept {
  if (qd.size() != n_) return Status::kBadShape;
  qd.setZero();
  if (twist.size() != 6 || q.size() != n_) return Status::kBadShape;
  if (!twist.allFinite() || !q.allFinite()) return Status::kNonFinite;
  kin_.jacobian(q, frame_, J_);
  // The solution is linear in the twist and the limit weights depend only on the signs of qd, so
  // the system is solved for the twist divided by its largest entry and the magnitude is applied
  // with the velocity limit at the end: a finite twist of any size (up to DBL_MAX) gives a finite,
  // limited qd instead of inf * 0 = NaN.
  const double twist_max = twist.cwiseAbs().maxCoeff();
  const Eigen::Matrix<double, 6, 1> v = twist_max > 0.0 ? Eigen::Matrix<double, 6, 1>(twist / twist_max)
                                                        : Eigen::Matrix<double, 6, 1>(twist);
  const double magnitude = twist_max > 0.0 ? twist_max : 1.0;
  w_.setOnes();
  const Eigen::VectorXd& qmin = model_.q_min();
  const Eigen::VectorXd& qmax = model_.q_max();
  const double margin = opt_.limit_margin;
  for (int pass = 0; pass < 3; ++pass) {
    weighted_dls(v, qd);
    bool changed = false;
    for (int i = 0; i < n_; ++i) {
      double d = margin;
      if (qd(i) > 0.0) d = qmax(i) - q(i);
      if (qd(i) < 0.0) d = q(i) - qmin(i);
      if (d < margin) {
        const double r = std::max(d, 0.0) / margin;
        const double wn = r * r;
        if (wn < w_(i) - 1e-12) {
          w_(i) = wn;
          changed = true;
        }
      }
    }
    if (!changed) break;
    if (pass == 2) weighted_dls(v, qd);
  }
  // A joint at (or beyond) its limit never moves further into it.
  for (int i = 0; i < n_; ++i) {
    if ((q(i) >= qmax(i) && qd(i) > 0.0) || (q(i) <= qmin(i) && qd(i) < 0.0)) qd(i) = 0.0;
  }
  // qd holds the solution per unit of `magnitude`; the applied factor is min(magnitude, lim_i / |qd_i|).
  double factor = magnitude;
  for (int i = 0; i < n_; ++i) {
    const double lim = opt_.velocity_fraction * model_.qd_max()(i);
    const double a = std::abs(qd(i));
    if (a * factor > lim) factor = lim / a;
  }
  scale_ = factor / magnitude;
  qd *= factor;
  return Status::kOk;
}

}  // namespace psvf
