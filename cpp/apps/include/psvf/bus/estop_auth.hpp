#pragma once
/// \file estop_auth.hpp
/// Who may release the e-stop: anyone may engage it; a reset is accepted only with the
/// operator's key — an HMAC-SHA256 (OpenSSL libcrypto) over the reset message, fresh and never
/// seen before (docs/runtime.md, "E-stop authority").
#include <cstdint>
#include <string>
#include <vector>

#include "psvf/bus/bus.hpp"
#include "psvf_lcm/estop_t.hpp"

namespace psvf::bus {

/// Reads the operator's key file: hex text (at least 32 hex digits = 16 bytes; whitespace
/// ignored). Throws std::invalid_argument naming `path` if it is missing, unreadable, not a
/// regular file, readable or writable by group or others (mode must be 0600 or stricter), or not hex.
std::vector<uint8_t> read_estop_key(const std::string& path);

/// HMAC-SHA256 (OpenSSL) of `data` under `key` (32 bytes).
std::vector<uint8_t> hmac_sha256(const std::vector<uint8_t>& key, const std::vector<uint8_t>& data);

/// HMAC-SHA256 under `key` of `m` encoded with its tag set to zeros (the tag of a reset).
std::vector<uint8_t> estop_tag(const psvf_lcm::estop_t& m, const std::vector<uint8_t>& key);

/// Checks e-stop resets against the operator's key and against replay.
class EstopAuthority {
 public:
  /// Seconds a reset's utime may differ from this host's clock.
  static constexpr double kReplayWindow = 5.0;
  /// No key: every reset is refused (the latch then holds until the processes restart).
  EstopAuthority() = default;
  explicit EstopAuthority(std::vector<uint8_t> key) : key_(std::move(key)) {}
  /// kNone if the reset `m` is authentic, within kReplayWindow of `now_utime` and newer than every
  /// reset accepted before; kUnauthorized (no key, wrong tag) or kStale (old, future, replayed)
  /// otherwise. Only the message's own fields are used; the clock is the caller's.
  Reject check_reset(const psvf_lcm::estop_t& m, int64_t now_utime);
  bool has_key() const noexcept { return !key_.empty(); }

 private:
  std::vector<uint8_t> key_;
  int64_t last_utime_ = 0;
  int64_t last_nonce_ = 0;
};

}  // namespace psvf::bus
