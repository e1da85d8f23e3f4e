#pragma once
// One function per bound concept; module.cpp calls them in order.
#include <pybind11/pybind11.h>

namespace psvf::bindings {
void bind_core(pybind11::module_& m);   // fixture laws, generators, rotations (core.cpp)
void bind_robot(pybind11::module_& m);  // robot models, controller, arm simulation (robot.cpp)
void bind_sim(pybind11::module_& m);    // in-process experiment pipeline (sim.cpp)
void bind_grasp(pybind11::module_& m);  // grasp-manifold simulation loop (grasp.cpp)
void bind_intent(pybind11::module_& m); // goal posterior (intent.cpp)
void bind_assist(pybind11::module_& m); // assistance laws (assist.cpp)
}  // namespace psvf::bindings
