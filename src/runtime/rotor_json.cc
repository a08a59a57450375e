#include "quadtune/runtime/rotor_json.hpp"

namespace quadtune {

ObjectFormat rotor_format(const std::string& description, const std::string& name) {
  return ObjectFormat(description +
                          " Rules the loader also checks: opposite rotors spin the same way and the two pairs "
                          "opposite ways, and speed_max_radps > speed_min_radps.",
                      name)
      .choice("layout", {"plus", "x"},
              "Rotor layout and numbering. \"plus\": 1 front (+x), 2 right (-y), 3 back (-x), 4 left (+y). \"x\": "
              "arms at 45 deg, 1 front-right, 2 back-left, 3 front-left, 4 back-right (PX4's quad-x order).")
      .number("arm_m", Range::positive(10.0), "Distance d from the centre of mass to each rotor hub, m.")
      .choices("spin", 4, {"cw", "ccw"},
               "Spin of rotors 1..4 seen from above: \"cw\" (reaction torque +k Omega^2 about +z up) or \"ccw\" "
               "(-k Omega^2). Plus pairs 1-3 and 2-4, x pairs 1-2 and 3-4.")
      .size_message("must list the spin of the four rotors, got {got} entries")
      .number("thrust_coefficient_N_per_radps2", Range::positive(10.0),
              "Thrust coefficient b, T_i = b Omega_i^2, N/(rad/s)^2.")
      .number("torque_coefficient_Nm_per_radps2", Range::positive(10.0),
              "Yaw (drag) torque coefficient k, Q_i = k Omega_i^2, N m/(rad/s)^2. Simulators that give a "
              "torque-to-thrust ratio in m (RotorS, PX4 momentConstant) need k = ratio * b.")
      .number("speed_min_radps", Range::non_negative(1e5), "Lowest rotor speed, rad/s.")
      .number("speed_max_radps", Range::positive(1e5), "Highest rotor speed Omega_max, rad/s.");
}

void read_rotor_parameters(JsonReader& rotors, VehicleParameters& p) {
  p.rotors.layout = rotors.choice("layout") == 0 ? RotorLayout::plus : RotorLayout::x;
  p.rotors.arm_m = rotors.number("arm_m");
  const auto spins = rotors.strings("spin");
  for (std::size_t i = 0; i < 4; ++i) p.rotors.spin[i] = spins[i] == "cw" ? RotorSpin::cw : RotorSpin::ccw;
  if (const std::string problem = p.rotors.spin_problem(); !problem.empty()) rotors.fail("spin", problem);
  p.thrust_coefficient = rotors.number("thrust_coefficient_N_per_radps2");
  p.torque_coefficient = rotors.number("torque_coefficient_Nm_per_radps2");
  p.rotor_speed_min_radps = rotors.number("speed_min_radps");
  p.rotor_speed_max_radps = rotors.number("speed_max_radps");
  if (p.rotor_speed_max_radps <= p.rotor_speed_min_radps) rotors.fail("speed_max_radps", "must be greater than speed_min_radps");
}

}  // namespace quadtune
