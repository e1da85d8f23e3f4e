#include "psvf/bus/bus.hpp"

#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <limits>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>

#include "psvf_lcm/estop_t.hpp"
#include "psvf_lcm/fixture_vectors_t.hpp"
#include "psvf_lcm/gamepad_t.hpp"
#include "psvf_lcm/joint_command_t.hpp"
#include "psvf_lcm/joint_state_t.hpp"
#include "psvf_lcm/pose_t.hpp"
#include "psvf_lcm/target_set_t.hpp"
#include "psvf_lcm/trial_event_t.hpp"
#include "psvf_lcm/twist_cmd_t.hpp"

namespace psvf::bus {

int64_t now_utime() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}

int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void sleep_until(int64_t deadline_ns, int64_t spin_ns) noexcept {
  int64_t wake = deadline_ns - spin_ns;
  if (monotonic_ns() < wake) {
    timespec ts{};
    ts.tv_sec = wake / 1'000'000'000;
    ts.tv_nsec = wake % 1'000'000'000;
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
      if (stop_requested()) return;
    }
  }
  while (monotonic_ns() < deadline_ns) {
  }
}

bool enable_realtime(int priority) noexcept {
  sched_param sp{};
  sp.sched_priority = priority;
  if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) != 0) return false;
  mlockall(MCL_CURRENT | MCL_FUTURE);
  return true;
}

namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop.store(true); }
}  // namespace

void install_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: blocking waits return with EINTR
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
}

bool stop_requested() noexcept { return g_stop.load(); }

// ---------------------------------------------------------------- counters

void Counters::add(const std::string& name, int64_t by) { values_[name] += by; }

int64_t Counters::get(const std::string& name) const {
  auto it = values_.find(name);
  return it == values_.end() ? 0 : it->second;
}

int64_t Counters::sum_prefix(const std::string& prefix) const {
  int64_t s = 0;
  for (auto it = values_.lower_bound(prefix); it != values_.end(); ++it) {
    if (it->first.compare(0, prefix.size(), prefix) != 0) break;
    s += it->second;
  }
  return s;
}

const char* to_string(Reject r) noexcept {
  switch (r) {
    case Reject::kNone: return "none";
    case Reject::kTooShort: return "too_short";
    case Reject::kBadLengths: return "bad_lengths";
    case Reject::kDecode: return "decode";
    case Reject::kNonFinite: return "non_finite";
    case Reject::kOutOfRange: return "out_of_range";
    case Reject::kStale: return "stale";
    case Reject::kForeign: return "foreign";
    case Reject::kUnauthorized: return "unauthorized";
  }
  return "unknown";
}

// ---------------------------------------------------------------- length guard

bool lengths_fit(const void* data, int size, const std::vector<int>& bytes_per_count) noexcept {
  // Wire layout of every psvf_lcm type: 8-byte fingerprint, int64 utime, then the
  // int32 length fields (big-endian), then the rest.
  const int header = 16;
  const int nlen = static_cast<int>(bytes_per_count.size());
  if (size < header + 4 * nlen) return nlen == 0 ? size >= 8 : false;
  const auto* p = static_cast<const unsigned char*>(data) + header;
  int64_t needed = 0;
  for (int i = 0; i < nlen; ++i) {
    uint32_t u = (uint32_t(p[4 * i]) << 24) | (uint32_t(p[4 * i + 1]) << 16) |
                 (uint32_t(p[4 * i + 2]) << 8) | uint32_t(p[4 * i + 3]);
    int32_t count = static_cast<int32_t>(u);
    if (count < 0) return false;
    needed += int64_t(count) * bytes_per_count[i];
  }
  return needed <= int64_t(size) - header - 4 * nlen;
}

