#include "bindings.hpp"

PYBIND11_MODULE(_core, m) {
  m.doc() = "psvf compiled core: Positive-Span Virtual Fixtures, robot models and simulations";
  psvf::bindings::bind_core(m);
  psvf::bindings::bind_intent(m);
  psvf::bindings::bind_assist(m);
  psvf::bindings::bind_robot(m);
  psvf::bindings::bind_sim(m);
  psvf::bindings::bind_grasp(m);
}
