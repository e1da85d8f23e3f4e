#include "psvf/bus/wam_control_node.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "node_util.hpp"

namespace psvf::bus {

using detail::bad_option;
using detail::check_interval;
using detail::check_period;
using detail::ns_to_us;
using detail::run_loop;

namespace {
void check_wam_control_options(const WamControlOptions& o) {
  const std::string w = "WamControlNode";
  check_period(w, o.period);
  // DESIGN.md: no valid command for 100 ms -> hold. The option may tighten the rule, not relax it.
  check_interval(w, "twist_timeout", o.twist_timeout, 0.0, 0.1, false, "s");
  if (!(o.max_twist_age >= 0.0 && std::isfinite(o.max_twist_age)))
    bad_option(w, "max_twist_age must be finite and >= 0 s (0 = not checked)", o.max_twist_age);
  if (!(o.twist_limits.max_linear > 0.0 && std::isfinite(o.twist_limits.max_linear)))
    bad_option(w, "twist_limits.max_linear must be finite and > 0 m/s", o.twist_limits.max_linear);
  if (!(o.twist_limits.max_angular > 0.0 && std::isfinite(o.twist_limits.max_angular)))
    bad_option(w, "twist_limits.max_angular must be finite and > 0 rad/s", o.twist_limits.max_angular);
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(o.workspace_min[i]) || !std::isfinite(o.workspace_max[i]) ||
        !(o.workspace_min[i] < o.workspace_max[i]))
      bad_option(w, "workspace_min[" + std::to_string(i) + "] must be finite and below workspace_max[" +
                        std::to_string(i) + "] = " + std::to_string(o.workspace_max[i]),
                 o.workspace_min[i]);
  }
  if (!(o.joint_margin >= 0.0 && std::isfinite(o.joint_margin)))
    bad_option(w, "joint_margin must be finite and >= 0 rad", o.joint_margin);
  check_interval(w, "velocity_fraction", o.velocity_fraction, 0.0, 1.0, false, "");
  if (!(o.brake_time_constant >= 2.0 * o.period && std::isfinite(o.brake_time_constant)))
    bad_option(w, "brake_time_constant must be finite and >= two control periods (" +
                      std::to_string(2.0 * o.period) + " s)",
               o.brake_time_constant);
  if (!(o.pid_bandwidth_hz > 0.0 && std::isfinite(o.pid_bandwidth_hz)))
    bad_option(w, "pid_bandwidth_hz must be finite and > 0", o.pid_bandwidth_hz);
}
}  // namespace

WamControlNode::ControllerConfig WamControlNode::controller_config(const RobotModel& model,
                                                                  const WamControlOptions& o) {
  ControllerConfig c;
  c.gains = JointPidGains::from_model(model, o.pid_bandwidth_hz);
  c.solver.velocity_fraction = o.velocity_fraction;
  c.pid.dt = o.period;
  c.pid.scheduled_bandwidth_hz = o.pid_bandwidth_hz;  // kp, kd, ki from M(q) every tick
  c.limits.enabled = true;
  c.limits.joint_margin = o.joint_margin;
  c.limits.velocity_fraction = o.velocity_fraction;
  return c;
}

WamControlNode::WamControlNode(Bus& bus, WamControlOptions options)
    : bus_(bus), opt_(std::move(options)),
      status_(bus, opt_.process, 0.2, {channels::kWamCommand, channels::kWamPalm}), estop_auth_(opt_.estop_key) {
  check_wam_control_options(opt_);
  model_ = std::make_unique<RobotModel>(robot_urdf_path(opt_.robot), opt_.frame);
  kin_ = std::make_unique<Kinematics>(*model_);
  palm_index_ = model_->frame_index(opt_.frame);
  const ControllerConfig cc = controller_config(*model_, opt_);
  ctrl_ = std::make_unique<CartesianVelocityController>(*model_, cc.gains, opt_.frame, cc.solver, cc.pid, cc.limits);
  n_ = model_->n_joints();
  q_.setZero(n_);
  qd_.setZero(n_);
  tau_.setZero(n_);
  twist_.setZero(6);
  cmd_.num_joints = n_;
  cmd_.torque.resize(n_);
  cmd_.position_desired.resize(n_);
  cmd_.velocity_desired.resize(n_);

  status_.claim();
  bus_.subscribe<psvf_lcm::joint_state_t>(channels::kWamState, [this](const psvf_lcm::joint_state_t& m, int64_t t) {
    return on_state(m, t);
  });
  bus_.subscribe<psvf_lcm::twist_cmd_t>(channels::kTwist, [this](const psvf_lcm::twist_cmd_t& m, int64_t t) {
    return on_twist(m, t);
  });
  bus_.subscribe<psvf_lcm::estop_t>(channels::kEstop, [this](const psvf_lcm::estop_t& m, int64_t t) {
    return on_estop(m, t);
  });
}

