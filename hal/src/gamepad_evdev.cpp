#include "psvf/hal/gamepad_evdev.hpp"

#include <dirent.h>
#include <libevdev/libevdev.h>
#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace psvf::hal {

namespace {

EvdevSource parse_source(const std::string& s, const std::string& whole) {
  EvdevSource src;
  std::vector<std::string> parts;
  std::stringstream ss(s);
  std::string p;
  while (std::getline(ss, p, ':')) parts.push_back(p);
  auto bad = [&]() {
    return std::invalid_argument("evdev mapping: bad source '" + s + "' in '" + whole +
                                 "' (expected abs:<code>[:inv] or key:<code>)");
  };
  if (parts.size() < 2 || parts.size() > 3) throw bad();
  if (parts[0] == "abs") {
    src.kind = EvdevSource::kAbs;
  } else if (parts[0] == "key") {
    src.kind = EvdevSource::kKey;
  } else {
    throw bad();
  }
  try {
    std::size_t pos = 0;
    src.code = std::stoi(parts[1], &pos, 0);
    if (pos != parts[1].size()) throw bad();
  } catch (const std::invalid_argument&) {
    throw bad();
  } catch (const std::out_of_range&) {
    throw bad();
  }
  const int limit = src.kind == EvdevSource::kAbs ? ABS_CNT : KEY_CNT;
  if (src.code < 0 || src.code >= limit) throw bad();
  if (parts.size() == 3) {
    if (parts[2] != "inv") throw bad();
    src.invert = true;
  }
  return src;
}

}  // namespace

EvdevMapping EvdevMapping::sixaxis() {
  EvdevMapping m;
  auto abs = [](int code, bool inv = false) { return EvdevSource{EvdevSource::kAbs, code, inv}; };
  auto key = [](int code) { return EvdevSource{EvdevSource::kKey, code, false}; };
  m.axes = {
      {abs(ABS_Y, true), {}, 0.05},           // left stick up
      {abs(ABS_X), {}, 0.05},                 // left stick right
      {abs(ABS_RY, true), {}, 0.05},          // right stick up
      {abs(ABS_RX), {}, 0.05},                // right stick right
      {abs(ABS_RZ), key(BTN_TR), 0.02},       // right pair: R2 pressure - R1
      {abs(ABS_Z), key(BTN_TL), 0.02},        // left pair:  L2 pressure - L1
  };
  m.buttons = {BTN_SOUTH, BTN_EAST, BTN_NORTH, BTN_WEST, BTN_TL, BTN_TR, BTN_SELECT, BTN_START, BTN_MODE};
  for (int code : {ABS_X, ABS_Y, ABS_Z, ABS_RX, ABS_RY, ABS_RZ}) m.ranges[code] = AbsRange{0, 255};
  return m;
}

EvdevMapping EvdevMapping::parse(const std::string& spec) {
  EvdevMapping m = sixaxis();
  m.axes.clear();
  std::stringstream ss(spec);
  std::string dof;
  while (std::getline(ss, dof, ';')) {
    if (dof.empty()) continue;
    EvdevAxisMap a;
    auto dash = dof.find('-');
    a.positive = parse_source(dof.substr(0, dash), spec);
    if (dash != std::string::npos) a.negative = parse_source(dof.substr(dash + 1), spec);
    m.axes.push_back(a);
  }
  if (m.axes.empty()) throw std::invalid_argument("evdev mapping: no DoF in '" + spec + "'");
  return m;
}

EvdevParser::EvdevParser(EvdevMapping mapping) : mapping_(std::move(mapping)) {
  sample_.axes.assign(mapping_.axes.size(), 0.0);
  sample_.buttons.assign(mapping_.buttons.size(), 0);
  // Centred axes start at the middle of their range.
  for (const auto& [code, r] : mapping_.ranges)
    if (code >= 0 && code < ABS_CNT) abs_[code] = (r.minimum + r.maximum) / 2;
  for (const auto& a : mapping_.axes) {
    if (a.negative.kind != EvdevSource::kNone) {
      // Pair members are triggers: they rest at their minimum.
      for (const auto* s : {&a.positive, &a.negative})
        if (s->kind == EvdevSource::kAbs) {
          auto it = mapping_.ranges.find(s->code);
          abs_[s->code] = it == mapping_.ranges.end() ? 0 : it->second.minimum;
        }
    }
  }
}

