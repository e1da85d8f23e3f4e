// Input devices: the evdev parser and Sixaxis mapping fed with recorded input_event records
// (the same code a /dev/input device or a uinput test device goes through), the corner
// mapping of paper section III-A, the scripted gamepad and the LCM-log replay.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>
#include <linux/input.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "psvf/hal/corner_mapping.hpp"
#include "psvf/hal/factory.hpp"
#include "psvf/hal/gamepad_evdev.hpp"
#include "psvf/hal/gamepad_sim.hpp"
#include "psvf_lcm/gamepad_t.hpp"

using namespace psvf::hal;

namespace {
input_event ev(int type, int code, int value, long usec = 0) {
  input_event e{};
  e.input_event_sec = 1000;
  e.input_event_usec = usec;
  e.type = static_cast<uint16_t>(type);
  e.code = static_cast<uint16_t>(code);
  e.value = value;
  return e;
}
input_event syn(long usec = 0) { return ev(EV_SYN, SYN_REPORT, 0, usec); }

std::string tmp_path(const std::string& name) {
  return ::testing::TempDir() + "/psvf_" + std::to_string(::getpid()) + "_" + name;
}
}  // namespace

TEST(RuntimeEvdev, SixaxisSticksAndTriggerPairs) {
  EvdevParser p(EvdevMapping::sixaxis());
  // Nothing pressed: sticks centred (128 of 0..255 is 0.0039 off centre, inside the dead zone).
  ASSERT_TRUE(p.feed(syn()));
  for (double a : p.sample().axes) EXPECT_EQ(a, 0.0);
  // Left stick fully up (ABS_Y = 0) and fully right (ABS_X = 255).
  p.feed(ev(EV_ABS, ABS_Y, 0));
  p.feed(ev(EV_ABS, ABS_X, 255));
  EXPECT_FALSE(p.feed(ev(EV_ABS, ABS_RX, 64)));   // right stick a quarter left
  ASSERT_TRUE(p.feed(syn(500)));
  const auto& a = p.sample().axes;
  ASSERT_EQ(a.size(), 6u);
  EXPECT_DOUBLE_EQ(a[0], 1.0);
  EXPECT_DOUBLE_EQ(a[1], 1.0);
  EXPECT_EQ(a[2], 0.0);
  EXPECT_NEAR(a[3], 2.0 * 64.0 / 255.0 - 1.0, 1e-12);
  EXPECT_EQ(p.sample().utime, 1000LL * 1000000 + 500);
  // Right pair: R2 half pressed → +0.5; with R1 (digital) also down → 0.5 − 1 = −0.5.
  p.feed(ev(EV_ABS, ABS_RZ, 255 / 2));
  p.feed(syn());
  EXPECT_NEAR(p.sample().axes[4], 127.0 / 255.0, 1e-12);
  p.feed(ev(EV_KEY, BTN_TR, 1));
  p.feed(syn());
  EXPECT_NEAR(p.sample().axes[4], 127.0 / 255.0 - 1.0, 1e-12);
  // Left pair: L1 alone → −1.
  p.feed(ev(EV_KEY, BTN_TL, 1));
  p.feed(syn());
  EXPECT_DOUBLE_EQ(p.sample().axes[5], -1.0);
  // Buttons: BTN_TL and BTN_TR are published in the button list.
  const auto& m = p.mapping().buttons;
  for (std::size_t i = 0; i < m.size(); ++i)
    EXPECT_EQ(p.sample().buttons[i], (m[i] == BTN_TL || m[i] == BTN_TR) ? 1 : 0) << i;
}

TEST(RuntimeEvdev, DeadZoneAndDroppedFrames) {
  EvdevParser p(EvdevMapping::sixaxis());
  p.feed(ev(EV_ABS, ABS_X, 128 + 5));  // 0.043 < 0.05 dead zone
  p.feed(syn());
  EXPECT_EQ(p.sample().axes[1], 0.0);
  p.feed(ev(EV_ABS, ABS_X, 200));
  p.feed(syn());
  const double before = p.sample().axes[1];
  EXPECT_NEAR(before, 2.0 * 200 / 255.0 - 1.0, 1e-12);
  // SYN_DROPPED: the frame up to the next report is discarded.
  p.feed(ev(EV_SYN, SYN_DROPPED, 0));
  p.feed(ev(EV_ABS, ABS_X, 0));
  EXPECT_FALSE(p.feed(syn()));
  EXPECT_EQ(p.sample().axes[1], before);
  EXPECT_EQ(p.dropped_frames(), 1);
  p.feed(syn());
  EXPECT_DOUBLE_EQ(p.sample().axes[1], -1.0);
}