Reject WamControlNode::on_twist(const psvf_lcm::twist_cmd_t& m, int64_t) {
  Reject r = validate(m, opt_.twist_limits);
  if (r != Reject::kNone) return r;
  const int64_t recv_ns = monotonic_ns();
  int64_t valid_from_ns = recv_ns;
  if (opt_.max_twist_age > 0.0) {
    // Sender's clock against ours: a replayed, long-delayed or corrupt twist is not a command.
    const double age_us = double(now_utime()) - double(m.utime);  // in double: any int64 utime is safe
    const double max_us = opt_.max_twist_age * 1e6;
    if (!(std::abs(age_us) <= max_us)) return Reject::kStale;
    if (age_us > 0.0) valid_from_ns = recv_ns - static_cast<int64_t>(age_us * 1e3);  // watchdog from its send time
  }
  for (int i = 0; i < 6; ++i) twist_v_[i] = m.v[i];
  twist_seq_ = m.seq;
  twist_utime_ = m.utime;
  twist_recv_ns_ = valid_from_ns;
  return Reject::kNone;
}

Reject WamControlNode::on_estop(const psvf_lcm::estop_t& m, int64_t) {
  if (m.engaged) {
    if (!estop_) bus_.counters().add("estop.engaged");
    estop_ = true;
  } else if (m.reset) {
    if (Reject r = estop_auth_.check_reset(m, now_utime()); r != Reject::kNone) return r;
    if (!estop_) return Reject::kNone;
    estop_ = false;
    reset_ns_ = monotonic_ns();
    bus_.counters().add("estop.reset");
  }
  return Reject::kNone;
}