// Minimum encoded bytes per unit of each length field (see lcmtypes/*.lcm).
template <> const std::vector<int>& wire_lengths<psvf_lcm::gamepad_t>() {
  static const std::vector<int> v{8, 1};  // axes (double), buttons (int8)
  return v;
}
template <> const std::vector<int>& wire_lengths<psvf_lcm::target_set_t>() {
  // points [n][3], orientations [n][4], goal_sizes (int32), goal poses [n][3] + [n][4],
  // params: name (≥ 5 bytes) + value (8)
  static const std::vector<int> v{24, 32, 4, 56, 13};
  return v;
}
template <> const std::vector<int>& wire_lengths<psvf_lcm::fixture_vectors_t>() {
  static const std::vector<int> v{48, 4};  // delta_star [6][m], picked (int32)
  return v;
}
template <> const std::vector<int>& wire_lengths<psvf_lcm::joint_state_t>() {
  static const std::vector<int> v{24};  // position, velocity, effort
  return v;
}
template <> const std::vector<int>& wire_lengths<psvf_lcm::joint_command_t>() {
  static const std::vector<int> v{24};  // torque, position_desired, velocity_desired
  return v;
}
template <> const std::vector<int>& wire_lengths<psvf_lcm::status_t>() {
  static const std::vector<int> v{13, 5, 5};  // name (≥ 5 bytes) + value (8); fault, role (≥ 5 bytes)
  return v;
}
template <> const std::vector<int>& wire_lengths<psvf_lcm::twist_cmd_t>() {
  static const std::vector<int> v{};
  return v;
}
template <> const std::vector<int>& wire_lengths<psvf_lcm::pose_t>() {
  static const std::vector<int> v{};
  return v;
}
template <> const std::vector<int>& wire_lengths<psvf_lcm::trial_event_t>() {
  static const std::vector<int> v{};
  return v;
}
template <> const std::vector<int>& wire_lengths<psvf_lcm::intent_t>() {
  static const std::vector<int> v{8};  // posterior (double)
  return v;
}
template <> const std::vector<int>& wire_lengths<psvf_lcm::estop_t>() {
  static const std::vector<int> v{};
  return v;
}

// ---------------------------------------------------------------- bus

std::string resolve_lcm_url(const std::string& url) {
  if (!url.empty()) return url;
  if (const char* env = std::getenv("LCM_DEFAULT_URL"); env && *env) return env;
  if (const char* old = std::getenv("PSVF_LCM_URL"); old && *old) {
    std::fprintf(stderr, "psvf: warning: PSVF_LCM_URL is deprecated: set LCM_DEFAULT_URL or pass --lcm-url\n");
    return old;
  }
  return kDefaultLcmUrl;
}

void check_lcm_ttl(const std::string& url, bool allow_routed_ttl) {
  if (url.rfind("udpm://", 0) != 0) return;
  const auto q = url.find('?');
  if (q == std::string::npos) return;  // LCM's default ttl is 0
  for (size_t pos = q + 1; pos < url.size();) {
    size_t end = url.find('&', pos);
    if (end == std::string::npos) end = url.size();
    const std::string item = url.substr(pos, end - pos);
    if (item.rfind("ttl=", 0) == 0) {
      const std::string v = item.substr(4);
      if (v.empty() || v.size() > 3 || v.find_first_not_of("0123456789") != std::string::npos || std::stoi(v) > 255)
        throw std::invalid_argument("LCM URL '" + url + "': ttl must be in 0..255, got '" + v + "'");
      if (std::stoi(v) > 1 && !allow_routed_ttl)
        throw std::invalid_argument("LCM URL '" + url + "': ttl=" + v +
                                    " sends the bus beyond the local network (ttl=0: this host, ttl=1: this subnet); "
                                    "pass --allow-routed-ttl if that is meant");
    }
    pos = end + 1;
  }
}

namespace {
std::string checked_url(const std::string& url, bool allow_routed_ttl) {
  std::string resolved = resolve_lcm_url(url);
  check_lcm_ttl(resolved, allow_routed_ttl);
  return resolved;
}
}  // namespace

Bus::Bus(const std::string& url, bool allow_routed_ttl) : lcm_(checked_url(url, allow_routed_ttl)) {
  if (!lcm_.good()) throw std::runtime_error("LCM could not be initialised with URL '" + resolve_lcm_url(url) + "'");
}

Bus::~Bus() = default;

void Bus::Handler::on_message(const lcm::ReceiveBuffer* rbuf, const std::string& /*chan*/) {
  Reject r = Reject::kDecode;
  try {
    r = fn(rbuf->data, static_cast<int>(rbuf->data_size), rbuf->recv_utime);
  } catch (...) {
    r = Reject::kDecode;
  }
  bus->count(channel, r);
}

void Bus::count(const std::string& channel, Reject r) {
  if (r == Reject::kNone) {
    ++received_;
    return;
  }
  ++dropped_;
  counters_.add(std::string("drop.") + channel + "." + to_string(r));
}

bool Bus::publish_raw(const std::string& channel, const void* data, int size) {
  return lcm_.publish(channel, data, static_cast<unsigned int>(size)) == 0;
}

