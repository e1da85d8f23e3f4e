#include "psvf/hal/factory.hpp"

#include <stdexcept>

#include "psvf/hal/gamepad_evdev.hpp"
#include "psvf/hal/gamepad_sim.hpp"

namespace psvf::hal {

std::unique_ptr<InputDevice> make_input_device(const InputOptions& o) {
  if (o.backend == "sim") {
    if (!o.script.empty()) return ScriptedGamepad::from_csv(o.script, o.rate_hz, o.loop);
    std::vector<double> axes = o.axes.empty() ? std::vector<double>(6, 0.0) : o.axes;
    return ScriptedGamepad::constant(axes, o.rate_hz);
  }
  if (o.backend == "replay") {
    if (o.log_path.empty()) throw std::invalid_argument("input replay: a log path is required (--input-log)");
    return std::make_unique<ReplayGamepad>(o.log_path, o.log_channel, o.loop);
  }
  if (o.backend == "evdev") {
    EvdevMapping m = o.mapping.empty() ? EvdevMapping::sixaxis() : EvdevMapping::parse(o.mapping);
    return std::make_unique<EvdevGamepad>(o.device, std::move(m));
  }
  throw std::invalid_argument("input backend: unknown '" + o.backend + "' (expected sim, replay or evdev)");
}

}  // namespace psvf::hal
