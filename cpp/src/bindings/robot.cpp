#include "bindings.hpp"

namespace psvf::bindings {
void bind_robot(pybind11::module_& /*m*/) {}
}  // namespace psvf::bindings