int EvdevParser::abs_value(int code) const noexcept {
  return (code >= 0 && code < ABS_CNT) ? abs_[code] : 0;
}

double EvdevParser::source_value(const EvdevSource& s, bool centred) const noexcept {
  double v = 0.0;
  if (s.kind == EvdevSource::kKey) {
    v = keys_[s.code] ? 1.0 : 0.0;
  } else if (s.kind == EvdevSource::kAbs) {
    AbsRange r{0, 255};
    auto it = mapping_.ranges.find(s.code);
    if (it != mapping_.ranges.end()) r = it->second;
    double span = double(r.maximum) - double(r.minimum);
    if (span <= 0.0) return 0.0;
    double u = (double(abs_[s.code]) - double(r.minimum)) / span;  // 0..1
    u = std::clamp(u, 0.0, 1.0);
    v = centred ? 2.0 * u - 1.0 : u;
  }
  return s.invert ? -v : v;
}

bool EvdevParser::feed(const input_event& ev) noexcept {
  switch (ev.type) {
    case EV_ABS:
      if (ev.code < ABS_CNT) abs_[ev.code] = ev.value;
      return false;
    case EV_KEY:
      if (ev.code < KEY_CNT) keys_[ev.code] = ev.value != 0;
      return false;
    case EV_SYN:
      if (ev.code == SYN_DROPPED) {
        dropping_ = true;
        ++dropped_;
        return false;
      }
      if (ev.code != SYN_REPORT) return false;
      if (dropping_) {  // state after a drop is unknown until the next full report
        dropping_ = false;
        return false;
      }
      break;
    default:
      return false;
  }
  sample_.utime = int64_t(ev.input_event_sec) * 1'000'000 + int64_t(ev.input_event_usec);
  for (std::size_t i = 0; i < mapping_.axes.size(); ++i) {
    const auto& a = mapping_.axes[i];
    const bool pair = a.negative.kind != EvdevSource::kNone;
    double v = source_value(a.positive, !pair) - (pair ? source_value(a.negative, false) : 0.0);
    v = std::clamp(v, -1.0, 1.0);
    if (std::abs(v) < a.dead_zone) v = 0.0;
    sample_.axes[i] = v;
  }
  for (std::size_t i = 0; i < mapping_.buttons.size(); ++i) {
    int code = mapping_.buttons[i];
    sample_.buttons[i] = (code >= 0 && code < KEY_CNT) ? keys_[code] : 0;
  }
  ++frames_;
  return true;
}

// ---------------------------------------------------------------- device

namespace {
// Opens `path` as an evdev device through libevdev; nullptr (fd closed) if it is not one.
libevdev* open_evdev(const std::string& path, int& fd) {
  fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return nullptr;
  libevdev* dev = nullptr;
  if (libevdev_new_from_fd(fd, &dev) < 0) {
    ::close(fd);
    fd = -1;
    return nullptr;
  }
  return dev;
}
}  // namespace

std::string EvdevGamepad::find_device() {
  std::vector<std::string> paths;
  if (DIR* d = opendir("/dev/input")) {
    while (dirent* e = readdir(d)) {
      if (std::strncmp(e->d_name, "event", 5) == 0) paths.push_back(std::string("/dev/input/") + e->d_name);
    }
    closedir(d);
  }
  std::sort(paths.begin(), paths.end());
  std::string fallback;
  for (const auto& p : paths) {
    int fd = -1;
    libevdev* dev = open_evdev(p, fd);
    if (!dev) continue;
    const std::string n = libevdev_get_name(dev) ? libevdev_get_name(dev) : "";
    const bool sticks = libevdev_has_event_code(dev, EV_ABS, ABS_X) && libevdev_has_event_code(dev, EV_ABS, ABS_RX);
    libevdev_free(dev);
    ::close(fd);
    if (n.find("PLAYSTATION(R)3") != std::string::npos || n.find("Sixaxis") != std::string::npos ||
        n.find("SIXAXIS") != std::string::npos)
      return p;
    if (fallback.empty() && sticks) fallback = p;
  }
  return fallback;
}