TEST(RuntimeEvdev, MappingIsConfigurable) {
  EvdevMapping m = EvdevMapping::parse("abs:1:inv;abs:0;abs:5-key:311");
  ASSERT_EQ(m.axes.size(), 3u);
  EXPECT_EQ(m.axes[0].positive.code, ABS_Y);
  EXPECT_TRUE(m.axes[0].positive.invert);
  EXPECT_EQ(m.axes[2].negative.kind, EvdevSource::kKey);
  EXPECT_EQ(m.axes[2].negative.code, BTN_TR);
  m.ranges[ABS_Y] = AbsRange{-32768, 32767};
  EvdevParser p(m);
  p.feed(ev(EV_ABS, ABS_Y, -32768));
  p.feed(syn());
  EXPECT_DOUBLE_EQ(p.sample().axes[0], 1.0);
  for (const char* bad : {"", "abs", "abs:x", "rel:1", "abs:1:up", "key:99999", "abs:1-"}) {
    EXPECT_THROW(EvdevMapping::parse(bad), std::invalid_argument) << bad;
  }
}

TEST(RuntimeEvdev, DeviceReadsRecordedRecordsFrameByFrame) {
  // A file of input_event records goes through EvdevGamepad::poll exactly like a device.
  const std::string path = tmp_path("events.bin");
  {
    std::vector<input_event> rec = {ev(EV_ABS, ABS_Y, 0), syn(10),                       // frame 1
                                    ev(EV_ABS, ABS_Y, 128), ev(EV_ABS, ABS_RY, 255), syn(20),  // frame 2
                                    ev(EV_ABS, ABS_Z, 255), syn(30)};                      // frame 3
    std::ofstream f(path, std::ios::binary);
    f.write(reinterpret_cast<const char*>(rec.data()), std::streamsize(rec.size() * sizeof(input_event)));
  }
  InputOptions o;
  o.backend = "evdev";
  o.device = path;
  auto dev = make_input_device(o);
  EXPECT_EQ(dev->num_axes(), 6);
  InputSample s;
  ASSERT_TRUE(dev->poll(1, s));  // frame 1
  EXPECT_DOUBLE_EQ(s.axes[0], 1.0);
  ASSERT_TRUE(dev->poll(2, s));  // frame 2
  EXPECT_EQ(s.axes[0], 0.0);
  EXPECT_DOUBLE_EQ(s.axes[2], -1.0);
  ASSERT_TRUE(dev->poll(3, s));  // frame 3
  EXPECT_DOUBLE_EQ(s.axes[5], 1.0);
  EXPECT_FALSE(dev->poll(4, s));
  EXPECT_FALSE(dev->ok());
  std::remove(path.c_str());
  EXPECT_THROW(EvdevGamepad("/nonexistent/event99"), std::invalid_argument);
}

