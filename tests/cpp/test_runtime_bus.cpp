// The bus helpers: the length guard in front of the generated decoders, guarded decoding of
// garbage, the option reader and the statistics.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include "psvf/bus/bus.hpp"
#include "psvf/bus/validate.hpp"
#include "runtime_test_util.hpp"

using namespace psvf::bus;

namespace {
template <class T>
std::vector<uint8_t> encode(const T& m) {
  std::vector<uint8_t> buf(m.getEncodedSize());
  EXPECT_EQ(m.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  return buf;
}
void put_be32(std::vector<uint8_t>& b, int offset, int32_t v) {
  uint32_t u = static_cast<uint32_t>(v);
  b[offset] = u >> 24;
  b[offset + 1] = (u >> 16) & 0xff;
  b[offset + 2] = (u >> 8) & 0xff;
  b[offset + 3] = u & 0xff;
}
psvf_lcm::joint_state_t state(int n) {
  psvf_lcm::joint_state_t m;
  m.utime = 42;
  m.num_joints = n;
  m.seq = 7;
  m.position.assign(n, 0.1);
  m.velocity.assign(n, 0.2);
  m.effort.assign(n, 0.3);
  return m;
}
}  // namespace

TEST(RuntimeBus, LengthFieldsSitRightAfterTheUtime) {
  // The guard reads the lengths at byte 16 (after fingerprint and utime): check that against
  // the generated encoder for every type with arrays.
  auto js = encode(state(7));
  EXPECT_EQ((js[16] << 24) | (js[17] << 16) | (js[18] << 8) | js[19], 7);
  psvf_lcm::gamepad_t g;
  g.num_axes = 6;
  g.axes.assign(6, 0.5);
  g.num_buttons = 3;
  g.buttons.assign(3, 1);
  auto gb = encode(g);
  EXPECT_EQ(gb[19], 6);
  EXPECT_EQ(gb[23], 3);
  psvf_lcm::target_set_t t{};
  t.num_points = 2;
  t.points.assign(2, std::vector<double>(3, 0.0));
  t.num_orientations = 1;
  t.orientations.assign(1, {0, 0, 0, 1});
  auto tb = encode(t);
  EXPECT_EQ(tb[19], 2);
  EXPECT_EQ(tb[23], 1);
  psvf_lcm::fixture_vectors_t f{};
  f.m = 5;
  f.delta_star.assign(6, std::vector<double>(5, 1.0));
  f.num_picked = 2;
  f.picked = {1, 3};
  auto fb = encode(f);
  EXPECT_EQ(fb[19], 5);
  EXPECT_EQ(fb[23], 2);
  psvf_lcm::status_t s{};
  s.num_counters = 1;
  s.counter_names = {"a"};
  s.counter_values = {1};
  s.num_faults = 1;
  s.faults = {"f"};
  s.num_roles = 2;
  s.roles = {"WAM_STATE", "TARGET_POSE"};
  auto sb = encode(s);
  EXPECT_EQ(sb[19], 1);
  EXPECT_EQ(sb[23], 1);
  EXPECT_EQ(sb[27], 2);
  // Valid messages pass the guard.
  EXPECT_TRUE(lengths_fit(js.data(), int(js.size()), wire_lengths<psvf_lcm::joint_state_t>()));
  EXPECT_TRUE(lengths_fit(gb.data(), int(gb.size()), wire_lengths<psvf_lcm::gamepad_t>()));
  EXPECT_TRUE(lengths_fit(tb.data(), int(tb.size()), wire_lengths<psvf_lcm::target_set_t>()));
  EXPECT_TRUE(lengths_fit(fb.data(), int(fb.size()), wire_lengths<psvf_lcm::fixture_vectors_t>()));
  EXPECT_TRUE(lengths_fit(sb.data(), int(sb.size()), wire_lengths<psvf_lcm::status_t>()));
}

TEST(RuntimeBus, GuardRejectsLengthsTheBufferCannotHold) {
  auto b = encode(state(7));
  psvf_lcm::joint_state_t out;
  EXPECT_EQ(safe_decode(b.data(), static_cast<int>(b.size()), out), Reject::kNone);
  EXPECT_EQ(out.position.size(), 7u);
  for (int32_t bad : {8, 1000, 0x7fffffff, -1, std::numeric_limits<int32_t>::min()}) {
    auto c = b;
    put_be32(c, 16, bad);
    EXPECT_FALSE(lengths_fit(c.data(), static_cast<int>(c.size()), wire_lengths<psvf_lcm::joint_state_t>())) << bad;
    EXPECT_EQ(safe_decode(c.data(), static_cast<int>(c.size()), out), Reject::kBadLengths) << bad;
  }
  // A shorter length is within the buffer: the decoder itself then rejects or accepts it,
  // without allocating more than the buffer's size.
  auto c = b;
  put_be32(c, 16, 3);
  EXPECT_NE(safe_decode(c.data(), static_cast<int>(c.size()), out), Reject::kBadLengths);
  // Truncated buffers.
  for (int len : {0, 4, 8, 12, 19, static_cast<int>(b.size()) - 1})
    EXPECT_NE(safe_decode(b.data(), len, out), Reject::kNone) << len;
}

TEST(RuntimeBus, RandomBytesNeverDecodeNorThrow) {
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> byte(0, 255), len(0, 600);
  psvf_lcm::status_t s;
  psvf_lcm::target_set_t t;
  psvf_lcm::joint_command_t c;
  const auto fp_c = encode(psvf_lcm::joint_command_t{});
  int accepted = 0;
  for (int i = 0; i < 20000; ++i) {
    std::vector<uint8_t> b(len(rng));
    for (auto& x : b) x = static_cast<uint8_t>(byte(rng));
    // Half of them carry a valid fingerprint, so the length guard and the decoder get exercised.
    if (i % 2 && b.size() >= 8) std::memcpy(b.data(), fp_c.data(), 8);
    const int n = static_cast<int>(b.size());
    EXPECT_NE(safe_decode(b.data(), n, s), Reject::kNone);
    EXPECT_NE(safe_decode(b.data(), n, t), Reject::kNone);
    if (safe_decode(b.data(), n, c) == Reject::kNone) ++accepted;
  }
  // A random payload behind a valid fingerprint decodes only if its lengths happen to fit exactly.
  EXPECT_LT(accepted, 50);
}

TEST(RuntimeBus, ValidationRejectsNonFiniteAndOutOfRange) {
  psvf_lcm::twist_cmd_t t{};
  t.seq = 1;
  EXPECT_EQ(validate(t, TwistLimits{}), Reject::kNone);
  t.v[4] = std::nan("");
  EXPECT_EQ(validate(t, TwistLimits{}), Reject::kNonFinite);
  t.v[4] = 0.0;
  t.phi[0] = INFINITY;
  EXPECT_EQ(validate(t, TwistLimits{}), Reject::kNonFinite);
  t.phi[0] = 0.0;
  t.v[0] = 0.6;  // > 0.5 m/s
  EXPECT_EQ(validate(t, TwistLimits{}), Reject::kOutOfRange);
  t.v[0] = 0.0;
  t.v[5] = 2.5;  // > 2 rad/s
  EXPECT_EQ(validate(t, TwistLimits{}), Reject::kOutOfRange);

  Eigen::VectorXd lo = Eigen::VectorXd::Constant(7, -1.0), hi = -lo, vmax = Eigen::VectorXd::Constant(7, 2.0);
  auto s = state(7);
  EXPECT_EQ(validate(s, lo, hi, vmax), Reject::kNone);
  s.position[3] = 1.5;  // beyond the limit + 0.2 margin
  EXPECT_EQ(validate(s, lo, hi, vmax), Reject::kOutOfRange);
  s = state(6);
  EXPECT_EQ(validate(s, lo, hi, vmax), Reject::kOutOfRange);
  s = state(7);
  s.effort[0] = std::nan("");
  EXPECT_EQ(validate(s, lo, hi, vmax), Reject::kNonFinite);

  psvf_lcm::gamepad_t g{};
  g.num_axes = 2;
  g.axes = {0.5, -1.0};
  EXPECT_EQ(validate(g), Reject::kNone);
  g.axes[1] = -1.5;
  EXPECT_EQ(validate(g), Reject::kOutOfRange);
  g.axes[1] = std::nan("");
  EXPECT_EQ(validate(g), Reject::kNonFinite);

  psvf_lcm::pose_t p{};
  p.orientation[3] = 1.0;
  EXPECT_EQ(validate(p), Reject::kNone);
  p.orientation[3] = 0.5;
  EXPECT_EQ(validate(p), Reject::kOutOfRange);
}

TEST(RuntimeBus, ArgsParseAndNameBadValues) {
  const char* argv[] = {"prog", "--a", "1.5", "--flag", "--list=1,2,3", "--bad", "x"};
  Args args(7, const_cast<char**>(argv));
  EXPECT_DOUBLE_EQ(args.num("a", 0.0), 1.5);
  EXPECT_TRUE(args.has("flag"));
  EXPECT_EQ(args.nums("list", {}), (std::vector<double>{1, 2, 3}));
  EXPECT_DOUBLE_EQ(args.num("missing", 7.0), 7.0);
  try {
    args.num("bad", 0.0);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--bad"), std::string::npos);
  }
  const char* argv2[] = {"prog", "--typo", "3"};
  Args a2(3, const_cast<char**>(argv2));
  EXPECT_EQ(a2.unused(), std::vector<std::string>{"typo"});
}

TEST(RuntimeBus, SampleStatsPercentiles) {
  SampleStats s(1000);
  for (int i = 1; i <= 101; ++i) s.add(i);
  EXPECT_DOUBLE_EQ(s.percentile(50), 51.0);
  EXPECT_DOUBLE_EQ(s.percentile(99), 100.0);
  EXPECT_DOUBLE_EQ(s.percentile(0), 1.0);
  EXPECT_DOUBLE_EQ(s.max(), 101.0);
  EXPECT_DOUBLE_EQ(s.mean(), 51.0);
  EXPECT_TRUE(std::isnan(SampleStats(4).percentile(50)));
}

TEST(RuntimeBus, StatusChannelNames) {
  EXPECT_EQ(status_channel("psvf-wam-control"), "PSVF_STATUS_PSVF_WAM_CONTROL");
  EXPECT_EQ(status_channel("psvf-hal"), "PSVF_STATUS_PSVF_HAL");
}

// Test ports never come from the kernel's ephemeral range (where another program's unbound
// socket can take the port between our draw and LCM's bind), and a port that does not bind
// is replaced by a new draw.
TEST(RuntimeTestPorts, DrawnOutsideTheEphemeralRangeAndBindable) {
  const auto [lo, hi] = ephemeral_port_range();
  for (int i = 0; i < 500; ++i) {
    const int p = test_port();
    ASSERT_TRUE(p >= kLowestTestPort && p <= 65535) << p;
    ASSERT_TRUE(p < lo || p > hi) << p << " is inside " << lo << "-" << hi;
  }
  const std::string url = test_url();
  const int port = std::stoi(url.substr(url.rfind(':') + 1));
  EXPECT_TRUE(port < lo || port > hi) << url;
  EXPECT_NE(url.find("?ttl=0"), std::string::npos);
}

TEST(RuntimeTestPorts, APortHeldWithoutReuseDoesNotBind) {
  // What the retry relies on: a port held by a socket without SO_REUSEADDR fails our probe.
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_ANY);
  a.sin_port = 0;
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0);
  socklen_t len = sizeof a;
  ASSERT_EQ(::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len), 0);
  EXPECT_FALSE(udp_port_bindable(ntohs(a.sin_port)));
  ::close(fd);
  EXPECT_TRUE(udp_port_bindable(ntohs(a.sin_port)));
}

