#include "quadtune/runtime/rotor_json.hpp"

namespace quadtune {

void read_rotor_parameters(JsonReader& rotors, VehicleParameters& p) {
  p.rotors.layout = rotors.choice("layout", {"plus", "x"}) == 0 ? RotorLayout::plus : RotorLayout::x;
  p.rotors.arm_m = rotors.number("arm_m", Range::positive(10.0));
  const auto spins = rotors.strings("spin");
  if (spins.size() != 4)
    rotors.fail("spin", "must list the spin of the four rotors, got " + std::to_string(spins.size()) + " entries");
  for (std::size_t i = 0; i < 4; ++i) {
    if (spins[i] != "cw" && spins[i] != "ccw")
      rotors.fail_at(rotors.pointer("spin") + "/" + std::to_string(i), "value \"" + spins[i] + "\" must be \"cw\" or \"ccw\"");
    p.rotors.spin[i] = spins[i] == "cw" ? RotorSpin::cw : RotorSpin::ccw;
  }
  if (const std::string problem = p.rotors.spin_problem(); !problem.empty()) rotors.fail("spin", problem);
  p.thrust_coefficient = rotors.number("thrust_coefficient_N_per_radps2", Range::positive(10.0));
  p.torque_coefficient = rotors.number("torque_coefficient_Nm_per_radps2", Range::positive(10.0));
  p.rotor_speed_min_radps = rotors.number("speed_min_radps", Range::non_negative(1e5));
  p.rotor_speed_max_radps = rotors.number("speed_max_radps", Range::positive(1e5));
  if (p.rotor_speed_max_radps <= p.rotor_speed_min_radps) rotors.fail("speed_max_radps", "must be greater than speed_min_radps");
}

}  // namespace quadtune