TEST(RuntimeCorners, SixaxisCornersAreOrthonormalPerSubspace) {
  const Eigen::Matrix3d b = CornerMapping::corner_basis();
  EXPECT_TRUE((b.transpose() * b).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  EXPECT_TRUE(b.col(0).isApprox(Eigen::Vector3d::Ones() / std::sqrt(3.0)));
  CornerMapping m = CornerMapping::sixaxis(0.1, 0.5);
  const Eigen::MatrixXd& M = m.matrix();
  // Stick up -> toward the (1,1,1) corner at 0.1 m/s.
  Eigen::Matrix<double, 6, 1> phi;
  double a[6] = {1, 0, 0, 0, 0, 0};
  ASSERT_TRUE(m.map(a, 6, phi));
  EXPECT_TRUE(phi.head<3>().isApprox(Eigen::Vector3d::Ones() * 0.1 / std::sqrt(3.0)));
  EXPECT_TRUE(phi.tail<3>().isZero());
  // Right trigger pair -> simultaneous yaw, pitch and roll (the angular (1,1,1) corner).
  double r[6] = {0, 0, 0, 0, 1, 0};
  m.map(r, 6, phi);
  EXPECT_TRUE(phi.head<3>().isZero());
  EXPECT_TRUE(phi.tail<3>().isApprox(Eigen::Vector3d::Ones() * 0.5 / std::sqrt(3.0)));
  // Three linear and three angular input DoF, spanning each subspace.
  Eigen::Matrix3d lin = M.topLeftCorner(3, 3) / 0.1, ang = M.bottomRightCorner(3, 3) / 0.5;
  EXPECT_NEAR(std::abs(lin.determinant()), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(ang.determinant()), 1.0, 1e-12);
  EXPECT_TRUE(M.topRightCorner(3, 3).isZero());
  EXPECT_TRUE(M.bottomLeftCorner(3, 3).isZero());
  double nan[6] = {std::nan(""), 0, 0, 0, 0, 0};
  EXPECT_FALSE(m.map(nan, 6, phi));
  EXPECT_TRUE(phi.isZero());
}

TEST(RuntimeCorners, BadCornersAreNamed) {
  Eigen::MatrixXd mixed = Eigen::MatrixXd::Zero(6, 1);
  mixed(0, 0) = 1;
  mixed(4, 0) = 1;
  EXPECT_THROW(CornerMapping(mixed, 0.1, 0.5), std::invalid_argument);
  EXPECT_THROW(CornerMapping(Eigen::MatrixXd::Zero(6, 1), 0.1, 0.5), std::invalid_argument);
  EXPECT_THROW(CornerMapping(Eigen::MatrixXd::Identity(5, 5), 0.1, 0.5), std::invalid_argument);
  EXPECT_THROW(CornerMapping(Eigen::MatrixXd::Identity(6, 6), -0.1, 0.5), std::invalid_argument);
}

TEST(RuntimeGamepadSim, KeyframesHoldAndSampleAtTheRate) {
  ScriptedGamepad g(std::vector<ScriptedGamepad::Keyframe>{{0.0, {0.0, 0.5}}, {1.0, {1.0, -1.0}}}, 100.0);
  InputSample s;
  const int64_t t0 = 5'000'000;
  ASSERT_TRUE(g.poll(t0, s));
  EXPECT_EQ(s.axes, (std::vector<double>{0.0, 0.5}));
  EXPECT_FALSE(g.poll(t0 + 5'000, s));  // next sample due after 10 ms
  ASSERT_TRUE(g.poll(t0 + 10'000, s));
  ASSERT_TRUE(g.poll(t0 + 1'000'000, s));
  EXPECT_EQ(s.axes, (std::vector<double>{1.0, -1.0}));
  using Keys = std::vector<ScriptedGamepad::Keyframe>;
  EXPECT_THROW(ScriptedGamepad(Keys{{0.0, {2.0}}}), std::invalid_argument);
  EXPECT_THROW(ScriptedGamepad(Keys{{1.0, {0.0}}, {0.5, {0.0}}}), std::invalid_argument);
  EXPECT_THROW(ScriptedGamepad(std::vector<ScriptedGamepad::Keyframe>{}), std::invalid_argument);
}

TEST(RuntimeGamepadSim, CsvRecording) {
  const std::string path = tmp_path("script.csv");
  {
    std::ofstream f(path);
    f << "# t, a1, a2\n0.0, 0.1, 0.2\n0.5, -0.3, 0.4  # later\n";
  }
  auto g = ScriptedGamepad::from_csv(path);
  EXPECT_EQ(g->num_axes(), 2);
  EXPECT_EQ(g->axes_at(0.49), (std::vector<double>{0.1, 0.2}));
  EXPECT_EQ(g->axes_at(0.6), (std::vector<double>{-0.3, 0.4}));
  {
    std::ofstream f(path);
    f << "0.0, 0.1\n0.5, zz\n";
  }
  try {
    ScriptedGamepad::from_csv(path);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("line 2"), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}

TEST(RuntimeGamepadReplay, ReplaysTheLoggedChannelWithItsTiming) {
  const std::string path = tmp_path("gamepad.lcm");
  {
    lcm::LogFile log(path, "w");
    ASSERT_TRUE(log.good());
    for (int i = 0; i < 5; ++i) {
      psvf_lcm::gamepad_t g{};
      g.utime = i;
      g.num_axes = 2;
      g.axes = {0.1 * i, -0.1 * i};
      std::vector<uint8_t> buf(g.getEncodedSize());
      g.encode(buf.data(), 0, int(buf.size()));
      lcm::LogEvent e{};
      e.eventnum = i;
      e.timestamp = 1'000'000 + i * 20'000;  // 20 ms apart
      e.channel = i == 2 ? "OTHER" : "PSVF_GAMEPAD";
      e.datalen = int(buf.size());
      e.data = buf.data();
      log.writeEvent(&e);
    }
  }
  ReplayGamepad r(path);
  EXPECT_EQ(r.size(), 4u);  // the OTHER event is not replayed
  InputSample s;
  ASSERT_TRUE(r.poll(100, s));
  EXPECT_DOUBLE_EQ(s.axes[0], 0.0);
  EXPECT_FALSE(r.poll(100 + 10'000, s));
  ASSERT_TRUE(r.poll(100 + 20'000, s));
  EXPECT_DOUBLE_EQ(s.axes[0], 0.1);
  ASSERT_TRUE(r.poll(100 + 80'000, s));  // samples 3 and 4 due: the latest wins
  EXPECT_DOUBLE_EQ(s.axes[0], 0.4);
  EXPECT_FALSE(r.ok());
  std::remove(path.c_str());
  EXPECT_THROW(ReplayGamepad("/nonexistent.lcm"), std::invalid_argument);
}
