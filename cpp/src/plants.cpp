#include <stdexcept>

#include "psvf/palm_plant.hpp"

namespace psvf::sim {

std::string plant_names() { return "kinematic"; }  // comma-separated

std::unique_ptr<PalmPlant> make_plant(const std::string& name) {
  if (name == "kinematic") return std::make_unique<KinematicPalm>();
  throw std::invalid_argument("make_plant: unknown plant '" + name + "' (known: " + plant_names() + ")");
}

}  // namespace psvf::sim
