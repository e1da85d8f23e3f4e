#include "psvf/bus/estop_auth.hpp"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <sys/stat.h>

#include <cctype>
#include <cmath>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

namespace psvf::bus {

std::vector<uint8_t> read_estop_key(const std::string& path) {
  const std::string who = "estop key file " + path;
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw std::invalid_argument(who + ": does not exist (create it with `psvf estop --init-key`)");
  if (!S_ISREG(st.st_mode)) throw std::invalid_argument(who + ": not a regular file");
  if (st.st_mode & 077) {
    std::ostringstream os;
    os << who << ": readable or writable by others (mode " << std::oct << (st.st_mode & 0777)
       << "); it must be 600: chmod 600 " << path;
    throw std::invalid_argument(os.str());
  }
  std::ifstream f(path);
  if (!f) throw std::invalid_argument(who + ": cannot be read");
  std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  std::string hex;
  for (char c : text) {
    if (std::isspace(static_cast<unsigned char>(c))) continue;
    if (!std::isxdigit(static_cast<unsigned char>(c))) throw std::invalid_argument(who + ": not hexadecimal text");
    hex += c;
  }
  if (hex.size() % 2 != 0 || hex.size() < 32)
    throw std::invalid_argument(who + ": expected an even number (at least 32) of hex digits, got " +
                                std::to_string(hex.size()));
  std::vector<uint8_t> key(hex.size() / 2);
  for (std::size_t i = 0; i < key.size(); ++i) key[i] = static_cast<uint8_t>(std::stoi(hex.substr(2 * i, 2), nullptr, 16));
  return key;
}

std::vector<uint8_t> hmac_sha256(const std::vector<uint8_t>& key, const std::vector<uint8_t>& data) {
  std::vector<uint8_t> out(EVP_MAX_MD_SIZE);
  unsigned int len = 0;
  if (!HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()), data.data(), data.size(), out.data(), &len))
    throw std::runtime_error("hmac_sha256: OpenSSL HMAC failed");
  out.resize(len);
  return out;
}

std::vector<uint8_t> estop_tag(const psvf_lcm::estop_t& m, const std::vector<uint8_t>& key) {
  psvf_lcm::estop_t z = m;
  for (auto& b : z.tag) b = 0;
  std::vector<uint8_t> buf(static_cast<std::size_t>(z.getEncodedSize()));
  z.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return hmac_sha256(key, buf);
}

Reject EstopAuthority::check_reset(const psvf_lcm::estop_t& m, int64_t now_utime) {
  if (key_.empty()) return Reject::kUnauthorized;
  std::vector<uint8_t> expected;
  try {
    expected = estop_tag(m, key_);
  } catch (...) {
    return Reject::kUnauthorized;
  }
  if (expected.size() != sizeof(m.tag) || CRYPTO_memcmp(expected.data(), m.tag, sizeof(m.tag)) != 0)
    return Reject::kUnauthorized;
  // Authentic: now fresh and new. Each accepted reset raises the floor, so a replay of it (or of
  // any earlier one) is refused, and the window bounds what a restarted receiver would accept.
  if (!(std::abs(double(now_utime) - double(m.utime)) <= kReplayWindow * 1e6)) return Reject::kStale;
  if (m.utime < last_utime_ || (m.utime == last_utime_ && m.nonce == last_nonce_)) return Reject::kStale;
  last_utime_ = m.utime;
  last_nonce_ = m.nonce;
  return Reject::kNone;
}

}  // namespace psvf::bus
