#pragma once
/// \file bus.hpp
/// The LCM bus as the psvf processes use it: guarded decoding (garbage never kills a
/// process), per-channel counters, a status heartbeat and real-time loop helpers.
#include <lcm/lcm-cpp.hpp>

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "psvf_lcm/estop_t.hpp"
#include "psvf_lcm/fixture_vectors_t.hpp"
#include "psvf_lcm/gamepad_t.hpp"
#include "psvf_lcm/intent_t.hpp"
#include "psvf_lcm/joint_command_t.hpp"
#include "psvf_lcm/joint_state_t.hpp"
#include "psvf_lcm/pose_t.hpp"
#include "psvf_lcm/status_t.hpp"
#include "psvf_lcm/target_set_t.hpp"
#include "psvf_lcm/trial_event_t.hpp"
#include "psvf_lcm/twist_cmd_t.hpp"

namespace psvf::bus {

/// Default channel names (one place; every process and the Python side use these).
namespace channels {
inline constexpr const char* kGamepad = "PSVF_GAMEPAD";          ///< psvf_lcm::gamepad_t
inline constexpr const char* kTwist = "PSVF_TWIST";              ///< psvf_lcm::twist_cmd_t
inline constexpr const char* kTargetSet = "PSVF_TARGET_SET";     ///< psvf_lcm::target_set_t
inline constexpr const char* kFixture = "PSVF_FIXTURE";          ///< psvf_lcm::fixture_vectors_t
inline constexpr const char* kTrial = "PSVF_TRIAL";              ///< psvf_lcm::trial_event_t
inline constexpr const char* kEstop = "PSVF_ESTOP";              ///< psvf_lcm::estop_t
inline constexpr const char* kIntent = "PSVF_INTENT";            ///< psvf_lcm::intent_t, goal posterior and law used
inline constexpr const char* kWamState = "WAM_STATE";            ///< psvf_lcm::joint_state_t
inline constexpr const char* kWamCommand = "WAM_COMMAND";        ///< psvf_lcm::joint_command_t
inline constexpr const char* kWamPalm = "WAM_PALM";              ///< psvf_lcm::pose_t, measured palm pose
inline constexpr const char* kDensoState = "DENSO_STATE";        ///< psvf_lcm::joint_state_t
inline constexpr const char* kDensoCommand = "DENSO_COMMAND";    ///< psvf_lcm::pose_t, commanded target pose
inline constexpr const char* kTargetPose = "TARGET_POSE";        ///< psvf_lcm::pose_t, measured target pose
inline constexpr const char* kStatusPrefix = "PSVF_STATUS_";     ///< + process name, psvf_lcm::status_t
}  // namespace channels

/// Wall-clock time in microseconds since the Unix epoch (the utime of every message).
int64_t now_utime() noexcept;
/// Monotonic time in nanoseconds (for loop timing).
int64_t monotonic_ns() noexcept;
/// Sleeps until the monotonic time `deadline_ns`, spinning for the last `spin_ns`.
void sleep_until(int64_t deadline_ns, int64_t spin_ns = 50'000) noexcept;

/// Tries to lock memory and switch the calling thread to SCHED_FIFO at `priority`.
/// Returns false (and leaves scheduling unchanged) where that is not permitted.
bool enable_realtime(int priority) noexcept;

/// Installs SIGINT/SIGTERM handlers that set the flag returned by stop_requested().
void install_stop_signals();
/// True once SIGINT or SIGTERM was received.
bool stop_requested() noexcept;

/// Named monotone counters (received, dropped per reason, ...), reported on the status channel.
class Counters {
 public:
  /// Adds `by` to the counter `name` (created at zero on first use; allocation only then).
  void add(const std::string& name, int64_t by = 1);
  /// Value of `name` (0 if never added).
  int64_t get(const std::string& name) const;
  /// Sum of all counters whose name starts with `prefix`.
  int64_t sum_prefix(const std::string& prefix) const;
  const std::map<std::string, int64_t>& all() const noexcept { return values_; }

 private:
  std::map<std::string, int64_t> values_;
};

/// Why a received message was not used (kStale: its utime is too old or in the future, or a
/// replay; kForeign: from another instance than the one this process locked on to;
/// kUnauthorized: an e-stop reset without a valid tag).
enum class Reject { kNone, kTooShort, kBadLengths, kDecode, kNonFinite, kOutOfRange, kStale, kForeign, kUnauthorized };
const char* to_string(Reject r) noexcept;

/// Checks the array lengths of an encoded psvf_lcm message before it is decoded: every
/// length field (they follow the utime, see lcmtypes/) must be ≥ 0 and the arrays they
/// announce must fit in the buffer. The generated decoders resize before they bound-check,
/// so without this a crafted length would allocate gigabytes.
/// \param[in] data  the encoded message, fingerprint included
/// \param[in] size  its length, bytes
/// \param[in] bytes_per_count  for each length field in order, the minimum number of
///                  bytes the arrays sized by it take per unit of length
bool lengths_fit(const void* data, int size, const std::vector<int>& bytes_per_count) noexcept;

/// Minimum bytes per unit of each length field of T, in wire order (empty: no length fields).
template <class T>
const std::vector<int>& wire_lengths();
template <> const std::vector<int>& wire_lengths<psvf_lcm::gamepad_t>();
template <> const std::vector<int>& wire_lengths<psvf_lcm::target_set_t>();
template <> const std::vector<int>& wire_lengths<psvf_lcm::fixture_vectors_t>();
template <> const std::vector<int>& wire_lengths<psvf_lcm::joint_state_t>();
template <> const std::vector<int>& wire_lengths<psvf_lcm::joint_command_t>();
template <> const std::vector<int>& wire_lengths<psvf_lcm::status_t>();
template <> const std::vector<int>& wire_lengths<psvf_lcm::twist_cmd_t>();
template <> const std::vector<int>& wire_lengths<psvf_lcm::pose_t>();
template <> const std::vector<int>& wire_lengths<psvf_lcm::trial_event_t>();
template <> const std::vector<int>& wire_lengths<psvf_lcm::estop_t>();
template <> const std::vector<int>& wire_lengths<psvf_lcm::intent_t>();

/// Decodes the encoded message `data` (`size` bytes) into `out` with the length guard and exceptions caught.
template <class T>
Reject safe_decode(const void* data, int size, T& out) noexcept {
  if (size < 8) return Reject::kTooShort;
  if (!lengths_fit(data, size, wire_lengths<T>())) return Reject::kBadLengths;
  try {
    if (out.decode(data, 0, size) < 0) return Reject::kDecode;
  } catch (...) {
    return Reject::kDecode;
  }
  return Reject::kNone;
}

/// The bus when nothing names one: UDP multicast that stays on this host.
inline constexpr const char* kDefaultLcmUrl = "udpm://239.255.76.67:7667?ttl=0";

/// The one rule by which every psvf binary picks the bus: `url` (the `--lcm-url` option) when
/// not empty, else `$LCM_DEFAULT_URL`, else the deprecated `$PSVF_LCM_URL` (with a warning on
/// stderr), else kDefaultLcmUrl. (The Python side: psvf._schema.resolve_lcm_url.)
std::string resolve_lcm_url(const std::string& url);

/// Throws std::invalid_argument if the udpm URL `url` has a ttl above 255, or above 1 (traffic
/// that crosses routers) without `allow_routed_ttl` (the `--allow-routed-ttl` option).
void check_lcm_ttl(const std::string& url, bool allow_routed_ttl);

/// An LCM connection with guarded, counted subscriptions.
///
/// Handlers run in the thread that calls handle_until()/handle_for(). A message that
/// cannot be decoded is counted as "drop.<channel>.<reason>" and never reaches a handler;
/// a handler may return a Reject to have the message counted as dropped for that reason.
class Bus {
 public:
  /// Messages LCM queues per subscription before it drops the oldest (LCM's default is 30).
  static constexpr int kQueueCapacity = 256;
  /// \param[in] url  LCM provider URL, e.g. "udpm://239.255.76.67:7667?ttl=0" ("" = resolve_lcm_url's rule)
  /// \param[in] allow_routed_ttl  accept a udpm ttl above 1 (see check_lcm_ttl)
  /// Throws std::invalid_argument for a refused ttl, std::runtime_error if LCM cannot be initialised.
  explicit Bus(const std::string& url, bool allow_routed_ttl = false);
  ~Bus();
  Bus(const Bus&) = delete;
  Bus& operator=(const Bus&) = delete;

  /// Subscribes `handler(msg, receive_utime)` to `channel` for messages of type T.
  template <class T>
  void subscribe(const std::string& channel, std::function<Reject(const T&, int64_t)> handler) {
    auto sub = std::make_unique<Handler>();
    sub->bus = this;
    sub->channel = channel;
    sub->fn = [handler = std::move(handler), this, channel](const void* data, int size,
                                                            int64_t recv_utime) -> Reject {
      T msg;
      Reject r = safe_decode(data, size, msg);
      if (r != Reject::kNone) return r;
      return handler(msg, recv_utime);
    };
    lcm::Subscription* s = lcm_.subscribe(channel, &Handler::on_message, sub.get());
    if (s) s->setQueueCapacity(kQueueCapacity);
    handlers_.push_back(std::move(sub));
  }

  /// Publishes `msg` on `channel`; returns false on a send error (counted as "publish_errors").
  template <class T>
  bool publish(const std::string& channel, const T& msg) {
    int rc = lcm_.publish(channel, &msg);
    if (rc != 0) counters_.add("publish_errors");
    return rc == 0;
  }
  /// Publishes raw bytes (tests and fuzzing).
  bool publish_raw(const std::string& channel, const void* data, int size);

  /// Handles messages as they arrive until the monotonic time `deadline_ns`.
  /// Returns the number handled.
  int handle_until(int64_t deadline_ns);
  /// Handles every message already waiting, without blocking.
  int handle_pending();

  Counters& counters() noexcept { return counters_; }
  const Counters& counters() const noexcept { return counters_; }
  /// Accepted messages (all channels).
  int64_t received() const noexcept { return received_; }
  /// Rejected messages (all channels, all reasons).
  int64_t dropped() const noexcept { return dropped_; }
  lcm::LCM& lcm() noexcept { return lcm_; }

 private:
  struct Handler {
    Bus* bus = nullptr;
    std::string channel;
    std::function<Reject(const void*, int, int64_t)> fn;
    void on_message(const lcm::ReceiveBuffer* rbuf, const std::string& chan);
  };
  void count(const std::string& channel, Reject r);
  lcm::LCM lcm_;
  std::vector<std::unique_ptr<Handler>> handlers_;
  Counters counters_;
  int64_t received_ = 0;
  int64_t dropped_ = 0;
};

/// Builds and publishes a process's heartbeat on PSVF_STATUS_<NAME>, with the instance id and
/// the singleton roles of this process, and watches every other heartbeat for a second instance
/// holding one of those roles (the status channel itself is always one).
///
/// Of two instances claiming a role, the one that started later (start_utime, then instance id)
/// is the newcomer: claim() throws in it. The earlier instance counts "singleton.newcomer_refused"
/// and runs on. Once claimed, a heartbeat that claims to be older is only counted
/// ("singleton.conflict"): LCM has no authentication, and a datagram must not stop a running node.
class StatusPublisher {
 public:
  /// \param[in] process  process name, e.g. "psvf-wam-control"; the channel is
  ///                     PSVF_STATUS_ + upper-cased name with '-' → '_'
  /// \param[in] period   seconds between heartbeats
  /// \param[in] roles    singleton roles (channels only this instance may publish, e.g. "WAM_STATE")
  StatusPublisher(Bus& bus, std::string process, double period = 0.2, std::vector<std::string> roles = {});
  /// Publishes if a period has elapsed since the last heartbeat (or `force`).
  /// \param[in] state         psvf_lcm::status_t::STARTING … STOPPING
  /// \param[in] loop_rate_hz  measured main-loop rate, Hz
  /// \param[in] faults        active faults
  void maybe_publish(int8_t state, double loop_rate_hz, const std::vector<std::string>& faults,
                     bool force = false);
  /// Announces this instance (STARTING heartbeats) and listens for `window` seconds; throws
  /// std::runtime_error naming the other instance if one already holds a role of ours.
  /// Call before subscribing anything that acts: only heartbeats are handled meanwhile.
  void claim(double window = kClaimWindow);
  const std::string& channel() const noexcept { return channel_; }
  int64_t instance_id() const noexcept { return instance_id_; }
  int64_t start_utime() const noexcept { return start_utime_; }
  const std::vector<std::string>& roles() const noexcept { return roles_; }
  /// Seconds claim() listens by default: three heartbeat periods of the default 0.2 s.
  static constexpr double kClaimWindow = 0.65;

 private:
  Reject on_status(const psvf_lcm::status_t& s);
  Bus& bus_;
  std::string process_;
  std::string channel_;
  int64_t period_ns_;
  int64_t last_ns_ = 0;
  std::vector<std::string> roles_;
  int64_t instance_id_ = 0;
  int64_t start_utime_ = 0;
  std::string conflict_;
  bool claiming_ = false;
};

/// A random non-zero 64-bit instance id (std::random_device).
int64_t new_instance_id();

/// Channel name of a process's status heartbeat.
std::string status_channel(const std::string& process);

/// Rate of events over a sliding window of about one second.
class RateMeter {
 public:
  /// Records one event at monotonic time `t_ns`.
  void tick(int64_t t_ns) noexcept;
  /// Events per second over the last window (0 before two windows).
  double rate() const noexcept { return rate_; }

 private:
  int64_t window_start_ = 0;
  int64_t count_ = 0;
  double rate_ = 0.0;
};

/// A preallocated sample buffer with percentiles, for loop timing statistics.
///
/// The whole buffer is allocated and written (zeros) at construction, so adding never touches a
/// fresh page: no page fault in the control loop, and the process's RSS does not creep up by
/// 8 bytes per sample as the buffer fills (which looked like a leak in long runs).
class SampleStats {
 public:
  /// \param[in] capacity  samples kept (8 bytes each, allocated and touched here)
  explicit SampleStats(std::size_t capacity = 0) : samples_(capacity, 0.0) {}
  /// Adds a sample (dropped silently once the buffer is full).
  void add(double x) noexcept {
    if (n_ < samples_.size()) samples_[n_++] = x;
  }
  std::size_t size() const noexcept { return n_; }
  std::size_t capacity() const noexcept { return samples_.size(); }
  /// The p-th percentile (p in [0, 100]) by linear interpolation; NaN when empty.
  double percentile(double p) const;
  double max() const;
  double mean() const;

 private:
  std::vector<double> samples_;
  std::size_t n_ = 0;
};

/// Minimal `--key value` / `--flag` command-line reader for the psvf binaries.
class Args {
 public:
  Args(int argc, char** argv);
  bool has(const std::string& key) const;
  std::string str(const std::string& key, const std::string& fallback) const;
  double num(const std::string& key, double fallback) const;
  /// Comma-separated numbers; throws std::invalid_argument naming the key on bad input.
  std::vector<double> nums(const std::string& key, const std::vector<double>& fallback) const;
  /// Keys given but never queried (to reject typos).
  std::vector<std::string> unused() const;

 private:
  std::map<std::string, std::string> values_;
  mutable std::map<std::string, bool> used_;
};

}  // namespace psvf::bus