int Bus::handle_until(int64_t deadline_ns) {
  int handled = 0;
  const int fd = lcm_.getFileno();
  for (;;) {
    int64_t remain = deadline_ns - monotonic_ns();
    if (remain <= 0) break;
    pollfd pfd{fd, POLLIN, 0};
    timespec ts{};
    ts.tv_sec = remain / 1'000'000'000;
    ts.tv_nsec = remain % 1'000'000'000;
    int rc = ppoll(&pfd, 1, &ts, nullptr);
    if (rc < 0) {
      if (errno == EINTR) {
        if (stop_requested()) break;
        continue;
      }
      break;
    }
    if (rc == 0) break;
    if (pfd.revents & POLLIN) {
      if (lcm_.handle() == 0) ++handled;
    }
  }
  return handled;
}

int Bus::handle_pending() {
  int handled = 0;
  const int fd = lcm_.getFileno();
  for (int i = 0; i < 10000; ++i) {
    pollfd pfd{fd, POLLIN, 0};
    if (poll(&pfd, 1, 0) <= 0 || !(pfd.revents & POLLIN)) break;
    if (lcm_.handle() == 0) ++handled;
  }
  return handled;
}

// ---------------------------------------------------------------- status

std::string status_channel(const std::string& process) {
  std::string ch = channels::kStatusPrefix;
  for (char c : process) ch += (c == '-' || c == ' ') ? '_' : static_cast<char>(std::toupper(c));
  return ch;
}

int64_t new_instance_id() {
  std::random_device rd;
  int64_t id = 0;
  while (id == 0) id = static_cast<int64_t>((uint64_t(rd()) << 32) ^ uint64_t(rd())) & 0x7fffffffffffffffLL;
  return id;
}

StatusPublisher::StatusPublisher(Bus& bus, std::string process, double period, std::vector<std::string> roles)
    : bus_(bus), process_(std::move(process)), channel_(status_channel(process_)),
      period_ns_(static_cast<int64_t>(period * 1e9)), roles_(std::move(roles)),
      instance_id_(new_instance_id()), start_utime_(now_utime()) {
  roles_.insert(roles_.begin(), channel_);
  bus_.subscribe<psvf_lcm::status_t>(std::string(channels::kStatusPrefix) + ".*",
                                     [this](const psvf_lcm::status_t& s, int64_t) { return on_status(s); });
}

Reject StatusPublisher::on_status(const psvf_lcm::status_t& s) {
  if (s.instance_id == instance_id_ || s.state == psvf_lcm::status_t::STOPPING) return Reject::kNone;
  std::string shared;
  const std::string theirs_channel = status_channel(s.process);
  for (const auto& r : roles_) {
    if (r == theirs_channel || std::find(s.roles.begin(), s.roles.end(), r) != s.roles.end()) {
      shared = r;
      break;
    }
  }
  if (shared.empty()) return Reject::kNone;
  const bool they_are_older = s.start_utime < start_utime_ ||
                              (s.start_utime == start_utime_ && s.instance_id < instance_id_);
  if (!they_are_older) {
    bus_.counters().add("singleton.newcomer_refused");
    return Reject::kNone;
  }
  if (!claiming_) {
    // Running already: the bus has no authentication, so a heartbeat claiming to be older is
    // counted, never obeyed (else any datagram could stop a running HAL).
    bus_.counters().add("singleton.conflict");
    return Reject::kNone;
  }
  if (conflict_.empty()) {
    std::ostringstream os;
    os << "another instance holds the role " << shared << " on this bus: " << s.process << " (instance "
       << std::hex << s.instance_id << std::dec << ", started " << (start_utime_ - s.start_utime) / 1000
       << " ms before this one); refusing to run a second one";
    conflict_ = os.str();
  }
  return Reject::kNone;
}

void StatusPublisher::claim(double window) {
  const int64_t end = monotonic_ns() + static_cast<int64_t>(window * 1e9);
  claiming_ = true;
  while (conflict_.empty()) {
    maybe_publish(psvf_lcm::status_t::STARTING, 0.0, {});
    const int64_t now = monotonic_ns();
    if (now >= end || stop_requested()) break;
    bus_.handle_until(std::min(end, last_ns_ + period_ns_));
  }
  claiming_ = false;
  if (!conflict_.empty()) throw std::runtime_error(conflict_);
}

