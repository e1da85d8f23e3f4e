#include <stdexcept>

#include "psvf/sim/palm_plant.hpp"
#include "psvf/sim/wam_palm.hpp"

namespace psvf::sim {

std::string plant_names() { return "kinematic,wam"; }  // comma-separated

std::unique_ptr<PalmPlant> make_plant(const std::string& name) {
  if (name == "kinematic") return std::make_unique<KinematicPalm>();
  if (name == "wam") return std::make_unique<WamPalm>();
  throw std::invalid_argument("make_plant: unknown plant '" + name + "' (known: " + plant_names() + ")");
}

}  // namespace psvf::sim
