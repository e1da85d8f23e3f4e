#pragma once
// Helpers shared by the runtime tests that talk over real LCM.
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>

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
