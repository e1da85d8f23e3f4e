// JointPid: joint PID with integrated setpoint, anti-windup, torque limits and gravity compensation.
#include "psvf/joint_pid.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include <kdl/jntspaceinertiamatrix.hpp>

namespace psvf {
namespace {

void check_gain(const Eigen::VectorXd& v, int n, const char* name) {
  if (v.size() != n) {
    throw std::invalid_argument(std::string("JointPid: gain ") + name + " must have " + std::to_string(n) +
                                " entries, got " + std::to_string(v.size()));
  }
  if (!v.allFinite() || (v.array() < 0.0).any()) {
    throw std::invalid_argument(std::string("JointPid: gain ") + name + " must be finite and >= 0");
  }
}

}  // namespace

JointPidGains JointPidGains::from_model(const RobotModel& model, double bandwidth_hz, double damping_ratio) {
  if (!(std::isfinite(bandwidth_hz) && bandwidth_hz > 0.0)) {
    throw std::invalid_argument("JointPidGains::from_model: bandwidth_hz must be > 0, got " +
                                std::to_string(bandwidth_hz));
  }
  if (!(std::isfinite(damping_ratio) && damping_ratio > 0.0)) {
    throw std::invalid_argument("JointPidGains::from_model: damping_ratio must be > 0, got " +
                                std::to_string(damping_ratio));
  }
  const int n = model.n_joints();
  KDL::ChainDynParam dyn(model.chain(), KDL::Vector(0, 0, -9.81));
  KDL::JntArray q(n);
  KDL::JntSpaceInertiaMatrix M(n);
  Eigen::VectorXd inertia = Eigen::VectorXd::Constant(n, 1e-6);
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int s = 0; s < 64; ++s) {
    for (int i = 0; i < n; ++i) {
      double lo = model.q_min()(i), hi = model.q_max()(i);
      if (!std::isfinite(lo) || !std::isfinite(hi)) {
        lo = -M_PI;
        hi = M_PI;
      }
      q(i) = s == 0 ? std::clamp(0.0, lo, hi) : lo + (hi - lo) * u(rng);
    }
    dyn.JntToMass(q, M);
    for (int i = 0; i < n; ++i) inertia(i) = std::max(inertia(i), M(i, i));
  }
  const double w = 2.0 * M_PI * bandwidth_hz;
  JointPidGains g;
  g.kp = inertia * w * w;
  g.kd = inertia * (2.0 * damping_ratio * w);
  g.ki = g.kp * (w / 10.0);
  g.i_limit = model.tau_max() * 0.1;
  return g;
}

JointPid::JointPid(const RobotModel& model, const JointPidGains& gains, double dt, bool gravity_compensation,
                   const Eigen::Vector3d& gravity)
    : model_(model),
      dt_(dt),
      gravity_compensation_(gravity_compensation),
      n_(model.n_joints()),
      dyn_(model.chain(), KDL::Vector(gravity.x(), gravity.y(), gravity.z())),
      kq_(model.n_joints()),
      kg_(model.n_joints()),
      q_ref_(Eigen::VectorXd::Zero(model.n_joints())),
      qd_ref_(Eigen::VectorXd::Zero(model.n_joints())),
      integral_(Eigen::VectorXd::Zero(model.n_joints())),
      g_(Eigen::VectorXd::Zero(model.n_joints())),
      saturated_(Eigen::Array<bool, Eigen::Dynamic, 1>::Constant(model.n_joints(), false)) {
  if (!(std::isfinite(dt) && dt > 0.0)) {
    throw std::invalid_argument("JointPid: dt must be > 0 s, got " + std::to_string(dt));
  }
  if (!gravity.allFinite()) throw std::invalid_argument("JointPid: gravity must be finite");
  set_gains(gains);
}

void JointPid::set_gains(const JointPidGains& gains) {
  check_gain(gains.kp, n_, "kp");
  check_gain(gains.ki, n_, "ki");
  check_gain(gains.kd, n_, "kd");
  check_gain(gains.i_limit, n_, "i_limit");
  gains_ = gains;
}

void JointPid::reset(const Eigen::Ref<const Eigen::VectorXd>& q) {
  model_.check_joint_vector(q, "q");
  q_ref_ = q.cwiseMax(model_.q_min()).cwiseMin(model_.q_max());
  qd_ref_.setZero();
  integral_.setZero();
  started_ = true;
}

Status JointPid::gravity_torque(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> g) noexcept {
  if (g.size() != n_) return Status::kBadShape;
  g.setZero();
  if (q.size() != n_) return Status::kBadShape;
  if (!q.allFinite()) return Status::kNonFinite;
  kq_.data = q;
  dyn_.JntToGravity(kq_, kg_);
  g = kg_.data;
  return Status::kOk;
}

Status JointPid::update(const Eigen::Ref<const Eigen::VectorXd>& qd_cmd, const Eigen::Ref<const Eigen::VectorXd>& q,
                        const Eigen::Ref<const Eigen::VectorXd>& qd, Eigen::Ref<Eigen::VectorXd> tau) noexcept {
  if (tau.size() != n_) return Status::kBadShape;
  tau.setZero();
  if (qd_cmd.size() != n_ || q.size() != n_ || qd.size() != n_) return Status::kBadShape;
  if (!q.allFinite() || !qd.allFinite()) return Status::kNonFinite;
  const bool cmd_ok = qd_cmd.allFinite();
  if (!started_) {
    q_ref_ = q.cwiseMax(model_.q_min()).cwiseMin(model_.q_max());
    integral_.setZero();
    started_ = true;
  }
  if (gravity_compensation_) {
    kq_.data = q;
    dyn_.JntToGravity(kq_, kg_);
    g_ = kg_.data;
  } else {
    g_.setZero();
  }
  const Eigen::VectorXd& qmin = model_.q_min();
  const Eigen::VectorXd& qmax = model_.q_max();
  const Eigen::VectorXd& tmax = model_.tau_max();
  for (int i = 0; i < n_; ++i) {
    double v = cmd_ok ? qd_cmd(i) : 0.0;
    double r = q_ref_(i) + v * dt_;
    if (r >= qmax(i)) {
      r = qmax(i);
      if (v > 0.0) v = 0.0;
    } else if (r <= qmin(i)) {
      r = qmin(i);
      if (v < 0.0) v = 0.0;
    }
    // Do not let the setpoint run away from a blocked or lagging arm.
    r = std::clamp(r, q(i) - max_tracking_error, q(i) + max_tracking_error);
    q_ref_(i) = r;
    qd_ref_(i) = v;
    const double e = r - q(i);
    const double ed = v - qd(i);
    const double ilim = gains_.i_limit(i);
    const double i_new = std::clamp(integral_(i) + gains_.ki(i) * e * dt_, -ilim, ilim);
    double t = g_(i) + gains_.kp(i) * e + gains_.kd(i) * ed + i_new;
    const bool sat_hi = t > tmax(i), sat_lo = t < -tmax(i);
    saturated_(i) = sat_hi || sat_lo;
    // Conditional integration: keep the new integral unless it pushes further into saturation.
    if (!((sat_hi && e > 0.0) || (sat_lo && e < 0.0))) integral_(i) = i_new;
    tau(i) = std::clamp(t, -tmax(i), tmax(i));
  }
  return cmd_ok ? Status::kOk : Status::kNonFinite;
}

}  // namespace psvf
