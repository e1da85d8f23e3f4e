// The evdev gamepad on a device, read through libevdev. There is no /dev/uinput here, so a fake
// kernel stands in for the device: this program defines read() and ioctl(), and every file
// descriptor open on /dev/null (a character device, as an evdev node is) answers the evdev ioctls
// from a fake device state and reads from a queue of input_event records. libevdev's own calls
// resolve to these definitions (the program exports them), everything else goes to the C library.
#include <dlfcn.h>
#include <gtest/gtest.h>
#include <linux/input.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <cerrno>
#include <cstdarg>
#include <cstring>
#include <deque>
#include <map>
#include <set>
#include <string>

#include "psvf/hal/factory.hpp"
#include "psvf/hal/gamepad_evdev.hpp"

namespace {

struct FakeDevice {
  std::string name = "Sony PLAYSTATION(R)3 Controller";
  std::map<int, input_absinfo> abs;  // code -> info (value = the device's current value)
  std::set<int> keys;                // key codes the device has
  std::set<int> pressed;             // keys down now
  std::deque<input_event> queue;     // events waiting to be read
};
FakeDevice g_dev;

bool is_fake(int fd) {
  struct stat st {};
  return ::fstat(fd, &st) == 0 && S_ISCHR(st.st_mode) && st.st_rdev == makedev(1, 3);  // /dev/null
}

void set_bit(void* buf, std::size_t len, int bit) {
  auto* bytes = static_cast<unsigned char*>(buf);
  if (std::size_t(bit / 8) < len) bytes[bit / 8] |= static_cast<unsigned char>(1u << (bit % 8));
}

int fake_ioctl(unsigned long request, void* arg) {
  if (_IOC_TYPE(request) != 'E') {
    errno = ENOTTY;
    return -1;
  }
  const unsigned nr = _IOC_NR(request);
  const std::size_t len = _IOC_SIZE(request);
  if (nr >= 0x40 && nr < 0x40 + ABS_CNT) {  // EVIOCGABS(code)
    auto it = g_dev.abs.find(int(nr - 0x40));
    if (it == g_dev.abs.end()) {
      errno = EINVAL;
      return -1;
    }
    std::memcpy(arg, &it->second, sizeof(input_absinfo));
    return 0;
  }
  if (nr == 0x01) {  // EVIOCGVERSION
    *static_cast<int*>(arg) = EV_VERSION;
    return 0;
  }
  if (nr == 0x02) {  // EVIOCGID
    input_id id{BUS_USB, 0x054c, 0x0268, 0x0111};
    std::memcpy(arg, &id, sizeof(id));
    return 0;
  }
  if (nr == 0x06) {  // EVIOCGNAME
    std::memset(arg, 0, len);
    std::strncpy(static_cast<char*>(arg), g_dev.name.c_str(), len - 1);
    return int(std::min(len, g_dev.name.size() + 1));
  }
  if (nr == 0x07 || nr == 0x08) {  // EVIOCGPHYS, EVIOCGUNIQ: none
    errno = ENOENT;
    return -1;
  }
  std::memset(arg, 0, len);
  if (nr == 0x18) {  // EVIOCGKEY: keys down now
    for (int k : g_dev.pressed) set_bit(arg, len, k);
  } else if (nr == 0x20 + 0) {  // EVIOCGBIT(0): event types
    set_bit(arg, len, EV_SYN);
    set_bit(arg, len, EV_KEY);
    set_bit(arg, len, EV_ABS);
  } else if (nr == 0x20 + EV_KEY) {
    for (int k : g_dev.keys) set_bit(arg, len, k);
  } else if (nr == 0x20 + EV_ABS) {
    for (const auto& [code, info] : g_dev.abs) set_bit(arg, len, code);
  }  // props, other types, LED, SW: none
  return int(len);
}

input_event ev(int type, int code, int value) {
  input_event e{};
  e.input_event_sec = 2000;
  e.type = static_cast<uint16_t>(type);
  e.code = static_cast<uint16_t>(code);
  e.value = value;
  return e;
}
void push(int type, int code, int value) { g_dev.queue.push_back(ev(type, code, value)); }
void report() { push(EV_SYN, SYN_REPORT, 0); }

// The Sixaxis of the hid-sony driver: sticks and pressure triggers 0..255, except the right stick's
// horizontal axis, given an unusual range here to show the ranges come from the device.
void reset_fake_sixaxis() {
  g_dev = FakeDevice{};
  for (int code : {ABS_X, ABS_Y, ABS_RY}) g_dev.abs[code] = input_absinfo{128, 0, 255, 0, 0, 0};
  g_dev.abs[ABS_RX] = input_absinfo{0, -512, 511, 0, 0, 0};
  for (int code : {ABS_Z, ABS_RZ}) g_dev.abs[code] = input_absinfo{0, 0, 255, 0, 0, 0};
  g_dev.keys = {BTN_SOUTH, BTN_EAST, BTN_NORTH, BTN_WEST, BTN_TL, BTN_TR, BTN_SELECT, BTN_START, BTN_MODE};
}

}  // namespace