namespace {
long resident_bytes() {  // this process's RSS, from /proc/self/statm
  long pages_total = 0, pages_resident = 0;
  FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return -1;
  const int got = std::fscanf(f, "%ld %ld", &pages_total, &pages_resident);
  std::fclose(f);
  return got == 2 ? pages_resident * ::sysconf(_SC_PAGESIZE) : -1;
}
}  // namespace

// The growth of 0.35 MB per 30 s that psvf-hal and psvf-wam-control showed was their loop
// statistics filling reserved-but-untouched buffers (3-4 x 200000 samples, 8 bytes each, at
// 500 Hz), not a leak: it stopped once they were full. Now the buffer is touched when it is made,
// so filling it costs no page (and no page fault in the loop).
TEST(RuntimeBus, SampleStatsTouchesItsBufferUpFrontAndKeepsTheFirstSamples) {
  const long before_construction = resident_bytes();
  SampleStats s(200000);
  const long after_construction = resident_bytes();
  for (int i = 0; i < 250000; ++i) s.add(double(i));
  const long after_filling = resident_bytes();
  ASSERT_GT(before_construction, 0);
  EXPECT_GE(after_construction - before_construction, 1'400'000);  // 1.6 MB: resident at once
  EXPECT_LT(after_filling - after_construction, 100'000);          // filling it costs nothing more
  EXPECT_EQ(s.size(), 200000u);
  EXPECT_EQ(s.capacity(), 200000u);
  EXPECT_EQ(s.max(), 199999.0);  // the first 200000 kept, the rest dropped
  EXPECT_DOUBLE_EQ(s.mean(), 199999.0 / 2.0);
  EXPECT_DOUBLE_EQ(s.percentile(0), 0.0);
}
