#pragma once
// Helpers shared by the runtime tests that talk over real LCM.
#include <lcm/lcm-cpp.hpp>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "psvf/bus/nodes.hpp"

/// Lowest private test port (below: well-known and registered services).
inline constexpr int kLowestTestPort = 10000;

/// The kernel's ephemeral port range (first, last), where unbound sockets get their port.
inline std::pair<int, int> ephemeral_port_range(const char* path = "/proc/sys/net/ipv4/ip_local_port_range") {
  std::ifstream f(path);
  int lo = 0, hi = 0;
  if (f >> lo >> hi && lo > 0 && hi >= lo) return {lo, hi};
  return {32768, 60999};
}

/// True if a UDP socket binds `port` as LCM's udpm receiver does (SO_REUSEADDR, any address).
inline bool udp_port_bindable(int port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return false;
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_ANY);
  a.sin_port = htons(static_cast<uint16_t>(port));
  const bool ok = ::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
  ::close(fd);
  return ok;
}

/// A random port outside the ephemeral range that binds now (a new one whenever the bind fails).
inline int test_port() {
  const auto [lo, hi] = ephemeral_port_range();
  const int below = std::max(0, lo - kLowestTestPort);    // kLowestTestPort .. lo-1
  const int above = std::max(0, 65535 - std::max(hi, kLowestTestPort - 1));  // hi+1 .. 65535
  if (below + above == 0) throw std::runtime_error("test_port: no port outside the ephemeral range");
  std::random_device rd;
  std::mt19937 rng(rd() ^ (unsigned(::getpid()) * 2654435761u));
  std::uniform_int_distribution<int> pick(0, below + above - 1);
  for (int attempt = 0; attempt < 50; ++attempt) {
    const int k = pick(rng);
    const int port = k < below ? kLowestTestPort + k : std::max(hi, kLowestTestPort - 1) + 1 + (k - below);
    if (udp_port_bindable(port)) return port;
  }
  throw std::runtime_error("test_port: no bindable UDP port after 50 attempts");
}

/// An LCM URL on a private port of its own, so concurrent test runs on one host do not hear each other.
inline std::string test_url() { return "udpm://239.255.76.67:" + std::to_string(test_port()) + "?ttl=0"; }

/// A FixtureNode (six-axis corner mapping, 0.1 m/s and 0.5 rad/s per corner) on a private bus of
/// its own, and an LCM client that feeds it palm poses, gamepad input and other messages and
/// records the twists it publishes.
struct FixtureRig {
  std::string url = test_url();
  psvf::bus::Bus bus{url};
  psvf::bus::FixtureNode node;
  lcm::LCM lc{url};
  std::vector<psvf_lcm::twist_cmd_t> twists;

  explicit FixtureRig(psvf::bus::FixtureOptions o = {})
      : node(bus, psvf::hal::CornerMapping::sixaxis(0.1, 0.5), std::move(o)) {
    lc.subscribe(psvf::bus::channels::kTwist, &FixtureRig::on_twist, this);
  }
  void on_twist(const lcm::ReceiveBuffer*, const std::string&, const psvf_lcm::twist_cmd_t* m) { twists.push_back(*m); }
  /// Publishes `m` on `channel` and delivers it to the node.
  template <class T>
  void send(const char* channel, const T& m) {
    lc.publish(channel, &m);
    bus.handle_until(psvf::bus::monotonic_ns() + 20'000'000);
  }
  /// A palm pose on WAM_PALM, stamped now.
  void pose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
    psvf_lcm::pose_t m{};
    m.utime = psvf::bus::now_utime();
    for (int i = 0; i < 3; ++i) m.position[i] = p[i];
    m.orientation[0] = q.x();
    m.orientation[1] = q.y();
    m.orientation[2] = q.z();
    m.orientation[3] = q.w();
    send(psvf::bus::channels::kWamPalm, m);
  }
  /// A gamepad sample on the gamepad channel, stamped now.
  void gamepad(const std::vector<double>& axes) {
    psvf_lcm::gamepad_t m{};
    m.utime = psvf::bus::now_utime();
    m.num_axes = int(axes.size());
    m.axes = axes;
    send(psvf::bus::channels::kGamepad, m);
  }
  /// Handles the client's messages, 2 ms at a time and at most 50 times, until `done()`.
  template <class Done>
  void receive_until(Done done) {
    for (int i = 0; i < 50 && !done(); ++i) lc.handleTimeout(2);
  }
};
