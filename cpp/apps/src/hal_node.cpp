#include "psvf/bus/hal_node.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "node_util.hpp"

namespace psvf::bus {

using detail::check_interval;
using detail::check_period;
using detail::ns_to_us;
using detail::run_fixed_rate;

namespace {
void check_hal_options(const HalOptions& o) {
  const std::string w = "HalNode";
  check_period(w, o.period);
  // The device keeps a late joint command at most this long, then holds by itself.
  check_interval(w, "command_timeout", o.command_timeout, 0.0, 0.1, true, "s");
}
// The channels only one HAL may publish: those of the devices it runs.
std::vector<std::string> hal_roles(bool arm, bool positioner, bool input) {
  std::vector<std::string> r;
  if (arm) r.emplace_back(channels::kWamState);
  if (positioner) r.emplace_back(channels::kTargetPose);
  if (input) r.emplace_back(channels::kGamepad);
  return r;
}
}  // namespace

HalNode::HalNode(Bus& bus, std::unique_ptr<hal::ArmDevice> arm, std::unique_ptr<hal::TargetPositioner> positioner,
                 std::unique_ptr<hal::InputDevice> input, HalOptions options)
    : bus_(bus), arm_(std::move(arm)), positioner_(std::move(positioner)), input_(std::move(input)),
      opt_(std::move(options)),
      status_(bus, opt_.process, 0.2, hal_roles(arm_ != nullptr, positioner_ != nullptr, input_ != nullptr)),
      estop_auth_(opt_.estop_key) {
  check_hal_options(opt_);
  status_.claim();
  state_msg_.instance_id = status_.instance_id();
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
      if (Reject r = estop_auth_.check_reset(m, now_utime()); r != Reject::kNone) return r;
      if (estop_) bus_.counters().add("estop.reset");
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
      js.instance_id = status_.instance_id();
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
  run_fixed_rate(
      status_, stop_, opt_.period, max_seconds,
      [this](int64_t next) {
        bus_.handle_until(next - 150'000);
        sleep_until(next, 100'000);
        bus_.handle_pending();
        tick();
      },
      [this] { bus_.counters().add("overruns"); });
  // The arm is left holding (a real backend: the pucks' own hold, safe with no further calls).
  std::vector<std::string> last;
  if (arm_) {
    arm_->hold();
    bus_.counters().add("arm.hold_shutdown");
    last.emplace_back("stopped: arm held by the device");
  }
  status_.maybe_publish(psvf_lcm::status_t::STOPPING, rate_.rate(), last, true);
  stats_.write_json(opt_.stats_file, bus_.counters(), opt_.period * 1e6);
}

}  // namespace psvf::bus
