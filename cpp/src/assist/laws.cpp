#include "psvf/assist/laws.hpp"

#include <algorithm>
#include <cmath>

#include "psvf/core/fixture_generators.hpp"
#include "psvf/core/rotations.hpp"

namespace psvf::assist {
namespace {
Eigen::Map<const Eigen::Quaterniond> quat_at(const intent::GoalSet& goals, int i) noexcept {
  return Eigen::Map<const Eigen::Quaterniond>(goals.quats().col(i).data());  // x, y, z, w storage
}
Eigen::Vector3d unit_x3() { return Eigen::Vector3d::UnitX(); }
Eigen::VectorXd unit_x6() { return Eigen::VectorXd::Unit(6, 0); }
}  // namespace

// ---------------------------------------------------------------- none
NoAssist::NoAssist(const AssistParams& params, const intent::GoalSet& goals) : AssistLaw("none", params, goals) {}

Status NoAssist::compute(const Vec6& phi, const Eigen::Vector3d&, const Eigen::Quaterniond&,
                         const intent::GoalPosterior&, Vec6& v) noexcept {
  v = phi;
  return Status::kOk;
}

// ---------------------------------------------------------------- psvf, psvf_goal
PositiveSpanLaw::PositiveSpanLaw(bool goal_directed, const AssistParams& params, const intent::GoalSet& goals)
    : AssistLaw(goal_directed ? "psvf_goal" : "psvf", params, goals),
      goal_directed_(goal_directed),
      fixture_(6, goal_directed ? params.c_max : params.c_tau, params.method, std::max(1, goals.total())),
      delta_star_(Eigen::MatrixXd::Zero(6, std::max(1, goals.total()))),
      phi_(Eigen::VectorXd::Zero(6)),
      v_(Eigen::VectorXd::Zero(6)) {}

Status PositiveSpanLaw::compute(const Vec6& phi, const Eigen::Vector3d& p, const Eigen::Quaterniond& q,
                                const intent::GoalPosterior& posterior, Vec6& v) noexcept {
  const intent::GoalSet& goals = posterior.goals();
  const double r = params_.rot_scale;
  int m = 0;
  Status st = Status::kOk;
  if (!goal_directed_) {
    m = goals.total();
    st = fixtures::toward_poses(goals.positions(), goals.quats(), p, q, r, delta_star_.leftCols(m));
    diag_.c_tau = params_.c_tau;
  } else {
    const Eigen::VectorXd& prob = posterior.probs();
    const double cut = params_.rho * posterior.confidence();
    for (int g = 0; g < goals.size() && st == Status::kOk; ++g) {
      if (prob[g] < cut) continue;
      const int b = goals.begin(g), k = goals.count(g);
      st = fixtures::toward_poses(goals.positions().middleCols(b, k), goals.quats().middleCols(b, k), p, q, r,
                                  delta_star_.middleCols(m, k));
      m += k;
    }
    diag_.c_tau = confidence_c_tau(posterior.confidence(), params_);
    diag_.goal = posterior.most_likely();
    fixture_.set_c_tau(diag_.c_tau);  // in [c_min, c_max] ⊂ [0, 1]: cannot throw
  }
  if (st != Status::kOk) return st;
  diag_.columns = m;
  phi_.head<3>() = phi.head<3>();
  phi_.tail<3>() = r * phi.tail<3>();
  st = fixture_.filter(phi_, delta_star_.leftCols(m), v_);
  v.head<3>() = v_.head<3>();
  v.tail<3>() = v_.tail<3>() / r;
  return st;
}

// ---------------------------------------------------------------- line_vf, ortho_impedance
LineLaw::LineLaw(bool ortho, const AssistParams& params, const intent::GoalSet& goals)
    : AssistLaw(ortho ? "ortho_impedance" : "line_vf", params, goals),
      ortho_(ortho),
      line6_(unit_x6(), params.c_tau, params.admittance),
      line3_(unit_x3(), params.c_tau, params.admittance),
      in6_(Eigen::VectorXd::Zero(6)),
      out6_(Eigen::VectorXd::Zero(6)),
      in3_(Eigen::VectorXd::Zero(3)),
      out3_(Eigen::VectorXd::Zero(3)) {}

Status LineLaw::compute(const Vec6& phi, const Eigen::Vector3d& p, const Eigen::Quaterniond& q,
                        const intent::GoalPosterior& posterior, Vec6& v) noexcept {
  const intent::GoalSet& goals = posterior.goals();
  const int g = posterior.most_likely();
  const int i = posterior.nearest_pose(g);
  const Eigen::Vector3d dp = goals.positions().col(i) - p;
  const Eigen::Vector3d dr = orientation_error(quat_at(goals, i), q);
  const double c = params_.admittance;
  diag_.goal = g;
  diag_.c_tau = params_.c_tau;
  if (!ortho_) {
    const double r = params_.rot_scale;
    Eigen::Matrix<double, 6, 1> d;
    d << dp, r * dr;
    in6_.head<3>() = phi.head<3>();
    in6_.tail<3>() = r * phi.tail<3>();
    if (line6_.set_delta(d) == Status::kOk) {
      const Status st = line6_.filter(in6_, out6_);
      if (st != Status::kOk) return st;
    } else {
      out6_ = c * in6_;  // at the pose: no direction to prefer
    }
    v.head<3>() = out6_.head<3>();
    v.tail<3>() = out6_.tail<3>() / r;
    return Status::kOk;
  }
  for (int part = 0; part < 2; ++part) {
    in3_ = phi.segment<3>(3 * part);
    if (line3_.set_delta(part == 0 ? dp : dr) == Status::kOk) {
      const Status st = line3_.filter(in3_, out3_);
      if (st != Status::kOk) return st;
    } else {
      out3_ = c * in3_;
    }
    v.segment<3>(3 * part) = out3_;
  }
  return Status::kOk;
}

// ---------------------------------------------------------------- blend, blend_envelope
BlendLaw::BlendLaw(bool envelope, const AssistParams& params, const intent::GoalSet& goals)
    : AssistLaw(envelope ? "blend_envelope" : "blend", params, goals), envelope_(envelope) {}

Status BlendLaw::compute(const Vec6& phi, const Eigen::Vector3d& p, const Eigen::Quaterniond& q,
                         const intent::GoalPosterior& posterior, Vec6& v) noexcept {
  const intent::GoalSet& goals = posterior.goals();
  const int g = posterior.most_likely();
  const int i = posterior.nearest_pose(g);
  const Vec6 a = autonomous_twist(p, q, goals.positions().col(i), quat_at(goals, i), params_);
  double alpha;
  if (envelope_) {
    const double d = posterior.last_distances()[g];
    alpha = params_.alpha_max * std::clamp((params_.r_out - d) / (params_.r_out - params_.r_in), 0.0, 1.0);
  } else {
    alpha = std::clamp((posterior.confidence() - params_.c0) / (params_.c1 - params_.c0), 0.0, params_.alpha_max);
  }
  diag_.alpha = alpha;
  diag_.goal = g;
  v = alpha * a + (1.0 - alpha) * phi;
  return Status::kOk;
}

// ---------------------------------------------------------------- hindsight
HindsightLaw::HindsightLaw(const AssistParams& params, const intent::GoalSet& goals)
    : AssistLaw("hindsight", params, goals) {}

Status HindsightLaw::compute(const Vec6& phi, const Eigen::Vector3d& p, const Eigen::Quaterniond& q,
                             const intent::GoalPosterior& posterior, Vec6& v) noexcept {
  const intent::GoalSet& goals = posterior.goals();
  v = phi;
  for (int g = 0; g < goals.size(); ++g) {
    const int i = posterior.nearest_pose(g);
    v += params_.kappa * posterior.probs()[g] *
         autonomous_twist(p, q, goals.positions().col(i), quat_at(goals, i), params_);
  }
  return Status::kOk;
}

}  // namespace psvf::assist
