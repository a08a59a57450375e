#include "quadtune/plant/airframe.hpp"

#include <cmath>

namespace quadtune {

double Airframe::hover_rotor_speed_radps() const {
  return std::sqrt(mass_kg * gravity_mps2 / (4.0 * thrust_coefficient));
}

double Airframe::thrust_to_weight() const {
  return 4.0 * thrust_coefficient * rotor_speed_max_radps * rotor_speed_max_radps / (mass_kg * gravity_mps2);
}

}  // namespace quadtune
