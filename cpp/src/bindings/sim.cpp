#include "bindings.hpp"

namespace psvf::bindings {
void bind_sim(pybind11::module_& /*m*/) {}
}  // namespace psvf::bindings