extern "C" int ioctl(int fd, unsigned long request, ...) __THROW {
  va_list ap;
  va_start(ap, request);
  void* arg = va_arg(ap, void*);
  va_end(ap);
  if (is_fake(fd)) return fake_ioctl(request, arg);
  using Real = int (*)(int, unsigned long, ...);
  static Real real = reinterpret_cast<Real>(dlsym(RTLD_NEXT, "ioctl"));
  return real(fd, request, arg);
}

extern "C" ssize_t read(int fd, void* buf, size_t n) {
  if (is_fake(fd)) {
    if (g_dev.queue.empty()) {
      errno = EAGAIN;
      return -1;
    }
    std::size_t count = 0;
    auto* out = static_cast<input_event*>(buf);
    while (!g_dev.queue.empty() && (count + 1) * sizeof(input_event) <= n) {
      out[count++] = g_dev.queue.front();
      g_dev.queue.pop_front();
    }
    return static_cast<ssize_t>(count * sizeof(input_event));
  }
  using Real = ssize_t (*)(int, void*, size_t);
  static Real real = reinterpret_cast<Real>(dlsym(RTLD_NEXT, "read"));
  return real(fd, buf, n);
}

using namespace psvf::hal;

TEST(HalEvdevDevice, OpensThroughLibevdevWithTheDevicesNameAndRanges) {
  reset_fake_sixaxis();
  EvdevGamepad pad("/dev/null");
  EXPECT_EQ(pad.device_name(), "Sony PLAYSTATION(R)3 Controller");
  const auto& r = pad.parser().mapping().ranges.at(ABS_RX);
  EXPECT_EQ(r.minimum, -512);
  EXPECT_EQ(r.maximum, 511);
  InputSample s;
  ASSERT_TRUE(pad.poll(1, s));  // the state read at open: sticks centred, triggers released
  ASSERT_EQ(s.axes.size(), 6u);
  for (double a : s.axes) EXPECT_EQ(a, 0.0);
  EXPECT_FALSE(pad.poll(2, s));  // nothing new
  EXPECT_TRUE(pad.ok());

  push(EV_ABS, ABS_X, 255);  // left stick fully right
  push(EV_ABS, ABS_RX, 511);  // right stick fully right (device range)
  report();
  ASSERT_TRUE(pad.poll(3, s));
  EXPECT_DOUBLE_EQ(s.axes[1], 1.0);
  EXPECT_DOUBLE_EQ(s.axes[3], 1.0);
  EXPECT_EQ(pad.resyncs(), 0);
}

TEST(HalEvdevDevice, SynDroppedResynchronisesToTheDevicesState) {
  reset_fake_sixaxis();
  EvdevGamepad pad("/dev/null");
  InputSample s;
  ASSERT_TRUE(pad.poll(1, s));

  push(EV_ABS, ABS_X, 255);
  report();
  ASSERT_TRUE(pad.poll(2, s));
  ASSERT_DOUBLE_EQ(s.axes[1], 1.0);

  // A frame cut short by the kernel: half of it, SYN_DROPPED, then events that were queued after
  // the loss (stale: libevdev discards them and asks the device for its state instead).
  push(EV_ABS, ABS_Y, 0);
  push(EV_SYN, SYN_DROPPED, 0);
  push(EV_ABS, ABS_RX, 511);
  report();
  // What the device holds now: left stick straight up (x back at the centre), L1 down, L2 released.
  g_dev.abs[ABS_X].value = 128;
  g_dev.abs[ABS_Y].value = 0;
  g_dev.pressed = {BTN_TL};

  ASSERT_TRUE(pad.poll(3, s));
  EXPECT_EQ(pad.resyncs(), 1);
  // Expected from the mapping (DoF order: left up, left right, right up, right right, R2 − R1,
  // L2 − L1; dead zone 0.05 of full scale): up = −(2·0/255 − 1) = 1; right = 2·128/255 − 1 ≈ 0.004
  // inside the dead zone; the stale ABS_RX never arrived; L2 − L1 = 0 − 1.
  EXPECT_DOUBLE_EQ(s.axes[0], 1.0);
  EXPECT_EQ(s.axes[1], 0.0);
  EXPECT_EQ(s.axes[3], 0.0);
  EXPECT_DOUBLE_EQ(s.axes[5], -1.0);
  ASSERT_EQ(s.buttons.size(), 9u);
  EXPECT_EQ(s.buttons[4], 1);  // BTN_TL
  EXPECT_EQ(pad.parser().abs_value(ABS_RX), 0);

  // Reading goes on normally after the resynchronisation.
  push(EV_KEY, BTN_TL, 0);
  report();
  ASSERT_TRUE(pad.poll(4, s));
  EXPECT_EQ(s.axes[5], 0.0);
  EXPECT_EQ(s.buttons[4], 0);
  EXPECT_TRUE(pad.ok());
}

TEST(HalEvdevDevice, AFileThatIsNoInputDeviceIsRefusedByName) {
  reset_fake_sixaxis();
  // /dev/zero is a character device that answers no evdev ioctl.
  try {
    EvdevGamepad pad("/dev/zero");
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/zero"), std::string::npos) << e.what();
  }
}
