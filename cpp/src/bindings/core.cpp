#include "bindings.hpp"

namespace psvf::bindings {
void bind_core(pybind11::module_& /*m*/) {}
}  // namespace psvf::bindings