void StatusPublisher::maybe_publish(int8_t state, double loop_rate_hz,
                                    const std::vector<std::string>& faults, bool force) {
  int64_t t = monotonic_ns();
  if (!force && t - last_ns_ < period_ns_) return;
  last_ns_ = t;
  psvf_lcm::status_t s;
  s.utime = now_utime();
  s.state = state;
  s.loop_rate_hz = loop_rate_hz;
  s.messages_received = bus_.received();
  s.messages_dropped = bus_.dropped();
  s.process = process_;
  for (const auto& [name, value] : bus_.counters().all()) {
    s.counter_names.push_back(name);
    s.counter_values.push_back(value);
  }
  s.num_counters = static_cast<int32_t>(s.counter_names.size());
  s.faults = faults;
  s.num_faults = static_cast<int32_t>(faults.size());
  s.instance_id = instance_id_;
  s.start_utime = start_utime_;
  s.roles = roles_;
  s.num_roles = static_cast<int32_t>(roles_.size());
  bus_.publish(channel_, s);
}

// ---------------------------------------------------------------- timing

void RateMeter::tick(int64_t t_ns) noexcept {
  if (window_start_ == 0) window_start_ = t_ns;
  ++count_;
  int64_t dt = t_ns - window_start_;
  if (dt >= 1'000'000'000) {
    rate_ = double(count_) * 1e9 / double(dt);
    count_ = 0;
    window_start_ = t_ns;
  }
}

double SampleStats::percentile(double p) const {
  if (n_ == 0) return std::numeric_limits<double>::quiet_NaN();
  std::vector<double> s(samples_.begin(), samples_.begin() + static_cast<std::ptrdiff_t>(n_));
  std::sort(s.begin(), s.end());
  double pos = std::clamp(p, 0.0, 100.0) / 100.0 * double(s.size() - 1);
  auto lo = static_cast<std::size_t>(std::floor(pos));
  auto hi = std::min(lo + 1, s.size() - 1);
  double f = pos - double(lo);
  return s[lo] * (1.0 - f) + s[hi] * f;
}

double SampleStats::max() const {
  if (n_ == 0) return std::numeric_limits<double>::quiet_NaN();
  return *std::max_element(samples_.begin(), samples_.begin() + static_cast<std::ptrdiff_t>(n_));
}

double SampleStats::mean() const {
  if (n_ == 0) return std::numeric_limits<double>::quiet_NaN();
  return std::accumulate(samples_.begin(), samples_.begin() + static_cast<std::ptrdiff_t>(n_), 0.0) / double(n_);
}

// ---------------------------------------------------------------- args

Args::Args(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a.rfind("--", 0) != 0) throw std::invalid_argument("unexpected argument '" + a + "'");
    std::string key = a.substr(2);
    auto eq = key.find('=');
    if (eq != std::string::npos) {
      values_[key.substr(0, eq)] = key.substr(eq + 1);
    } else if (i + 1 < argc && std::string(argv[i + 1]).rfind("--", 0) != 0) {
      values_[key] = argv[++i];
    } else {
      values_[key] = "";
    }
  }
}

bool Args::has(const std::string& key) const {
  used_[key] = true;
  return values_.count(key) != 0;
}

std::string Args::str(const std::string& key, const std::string& fallback) const {
  used_[key] = true;
  auto it = values_.find(key);
  return it == values_.end() ? fallback : it->second;
}

double Args::num(const std::string& key, double fallback) const {
  used_[key] = true;
  auto it = values_.find(key);
  if (it == values_.end()) return fallback;
  try {
    std::size_t pos = 0;
    double v = std::stod(it->second, &pos);
    if (pos != it->second.size()) throw std::invalid_argument("trailing");
    return v;
  } catch (const std::exception&) {
    throw std::invalid_argument("--" + key + ": not a number: '" + it->second + "'");
  }
}

std::vector<double> Args::nums(const std::string& key, const std::vector<double>& fallback) const {
  used_[key] = true;
  auto it = values_.find(key);
  if (it == values_.end()) return fallback;
  std::vector<double> out;
  std::string s = it->second;
  std::size_t start = 0;
  while (start <= s.size()) {
    auto end = s.find(',', start);
    std::string item = s.substr(start, end == std::string::npos ? std::string::npos : end - start);
    try {
      std::size_t pos = 0;
      out.push_back(std::stod(item, &pos));
      if (pos != item.size()) throw std::invalid_argument("trailing");
    } catch (const std::exception&) {
      throw std::invalid_argument("--" + key + ": not a comma-separated list of numbers: '" + s + "'");
    }
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out;
}

std::vector<std::string> Args::unused() const {
  std::vector<std::string> out;
  for (const auto& [k, v] : values_)
    if (!used_.count(k)) out.push_back(k);
  return out;
}

}  // namespace psvf::bus