Reject WamControlNode::on_state(const psvf_lcm::joint_state_t& m, int64_t) {
  const int64_t recv = monotonic_ns();
  Reject r = validate(m, model_->q_min(), model_->q_max(), model_->qd_max());
  if (r != Reject::kNone) return r;
  // States come from the HAL instance locked on to; another one (a second HAL on the bus) is
  // dropped. The lock moves only when the locked instance has been silent for the state timeout
  // (a HAL restarted after it died).
  if (!hal_locked_ || m.instance_id != hal_instance_) {
    if (hal_locked_ && double(recv - last_state_ns_) * 1e-9 <= kStateTimeout) return Reject::kForeign;
    hal_locked_ = true;
    hal_instance_ = m.instance_id;
    bus_.counters().add("hal.locked");
  }
  if (last_state_ns_ != 0) {
    const double p = ns_to_us(recv - last_state_ns_);
    stats_.period_us.add(p);
    stats_.jitter_us.add(std::abs(p - opt_.period * 1e6));
  }
  last_state_ns_ = recv;
  rate_.tick(recv);
  for (int i = 0; i < n_; ++i) {
    q_[i] = m.position[i];
    qd_[i] = m.velocity[i];
  }

  // Palm pose (published for the fixture and monitors).
  Eigen::Isometry3d pose;
  if (kin_->fk(q_, palm_index_, pose) != Status::kOk) return Reject::kOutOfRange;
  const Eigen::Vector3d p = pose.translation();

  // Mode: e-stop latch, then the twist watchdog (a twist counts only if received after a reset).
  int8_t mode = psvf_lcm::joint_command_t::MODE_HOLD;
  const bool fresh = twist_recv_ns_ > reset_ns_ && double(recv - twist_recv_ns_) * 1e-9 <= opt_.twist_timeout;
  if (estop_) {
    mode = psvf_lcm::joint_command_t::MODE_ESTOP;
  } else if (fresh) {
    mode = psvf_lcm::joint_command_t::MODE_TRACK;
  }
  if (mode != psvf_lcm::joint_command_t::MODE_TRACK && mode_ == psvf_lcm::joint_command_t::MODE_TRACK) {
    braking_ = true;
    bus_.counters().add(mode == psvf_lcm::joint_command_t::MODE_ESTOP ? "mode.estop" : "mode.hold_timeout");
  }
  if (mode == psvf_lcm::joint_command_t::MODE_TRACK) braking_ = false;
  if (braking_ && qd_.cwiseAbs().maxCoeff() < 0.01) {
    braking_ = false;  // at rest: hold here
    ctrl_->hold(q_);
  }
  mode_ = mode;

  twist_.setZero();
  if (mode == psvf_lcm::joint_command_t::MODE_TRACK) {
    twist_ = twist_v_;
    // Workspace box: no linear motion out through a face the palm is on or beyond.
    for (int i = 0; i < 3; ++i) {
      if ((p[i] <= opt_.workspace_min[i] && twist_[i] < 0.0) || (p[i] >= opt_.workspace_max[i] && twist_[i] > 0.0)) {
        twist_[i] = 0.0;
        bus_.counters().add("limit.workspace");
      }
    }
  }
  // The control law is CartesianVelocityController's: twist solver, joint velocity limit and
  // margins, inertia-scheduled PID (tracking) or its brake (stopping).
  if (braking_) {
    ctrl_->brake(q_, qd_, opt_.brake_time_constant, tau_);
  } else {
    ctrl_->update(twist_, q_, qd_, tau_);
    if (ctrl_->velocity_limited()) bus_.counters().add("limit.joint_velocity");
    if (ctrl_->position_limited()) bus_.counters().add("limit.joint_position");
  }
  if (ctrl_->pid().saturated().any()) bus_.counters().add("limit.torque");
  const Eigen::VectorXd& tau_max = model_->tau_max();
  for (int i = 0; i < n_; ++i) tau_[i] = std::clamp(tau_[i], -tau_max[i], tau_max[i]);  // (already clipped)
  if (!all_finite(tau_)) {  // never send a non-finite command; the HAL's watchdog holds
    bus_.counters().add("fault.non_finite_output");
    ctrl_->hold(q_);
    return Reject::kNone;
  }

  cmd_.utime = now_utime();
  cmd_.seq = ++seq_;
  cmd_.state_utime = m.utime;
  cmd_.state_seq = m.seq;
  cmd_.mode = mode;
  cmd_.twist_seq = mode == psvf_lcm::joint_command_t::MODE_TRACK ? twist_seq_ : -1;
  cmd_.twist_utime = mode == psvf_lcm::joint_command_t::MODE_TRACK ? twist_utime_ : 0;
  const Eigen::VectorXd& sp = ctrl_->pid().setpoint();
  const Eigen::VectorXd& vr = ctrl_->pid().velocity_setpoint();
  for (int i = 0; i < n_; ++i) {
    cmd_.torque[i] = tau_[i];
    cmd_.position_desired[i] = std::isfinite(sp[i]) ? sp[i] : q_[i];
    cmd_.velocity_desired[i] = (mode == psvf_lcm::joint_command_t::MODE_TRACK && std::isfinite(vr[i])) ? vr[i] : 0.0;
  }
  bus_.publish(channels::kWamCommand, cmd_);
  const int64_t sent = monotonic_ns();
  stats_.latency_us.add(ns_to_us(sent - recv));
  if (mode == psvf_lcm::joint_command_t::MODE_TRACK && twist_seq_ != last_used_twist_seq_) {
    stats_.twist_latency_us.add(double(cmd_.utime - twist_utime_));
    last_used_twist_seq_ = twist_seq_;
  }

  palm_.utime = m.utime;
  palm_.seq = m.seq;
  for (int i = 0; i < 3; ++i) palm_.position[i] = p[i];
  Eigen::Quaterniond qq(pose.rotation());
  qq.normalize();
  palm_.orientation[0] = qq.x();
  palm_.orientation[1] = qq.y();
  palm_.orientation[2] = qq.z();
  palm_.orientation[3] = qq.w();
  bus_.publish(channels::kWamPalm, palm_);
  return Reject::kNone;
}

void WamControlNode::run(double max_seconds) {
  run_loop(status_, stop_, max_seconds, [this] {
    bus_.handle_until(monotonic_ns() + 20'000'000);
    const int64_t now = monotonic_ns();
    faults_.clear();
    if (estop_) faults_.push_back("e-stop latched");
    if (last_state_ns_ == 0 || double(now - last_state_ns_) * 1e-9 > kStateTimeout) faults_.push_back("no joint state");
    // Healthy = running and able to control; holding for lack of a twist is normal.
    int8_t st = faults_.empty() ? psvf_lcm::status_t::HEALTHY : psvf_lcm::status_t::DEGRADED;
    status_.maybe_publish(st, rate_.rate(), faults_);
    return now;
  });
  status_.maybe_publish(psvf_lcm::status_t::STOPPING, rate_.rate(), {}, true);
  stats_.write_json(opt_.stats_file, bus_.counters(), opt_.period * 1e6);
}

}  // namespace psvf::bus
