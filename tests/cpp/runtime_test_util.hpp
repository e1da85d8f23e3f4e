#pragma once
// Helpers shared by the runtime tests that talk over real LCM.
#include <unistd.h>

#include <random>
#include <string>

/// An LCM URL on a random port of its own, so concurrent test runs on one host do not hear each other.
inline std::string test_url() {
  std::random_device rd;
  const int port = 20000 + int((rd() ^ unsigned(::getpid()) * 2654435761u) % 30000u);
  return "udpm://239.255.76.67:" + std::to_string(port) + "?ttl=0";
}
