#include "psvf/bus/nodes.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "psvf/fixture_generators.hpp"

namespace psvf::bus {

namespace {
double ns_to_us(int64_t ns) { return double(ns) * 1e-3; }

[[noreturn]] void bad_option(const std::string& who, const std::string& what, double value) {
  std::ostringstream os;
  os << who << ": " << what << ", got " << value;
  throw std::invalid_argument(os.str());
}

void check_wam_control_options(const WamControlOptions& o) {
  const std::string w = "WamControlNode";
  if (!(o.period > 0.0 && o.period <= 0.1)) bad_option(w, "period must be in (0, 0.1] s", o.period);
  // DESIGN.md: no valid command for 100 ms -> hold. The option may tighten the rule, not relax it.
  if (!(o.twist_timeout > 0.0 && o.twist_timeout <= 0.1))
    bad_option(w, "twist_timeout must be in (0, 0.1] s", o.twist_timeout);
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
  if (!(o.velocity_fraction > 0.0 && o.velocity_fraction <= 1.0))
    bad_option(w, "velocity_fraction must be in (0, 1]", o.velocity_fraction);
  if (!(o.brake_time_constant >= 2.0 * o.period && std::isfinite(o.brake_time_constant)))
    bad_option(w, "brake_time_constant must be finite and >= two control periods (" +
                      std::to_string(2.0 * o.period) + " s)",
               o.brake_time_constant);
  if (!(o.pid_bandwidth_hz > 0.0 && std::isfinite(o.pid_bandwidth_hz)))
    bad_option(w, "pid_bandwidth_hz must be finite and > 0", o.pid_bandwidth_hz);
}

void check_hal_options(const HalOptions& o) {
  const std::string w = "HalNode";
  if (!(o.period > 0.0 && o.period <= 0.1)) bad_option(w, "period must be in (0, 0.1] s", o.period);
  // The device keeps a late joint command at most this long, then holds by itself.
  if (!(o.command_timeout >= 0.0 && o.command_timeout <= 0.1))
    bad_option(w, "command_timeout must be in [0, 0.1] s", o.command_timeout);
}

void write_stat(std::ostream& os, const char* name, const SampleStats& s, bool comma) {
  os << "  \"" << name << "\": {\"count\": " << s.size();
  if (s.size() > 0) {
    os << std::setprecision(6) << ", \"p50\": " << s.percentile(50) << ", \"p99\": " << s.percentile(99)
       << ", \"p999\": " << s.percentile(99.9) << ", \"max\": " << s.max() << ", \"mean\": " << s.mean();
  }
  os << "}" << (comma ? ",\n" : "\n");
}
}  // namespace

void LoopStats::write_json(const std::string& path, const Counters& counters, double nominal_period_us) const {
  if (path.empty()) return;
  std::ofstream os(path);
  os << "{\n  \"nominal_period_us\": " << nominal_period_us << ",\n";
  write_stat(os, "period_us", period_us, true);
  write_stat(os, "jitter_us", jitter_us, true);
  write_stat(os, "latency_us", latency_us, true);
  write_stat(os, "twist_latency_us", twist_latency_us, true);
  os << "  \"counters\": {";
  bool first = true;
  for (const auto& [k, v] : counters.all()) {
    os << (first ? "" : ", ") << "\"" << k << "\": " << v;
    first = false;
  }
  os << "}\n}\n";
}

// ====================================================================== HAL

HalNode::HalNode(Bus& bus, std::unique_ptr<hal::ArmDevice> arm, std::unique_ptr<hal::TargetPositioner> positioner,
                 std::unique_ptr<hal::InputDevice> input, HalOptions options)
    : bus_(bus), arm_(std::move(arm)), positioner_(std::move(positioner)), input_(std::move(input)),
      opt_(std::move(options)), status_(bus, opt_.process) {
  check_hal_options(opt_);
  if (arm_) {
    const int n = arm_->num_joints();
    tau_ = Eigen::VectorXd::Zero(n);
    arm_state_.position.resize(n);
    arm_state_.velocity.resize(n);
    arm_state_.effort.resize(n);
    state_msg_.num_joints = n;
    state_msg_.position.resize(n);
    state_msg_.velocity.resize(n);
    state_msg_.effort.resize(n);
    bus_.subscribe<psvf_lcm::joint_command_t>(
        channels::kWamCommand, [this](const psvf_lcm::joint_command_t& m, int64_t) {
          Reject r = validate(m, arm_->limits().tau_max);
          if (r != Reject::kNone) return r;
          // A command answers one of the states published in the last command_timeout; any other
          // (a log replayed onto the bus, a controller from before a restart) is not applied, not
          // even as a late command.
          const int64_t max_lag = 1 + static_cast<int64_t>(std::ceil(opt_.command_timeout / opt_.period));
          if (m.state_seq > seq_ || m.state_seq < seq_ - max_lag) return Reject::kStale;
          const int64_t now = monotonic_ns();
          for (int i = 0; i < tau_.size(); ++i) tau_[i] = m.torque[i];
          tau_recv_ns_ = now;
          if (m.state_seq == seq_ && !advanced_) {
            // The answer to the state just published: apply it at once, as the WAM's own
            // loop does within its period.
            stats_.latency_us.add(ns_to_us(now - state_pub_ns_));
            if (!estop_) {
              arm_->command_torque(tau_);
              holding_ = false;
              arm_->advance(opt_.period);
              advanced_ = true;
            }
          }
          return Reject::kNone;
        });
  }
  if (positioner_) {
    bus_.subscribe<psvf_lcm::pose_t>(channels::kDensoCommand, [this](const psvf_lcm::pose_t& m, int64_t) {
      Reject r = validate(m);
      if (r != Reject::kNone) return r;
      if (estop_) return Reject::kNone;
      Eigen::Vector3d p(m.position[0], m.position[1], m.position[2]);
      Eigen::Quaterniond q(m.orientation[3], m.orientation[0], m.orientation[1], m.orientation[2]);
      if (positioner_->command_pose(p, q.normalized()) != Status::kOk) {
        bus_.counters().add("denso.unreachable");
        return Reject::kOutOfRange;
      }
      return Reject::kNone;
    });
  }
  bus_.subscribe<psvf_lcm::estop_t>(channels::kEstop, [this](const psvf_lcm::estop_t& m, int64_t) {
    if (m.engaged) {
      if (!estop_) bus_.counters().add("estop.engaged");
      estop_ = true;
      if (positioner_) positioner_->stop();
    } else if (m.reset) {
      estop_ = false;
    }
    return Reject::kNone;
  });
}

void HalNode::tick() {
  const int64_t now = monotonic_ns();
  if (last_tick_ns_ != 0) {
    const double p = ns_to_us(now - last_tick_ns_);
    stats_.period_us.add(p);
    stats_.jitter_us.add(std::abs(p - opt_.period * 1e6));
  }
  last_tick_ns_ = now;
  rate_.tick(now);
  const int64_t utime = now_utime();
  faults_.clear();

  if (arm_) {
    if (!advanced_) {
      // No answer to the last state within the period: keep the latest command while it is
      // recent, else the device holds by itself.
      const bool fresh = tau_recv_ns_ >= 0 && double(now - tau_recv_ns_) * 1e-9 <= opt_.command_timeout;
      if (fresh && !estop_) {
        bus_.counters().add("arm.late_command");
        arm_->command_torque(tau_);
        holding_ = false;
      } else {
        if (!holding_) bus_.counters().add(estop_ ? "arm.hold_estop" : "arm.hold_watchdog");
        arm_->hold();
        holding_ = true;
      }
      arm_->advance(opt_.period);
    }
    if (holding_) faults_.push_back(estop_ ? "e-stop latched: arm held" : "no joint command: arm held by the device");
    advanced_ = false;
    arm_->read(arm_state_);
    ++seq_;
    state_msg_.utime = now_utime();
    state_msg_.seq = seq_;
    for (int i = 0; i < arm_state_.position.size(); ++i) {
      state_msg_.position[i] = arm_state_.position[i];
      state_msg_.velocity[i] = arm_state_.velocity[i];
      state_msg_.effort[i] = arm_state_.effort[i];
    }
    state_pub_ns_ = monotonic_ns();
    bus_.publish(channels::kWamState, state_msg_);
  }

  if (positioner_) {
    positioner_->advance(opt_.period);
    if (seq_ % std::max(1, opt_.positioner_decimation) == 0) {
      Eigen::Vector3d p;
      Eigen::Quaterniond q;
      positioner_->target_pose(p, q);
      psvf_lcm::pose_t pose;
      pose.utime = utime;
      pose.seq = seq_;
      for (int i = 0; i < 3; ++i) pose.position[i] = p[i];
      pose.orientation[0] = q.x();
      pose.orientation[1] = q.y();
      pose.orientation[2] = q.z();
      pose.orientation[3] = q.w();
      bus_.publish(channels::kTargetPose, pose);
      positioner_->read(pos_state_);
      psvf_lcm::joint_state_t js;
      js.utime = utime;
      js.seq = seq_;
      js.num_joints = static_cast<int32_t>(pos_state_.position.size());
      js.position.assign(pos_state_.position.data(), pos_state_.position.data() + js.num_joints);
      js.velocity.assign(pos_state_.velocity.data(), pos_state_.velocity.data() + js.num_joints);
      js.effort.assign(pos_state_.effort.data(), pos_state_.effort.data() + js.num_joints);
      bus_.publish(channels::kDensoState, js);
    }
    if (!arm_) ++seq_;
  }

  if (input_) {
    // A device that reports only changes (evdev) is republished at 100 Hz with its last
    // sample, so a steadily held stick keeps commanding.
    const bool fresh_sample = input_->poll(utime, sample_);
    if (fresh_sample) have_sample_ = true;
    if (have_sample_ && (fresh_sample || now - input_pub_ns_ >= 10'000'000)) {
      input_pub_ns_ = now;
      psvf_lcm::gamepad_t g;
      g.utime = utime;
      g.seq = ++input_seq_;
      g.num_axes = static_cast<int32_t>(sample_.axes.size());
      g.axes = sample_.axes;
      g.num_buttons = static_cast<int32_t>(sample_.buttons.size());
      g.buttons.assign(sample_.buttons.begin(), sample_.buttons.end());
      g.device = input_->name();
      bus_.publish(channels::kGamepad, g);
    }
    if (!input_->ok()) faults_.push_back("input device " + input_->name() + " ended or unplugged");
  }

  int8_t state = faults_.empty() ? psvf_lcm::status_t::HEALTHY : psvf_lcm::status_t::DEGRADED;
  status_.maybe_publish(state, rate_.rate(), faults_);
}

void HalNode::run(double max_seconds) {
  const int64_t period = static_cast<int64_t>(opt_.period * 1e9);
  const int64_t start = monotonic_ns();
  int64_t next = start;
  status_.maybe_publish(psvf_lcm::status_t::STARTING, 0.0, {}, true);
  while (!stop_requested() && !stop_) {
    next += period;
    bus_.handle_until(next - 150'000);
    sleep_until(next, 100'000);
    bus_.handle_pending();
    tick();
    const int64_t now = monotonic_ns();
    if (now - next > 10 * period) {  // far behind (suspended): skip, do not burst
      bus_.counters().add("overruns");
      next = now;
    }
    if (max_seconds > 0.0 && double(now - start) * 1e-9 >= max_seconds) break;
  }
  status_.maybe_publish(psvf_lcm::status_t::STOPPING, rate_.rate(), {}, true);
  stats_.write_json(opt_.stats_file, bus_.counters(), opt_.period * 1e6);
}

// ====================================================================== WAM control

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
    : bus_(bus), opt_(std::move(options)), status_(bus, opt_.process) {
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
  } else if (m.reset && estop_) {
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
  const int64_t start = monotonic_ns();
  status_.maybe_publish(psvf_lcm::status_t::STARTING, 0.0, {}, true);
  while (!stop_requested() && !stop_) {
    bus_.handle_until(monotonic_ns() + 20'000'000);
    const int64_t now = monotonic_ns();
    faults_.clear();
    if (estop_) faults_.push_back("e-stop latched");
    if (last_state_ns_ == 0 || double(now - last_state_ns_) * 1e-9 > 0.1) faults_.push_back("no joint state");
    // Healthy = running and able to control; holding for lack of a twist is normal.
    int8_t st = faults_.empty() ? psvf_lcm::status_t::HEALTHY : psvf_lcm::status_t::DEGRADED;
    status_.maybe_publish(st, rate_.rate(), faults_);
    if (max_seconds > 0.0 && double(now - start) * 1e-9 >= max_seconds) break;
  }
  status_.maybe_publish(psvf_lcm::status_t::STOPPING, rate_.rate(), {}, true);
  stats_.write_json(opt_.stats_file, bus_.counters(), opt_.period * 1e6);
}

// ====================================================================== fixture

FixtureNode::FixtureNode(Bus& bus, hal::CornerMapping mapping, FixtureOptions options)
    : bus_(bus), mapping_(std::move(mapping)), opt_(std::move(options)),
      greedy_(6, opt_.c_tau, Method::kGreedy, opt_.capacity), cone_(6, opt_.c_tau, Method::kCone, opt_.capacity),
      fixture_(opt_.method == Method::kGreedy ? &greedy_ : &cone_), status_(bus, opt_.process) {
  delta_star_.setZero(6, opt_.capacity);
  phi_.setZero(6);
  v_.setZero(6);
  axes_.reserve(16);
  points_.resize(3, 0);
  quats_.resize(4, 0);
  fv_.delta_star.resize(6);
  bus_.subscribe<psvf_lcm::gamepad_t>(channels::kGamepad, [this](const psvf_lcm::gamepad_t& m, int64_t t) {
    return on_gamepad(m, t);
  });
  bus_.subscribe<psvf_lcm::pose_t>(channels::kWamPalm, [this](const psvf_lcm::pose_t& m, int64_t t) {
    return on_palm(m, t);
  });
  bus_.subscribe<psvf_lcm::target_set_t>(channels::kTargetSet, [this](const psvf_lcm::target_set_t& m, int64_t t) {
    return on_target_set(m, t);
  });
  bus_.subscribe<psvf_lcm::trial_event_t>(channels::kTrial, [this](const psvf_lcm::trial_event_t& m, int64_t t) {
    return on_trial(m, t);
  });
}

Reject FixtureNode::on_gamepad(const psvf_lcm::gamepad_t& m, int64_t) {
  Reject r = validate(m);
  if (r != Reject::kNone) return r;
  axes_.assign(m.axes.begin(), m.axes.end());
  axes_utime_ = m.utime;
  axes_recv_ns_ = monotonic_ns();
  return Reject::kNone;
}

Reject FixtureNode::on_palm(const psvf_lcm::pose_t& m, int64_t) {
  Reject r = validate(m);
  if (r != Reject::kNone) return r;
  p_ = Eigen::Vector3d(m.position[0], m.position[1], m.position[2]);
  q_ = Eigen::Quaterniond(m.orientation[3], m.orientation[0], m.orientation[1], m.orientation[2]).normalized();
  pose_utime_ = m.utime;
  pose_recv_ns_ = monotonic_ns();
  return Reject::kNone;
}

Reject FixtureNode::on_target_set(const psvf_lcm::target_set_t& m, int64_t) {
  Reject r = validate(m, opt_.capacity, opt_.capacity);
  if (r != Reject::kNone) return r;
  if (!opt_.coordinated && m.num_points + m.num_orientations > opt_.capacity) return Reject::kOutOfRange;
  if (opt_.coordinated && m.num_points != m.num_orientations) return Reject::kOutOfRange;
  points_.resize(3, m.num_points);
  for (int j = 0; j < m.num_points; ++j)
    for (int i = 0; i < 3; ++i) points_(i, j) = m.points[j][i];
  quats_.resize(4, m.num_orientations);
  for (int j = 0; j < m.num_orientations; ++j) {
    for (int i = 0; i < 4; ++i) quats_(i, j) = m.orientations[j][i];
    quats_.col(j).normalize();
  }
  trial_id_ = m.trial_id;
  const Eigen::Map<const Eigen::VectorXd> c(m.c_tau, 6);
  greedy_.set_c_tau(c);
  cone_.set_c_tau(c);
  fixture_ = m.method == psvf_lcm::fixture_vectors_t::METHOD_CONE ? &cone_ : &greedy_;
  bus_.counters().add("target_sets");
  return Reject::kNone;
}

Reject FixtureNode::on_trial(const psvf_lcm::trial_event_t& m, int64_t) {
  Reject r = validate(m);
  if (r != Reject::kNone) return r;
  if (m.event == psvf_lcm::trial_event_t::START) {
    const Eigen::Map<const Eigen::VectorXd> c(m.c_tau, 6);
    greedy_.set_c_tau(c);
    cone_.set_c_tau(c);
    fixture_ = m.method == psvf_lcm::fixture_vectors_t::METHOD_CONE ? &cone_ : &greedy_;
    trial_id_ = m.trial_id;
  }
  return Reject::kNone;
}

bool FixtureNode::tick() {
  const int64_t now = monotonic_ns();
  rate_.tick(now);
  faults_.clear();
  if (pose_recv_ns_ < 0 || double(now - pose_recv_ns_) * 1e-9 > opt_.pose_timeout) {
    faults_.push_back("no palm pose");
    return false;  // no twist: the controller's watchdog holds the arm
  }
  const bool input_fresh = axes_recv_ns_ >= 0 && double(now - axes_recv_ns_) * 1e-9 <= opt_.input_timeout;
  Eigen::Matrix<double, 6, 1> phi = Eigen::Matrix<double, 6, 1>::Zero();
  if (input_fresh) {
    mapping_.map(axes_.data(), static_cast<int>(axes_.size()), phi);
  } else {
    faults_.push_back("no gamepad input");
  }
  phi_ = phi;

  int m = 0;
  Status st = Status::kOk;
  if (opt_.coordinated) {
    m = static_cast<int>(points_.cols());
    if (m > 0) st = fixtures::toward_poses(points_, quats_, p_, q_, opt_.rot_scale, delta_star_.leftCols(m));
  } else {
    const int mp = static_cast<int>(points_.cols());
    const int mq = static_cast<int>(quats_.cols());
    if (mp > 0) st = fixtures::toward_points(points_, p_, delta_star_.leftCols(mp));
    if (st == Status::kOk && mq > 0) st = fixtures::toward_orientations(quats_, q_, delta_star_.middleCols(mp, mq));
    m = mp + mq;
  }
  if (st == Status::kOk) st = fixture_->filter(phi_, delta_star_.leftCols(m), v_);
  if (st != Status::kOk) {
    bus_.counters().add(std::string("fixture.") + to_string(st));
    v_.setZero();
  }

  psvf_lcm::twist_cmd_t tw;
  tw.utime = now_utime();
  tw.seq = ++seq_;
  tw.input_utime = input_fresh ? axes_utime_ : 0;
  tw.pose_utime = pose_utime_;
  tw.trial_id = trial_id_;
  for (int i = 0; i < 6; ++i) {
    tw.phi[i] = phi_[i];
    tw.v[i] = v_[i];
  }
  tw.status = static_cast<int8_t>(st);
  bus_.publish(channels::kTwist, tw);

  fv_.utime = tw.utime;
  fv_.m = m;
  fv_.twist_seq = tw.seq;
  for (int i = 0; i < 6; ++i) {
    fv_.delta_star[i].resize(m);
    for (int j = 0; j < m; ++j) fv_.delta_star[i][j] = delta_star_(i, j);
    fv_.c_tau[i] = fixture_->c_tau()[i];
  }
  fv_.picked.clear();
  const bool greedy = fixture_->method() == Method::kGreedy;
  if (greedy) {
    for (int k = 0; k < fixture_->greedy().num_picked(); ++k) fv_.picked.push_back(fixture_->greedy().picked()[k]);
  } else {
    for (int k = 0; k < fixture_->cone().num_active(); ++k) fv_.picked.push_back(fixture_->cone().active()[k]);
  }
  fv_.num_picked = static_cast<int32_t>(fv_.picked.size());
  fv_.method = greedy ? psvf_lcm::fixture_vectors_t::METHOD_GREEDY
                                              : psvf_lcm::fixture_vectors_t::METHOD_CONE;
  bus_.publish(channels::kFixture, fv_);
  return true;
}

void FixtureNode::run(double max_seconds) {
  const int64_t period = static_cast<int64_t>(opt_.period * 1e9);
  const int64_t start = monotonic_ns();
  int64_t next = start;
  status_.maybe_publish(psvf_lcm::status_t::STARTING, 0.0, {}, true);
  while (!stop_requested() && !stop_) {
    next += period;
    bus_.handle_until(next);
    tick();
    // Healthy once it is producing twists; waiting for a pose or input is reported as degraded.
    int8_t st = faults_.empty() ? psvf_lcm::status_t::HEALTHY : psvf_lcm::status_t::DEGRADED;
    status_.maybe_publish(st, rate_.rate(), faults_);
    const int64_t now = monotonic_ns();
    if (now - next > 10 * period) next = now;
    if (max_seconds > 0.0 && double(now - start) * 1e-9 >= max_seconds) break;
  }
  status_.maybe_publish(psvf_lcm::status_t::STOPPING, rate_.rate(), {}, true);
}

}  // namespace psvf::bus