EvdevGamepad::EvdevGamepad(const std::string& path, EvdevMapping mapping)
    : path_(path == "auto" ? find_device() : path), parser_(EvdevMapping{}) {
  if (path_.empty()) throw std::invalid_argument("evdev device 'auto': no gamepad found under /dev/input");
  fd_ = ::open(path_.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0)
    throw std::invalid_argument("evdev device '" + path_ + "': cannot be opened: " + std::strerror(errno));
  struct stat st {};
  fstat(fd_, &st);
  is_device_ = S_ISCHR(st.st_mode);
  if (is_device_) {
    if (int rc = libevdev_new_from_fd(fd_, &dev_); rc < 0) {
      ::close(fd_);
      fd_ = -1;
      throw std::invalid_argument("evdev device '" + path_ + "': not an input device: " + std::strerror(-rc));
    }
    if (const char* n = libevdev_get_name(dev_)) device_name_ = n;
    // Take the axis ranges from the device.
    auto fill = [&](const EvdevSource& s) {
      if (s.kind != EvdevSource::kAbs) return;
      const input_absinfo* info = libevdev_get_abs_info(dev_, static_cast<unsigned>(s.code));
      if (info && info->maximum > info->minimum) mapping.ranges[s.code] = AbsRange{info->minimum, info->maximum};
    };
    for (const auto& a : mapping.axes) {
      fill(a.positive);
      fill(a.negative);
    }
  }
  parser_ = EvdevParser(std::move(mapping));
  if (is_device_) {
    // Start from the device's current state (libevdev read it at open).
    input_event ev{};
    for (int code = 0; code < ABS_CNT; ++code) {
      if (!libevdev_has_event_code(dev_, EV_ABS, static_cast<unsigned>(code))) continue;
      ev.type = EV_ABS;
      ev.code = static_cast<uint16_t>(code);
      ev.value = libevdev_get_event_value(dev_, EV_ABS, static_cast<unsigned>(code));
      parser_.feed(ev);
    }
    for (int code = 0; code < KEY_CNT; ++code) {
      if (!libevdev_has_event_code(dev_, EV_KEY, static_cast<unsigned>(code))) continue;
      ev.type = EV_KEY;
      ev.code = static_cast<uint16_t>(code);
      ev.value = libevdev_get_event_value(dev_, EV_KEY, static_cast<unsigned>(code));
      parser_.feed(ev);
    }
    input_event syn{};
    syn.type = EV_SYN;
    syn.code = SYN_REPORT;
    parser_.feed(syn);
  }
}

EvdevGamepad::~EvdevGamepad() {
  if (dev_) libevdev_free(dev_);
  if (fd_ >= 0) ::close(fd_);
}

bool EvdevGamepad::poll(int64_t utime, InputSample& out) noexcept {
  if (fd_ < 0) return false;
  bool got = !started_;  // the first poll reports the state read at open
  started_ = true;
  if (!is_device_) {
    // A file of recorded records: one complete frame per poll, so frames keep their spacing.
    input_event ev{};
    for (;;) {
      ssize_t n = ::read(fd_, &ev, sizeof(ev));
      if (n < 0 && errno == EINTR) continue;
      if (n != static_cast<ssize_t>(sizeof(ev))) {
        ok_ = false;  // end of the recording (or a torn record)
        break;
      }
      if (parser_.feed(ev)) {
        got = true;
        break;
      }
    }
  } else {
    input_event ev{};
    for (;;) {
      int rc = libevdev_next_event(dev_, LIBEVDEV_READ_FLAG_NORMAL, &ev);
      if (rc == LIBEVDEV_READ_STATUS_SYNC) {
        // The kernel dropped events (ev is the SYN_DROPPED): libevdev hands over the difference
        // between its state and the device's, ending in a SYN_REPORT; the frame that was cut
        // short is never reported.
        ++resyncs_;
        while ((rc = libevdev_next_event(dev_, LIBEVDEV_READ_FLAG_SYNC, &ev)) == LIBEVDEV_READ_STATUS_SYNC)
          if (parser_.feed(ev)) got = true;
        if (rc == -EAGAIN) continue;  // synchronised: read on
      }
      if (rc == LIBEVDEV_READ_STATUS_SUCCESS) {
        if (parser_.feed(ev)) got = true;
        continue;
      }
      if (rc != -EAGAIN && rc != -EINTR) ok_ = false;  // -ENODEV: unplugged
      if (rc == -EINTR) continue;
      break;
    }
  }
  if (got) {
    const auto& s = parser_.sample();
    out.utime = utime;
    out.axes.assign(s.axes.begin(), s.axes.end());
    out.buttons.assign(s.buttons.begin(), s.buttons.end());
  }
  return got;
}

}  // namespace psvf::hal
