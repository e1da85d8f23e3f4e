// JointPid: joint PID with integrated setpoint, anti-windup, torque limits and gravity compensation.
#include "psvf/robot/joint_pid.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>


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
  constexpr int kSamples = 65;
  Eigen::MatrixXd diag(n, kSamples);
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int s = 0; s < kSamples; ++s) {
    for (int i = 0; i < n; ++i) {
      double lo = model.q_min()(i), hi = model.q_max()(i);
      if (!std::isfinite(lo) || !std::isfinite(hi)) {
        lo = -M_PI;
        hi = M_PI;
      }
      q(i) = lo + (hi - lo) * u(rng);
    }
    dyn.JntToMass(q, M);
    for (int i = 0; i < n; ++i) diag(i, s) = M(i, i) + model.armature()(i);
  }
  Eigen::VectorXd inertia(n);
  for (int i = 0; i < n; ++i) {
    std::vector<double> row(kSamples);
    for (int s = 0; s < kSamples; ++s) row[s] = diag(i, s);
    std::nth_element(row.begin(), row.begin() + kSamples / 2, row.end());
    inertia(i) = std::max(row[kSamples / 2], 1e-6);
  }
  const double w = 2.0 * M_PI * bandwidth_hz;
  JointPidGains g;
  g.kp = inertia * w * w;
  g.kd = inertia * (2.0 * damping_ratio * w);
  g.ki = g.kp * (w / 10.0);
  g.i_limit = model.tau_max() * 0.1;
  return g;
}

JointPid::JointPid(const RobotModel& model, const JointPidGains& gains, const JointPidOptions& options)
    : model_(model),
      opt_(options),
      n_(model.n_joints()),
      rne_(model.chain(), options.gravity_compensation
                              ? KDL::Vector(options.gravity.x(), options.gravity.y(), options.gravity.z())
                              : KDL::Vector::Zero()),
      rne_gravity_(model.chain(), KDL::Vector(options.gravity.x(), options.gravity.y(), options.gravity.z())),
      kq_(model.n_joints()),
      kqd_(model.n_joints()),
      kqdd_(model.n_joints()),
      kzero_(model.n_joints()),
      kout_(model.n_joints()),
      wrenches_(model.chain().getNrOfSegments(), KDL::Wrench::Zero()),
      dyn_(model.chain(), KDL::Vector(options.gravity.x(), options.gravity.y(), options.gravity.z())),
      q_ref_(Eigen::VectorXd::Zero(model.n_joints())),
      qd_ref_(Eigen::VectorXd::Zero(model.n_joints())),
      qdd_ref_(Eigen::VectorXd::Zero(model.n_joints())),
      integral_(Eigen::VectorXd::Zero(model.n_joints())),
      g_(Eigen::VectorXd::Zero(model.n_joints())),
      saturated_(Eigen::Array<bool, Eigen::Dynamic, 1>::Constant(model.n_joints(), false)) {
  mass_.resize(model.n_joints());
  mass_.data.setZero();
  if (!(std::isfinite(opt_.dt) && opt_.dt > 0.0)) {
    throw std::invalid_argument("JointPid: dt must be > 0 s, got " + std::to_string(opt_.dt));
  }
  if (!opt_.gravity.allFinite()) throw std::invalid_argument("JointPid: gravity must be finite");
  if (!(std::isfinite(opt_.reference_time_constant) && opt_.reference_time_constant >= 0.0)) {
    throw std::invalid_argument("JointPid: reference_time_constant must be >= 0 s, got " +
                                std::to_string(opt_.reference_time_constant));
  }
  if (!(std::isfinite(opt_.friction_velocity) && opt_.friction_velocity > 0.0)) {
    throw std::invalid_argument("JointPid: friction_velocity must be > 0 rad/s, got " +
                                std::to_string(opt_.friction_velocity));
  }
  if (!(std::isfinite(opt_.max_tracking_error) && opt_.max_tracking_error > 0.0)) {
    throw std::invalid_argument("JointPid: max_tracking_error must be > 0 rad, got " +
                                std::to_string(opt_.max_tracking_error));
  }
  if (!(std::isfinite(opt_.scheduled_bandwidth_hz) && opt_.scheduled_bandwidth_hz >= 0.0)) {
    throw std::invalid_argument("JointPid: scheduled_bandwidth_hz must be >= 0 Hz (0 = off), got " +
                                std::to_string(opt_.scheduled_bandwidth_hz));
  }
  if (!(std::isfinite(opt_.scheduled_damping_ratio) && opt_.scheduled_damping_ratio > 0.0)) {
    throw std::invalid_argument("JointPid: scheduled_damping_ratio must be > 0, got " +
                                std::to_string(opt_.scheduled_damping_ratio));
  }
  set_gains(gains);
}

bool JointPid::schedule(const Eigen::Ref<const Eigen::VectorXd>& q) noexcept {
  kq_.data = q;
  if (dyn_.JntToMass(kq_, mass_) < 0) return false;
  mass_.data.diagonal() += model_.armature();  // reflected rotor inertia, as ArmSim has it
  if (opt_.scheduled_bandwidth_hz <= 0.0) return true;
  const double w = 2.0 * M_PI * opt_.scheduled_bandwidth_hz;
  const double zeta = opt_.scheduled_damping_ratio;
  for (int i = 0; i < n_; ++i) {
    const double I = mass_.data(i, i);
    if (!(std::isfinite(I) && I > 0.0)) return true;  // keep the previous gains
  }
  for (int i = 0; i < n_; ++i) {
    const double I = mass_.data(i, i);
    gains_.kp(i) = I * (w * w);
    gains_.kd(i) = I * (2.0 * zeta * w);
    gains_.ki(i) = gains_.kp(i) * (w / 10.0);
  }
  return true;
}

