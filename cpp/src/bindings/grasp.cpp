#include "bindings.hpp"

namespace psvf::bindings {
void bind_grasp(pybind11::module_& /*m*/) {}
}  // namespace psvf::bindings