Status JointPid::hold(const Eigen::Ref<const Eigen::VectorXd>& q) noexcept {
  if (q.size() != n_) return Status::kBadShape;
  if (!q.allFinite()) return Status::kNonFinite;
  q_ref_ = q.cwiseMax(model_.q_min()).cwiseMin(model_.q_max());
  qd_ref_.setZero();
  qdd_ref_.setZero();
  integral_.setZero();
  started_ = true;
  return Status::kOk;
}

Status JointPid::brake(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                       double T, Eigen::Ref<Eigen::VectorXd> tau) noexcept {
  if (tau.size() != n_) return Status::kBadShape;
  tau.setZero();
  if (q.size() != n_ || qd.size() != n_) return Status::kBadShape;
  if (!q.allFinite() || !qd.allFinite() || !(std::isfinite(T) && T > 0.0)) return Status::kNonFinite;
  schedule(q);
  kq_.data = q;
  rne_gravity_.CartToJnt(kq_, kzero_, kzero_, wrenches_, kout_);
  g_ = kout_.data;
  tau.noalias() = mass_.data * qd;
  tau = g_ - tau / T;
  const Eigen::VectorXd& tmax = model_.tau_max();
  for (int i = 0; i < n_; ++i) {
    saturated_(i) = std::abs(tau(i)) > tmax(i);
    tau(i) = std::clamp(tau(i), -tmax(i), tmax(i));
  }
  hold(q);
  return Status::kOk;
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
  qdd_ref_.setZero();
  integral_.setZero();
  started_ = true;
}

Status JointPid::gravity_torque(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> g) noexcept {
  if (g.size() != n_) return Status::kBadShape;
  g.setZero();
  if (q.size() != n_) return Status::kBadShape;
  if (!q.allFinite()) return Status::kNonFinite;
  kq_.data = q;
  rne_gravity_.CartToJnt(kq_, kzero_, kzero_, wrenches_, kout_);
  g = kout_.data;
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
    qd_ref_.setZero();
    integral_.setZero();
    started_ = true;
  }
  if (opt_.scheduled_bandwidth_hz > 0.0) schedule(q);
  const double dt = opt_.dt;
  const double alpha = dt / (opt_.reference_time_constant + dt);
  const Eigen::VectorXd& qmin = model_.q_min();
  const Eigen::VectorXd& qmax = model_.q_max();
  // 1. reference: filtered velocity, its acceleration, integrated and limited position
  for (int i = 0; i < n_; ++i) {
    const double cmd = cmd_ok ? qd_cmd(i) : 0.0;
    double v = qd_ref_(i) + alpha * (cmd - qd_ref_(i));
    double r = q_ref_(i) + v * dt;
    if (r >= qmax(i)) {
      r = qmax(i);
      if (v > 0.0) v = 0.0;
    } else if (r <= qmin(i)) {
      r = qmin(i);
      if (v < 0.0) v = 0.0;
    }
    // Do not let the setpoint run away from a blocked or lagging arm.
    r = std::clamp(r, q(i) - opt_.max_tracking_error, q(i) + opt_.max_tracking_error);
    qdd_ref_(i) = opt_.reference_time_constant > 0.0 ? (v - qd_ref_(i)) / dt : 0.0;
    q_ref_(i) = r;
    qd_ref_(i) = v;
  }
  // 2. model torque: gravity, plus inverse dynamics of the reference
  kq_.data = q;
  if (opt_.feedforward) {
    kqd_.data = qd_ref_;
    kqdd_.data = qdd_ref_;
    rne_.CartToJnt(kq_, kqd_, kqdd_, wrenches_, kout_);
    g_ = kout_.data;
    g_.array() += model_.armature().array() * qdd_ref_.array();
    if (opt_.friction_feedforward) {
      for (int i = 0; i < n_; ++i) {
        g_(i) += model_.damping()(i) * qd_ref_(i) +
                 model_.friction()(i) * std::tanh(qd_ref_(i) / opt_.friction_velocity);
      }
    }
  } else if (opt_.gravity_compensation) {
    rne_.CartToJnt(kq_, kzero_, kzero_, wrenches_, kout_);
    g_ = kout_.data;
  } else {
    g_.setZero();
  }
  // 3. PID with conditional integration and torque limits
  const Eigen::VectorXd& tmax = model_.tau_max();
  for (int i = 0; i < n_; ++i) {
    const double e = q_ref_(i) - q(i);
    const double ed = qd_ref_(i) - qd(i);
    const double ilim = gains_.i_limit(i);
    const double i_new = std::clamp(integral_(i) + gains_.ki(i) * e * dt, -ilim, ilim);
    const double t = g_(i) + gains_.kp(i) * e + gains_.kd(i) * ed + i_new;
    const bool sat_hi = t > tmax(i), sat_lo = t < -tmax(i);
    saturated_(i) = sat_hi || sat_lo;
    // Conditional integration: keep the new integral unless it pushes further into saturation.
    if (!((sat_hi && e > 0.0) || (sat_lo && e < 0.0))) integral_(i) = i_new;
    tau(i) = std::clamp(t, -tmax(i), tmax(i));
  }
  return cmd_ok ? Status::kOk : Status::kNonFinite;
}

}  // namespace psvf
