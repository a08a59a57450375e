#include "quadtune/io/airframe_file.hpp"

#include <sstream>

#include "quadtune/runtime/rotor_json.hpp"
#include "quadtune/core/strict_json.hpp"

namespace quadtune {

Airframe read_airframe(const nlohmann::json& json, const std::string& file, const std::string& pointer) {
  JsonReader r(json, file, pointer);
  Airframe a;
  if (r.string("format") != "quadtune.airframe") r.fail("format", "must be \"quadtune.airframe\"");
  r.integer("version", kAirframeFormatVersion, kAirframeFormatVersion);
  a.name = r.string("name");
  if (a.name.empty()) r.fail("name", "must not be empty");
  a.description = r.string("description");
  for (JsonReader s : r.objects("sources")) {
    AirframeSource src;
    src.reference = s.string("reference");
    src.repository = s.string("repository");
    src.file = s.string("file");
    src.commit = s.string("commit");
    s.finish();
    a.sources.push_back(src);
  }
  if (a.sources.empty()) r.fail("sources", "must cite at least one source");
  a.assumptions = r.strings("assumptions");

  a.mass_kg = r.number("mass_kg", Range::positive(1000.0));
  const auto inertia = r.numbers("inertia_kgm2", 3, Range::positive(100.0));
  a.inertia_kgm2 = Eigen::Vector3d(inertia[0], inertia[1], inertia[2]);
  for (int i = 0; i < 3; ++i) {
    const double others = inertia[static_cast<std::size_t>((i + 1) % 3)] + inertia[static_cast<std::size_t>((i + 2) % 3)];
    if (inertia[static_cast<std::size_t>(i)] > others * (1.0 + 1e-12))
      r.fail("inertia_kgm2", "principal moments must satisfy the triangle inequality of a rigid body "
                             "(each at most the sum of the other two)");
  }
  a.gravity_mps2 = r.number("gravity_mps2", Range::positive(30.0));

  JsonReader rotors = r.object("rotors");
  read_rotor_parameters(rotors, a);
  a.motor_time_constant_s = rotors.number("motor_time_constant_s", Range::closed(0.0, 1.0));
  rotors.finish();

  const auto drag = r.numbers("drag_coefficient_B_Nspm", 3, Range::closed(0.0, 100.0));
  a.drag_coefficient_B_Nspm = Eigen::Vector3d(drag[0], drag[1], drag[2]);

  // Rotor and frame aerodynamics (docs/plant.md §2.1): every key required, zero means off.
  JsonReader aero = r.object("aerodynamics");
  RotorAerodynamics& ad = a.aerodynamics;
  ad.rotor_drag_kg_per_rad = aero.number("rotor_drag_kg_per_rad", Range::closed(0.0, 1.0));
  ad.induced_inflow_kg_per_rad = aero.number("induced_inflow_kg_per_rad", Range::closed(0.0, 1.0));
  ad.translational_lift_kg_per_m = aero.number("translational_lift_kg_per_m", Range::closed(0.0, 1.0));
  ad.flapping_kgm_per_rad = aero.number("flapping_kgm_per_rad", Range::closed(0.0, 1.0));
  const auto parasitic = aero.numbers("parasitic_drag_kg_per_m", 3, Range::closed(0.0, 100.0));
  ad.parasitic_drag_kg_per_m = Eigen::Vector3d(parasitic[0], parasitic[1], parasitic[2]);
  ad.rotor_hub_height_m = aero.number("rotor_hub_height_m", Range::closed(-10.0, 10.0));
  aero.finish();
  r.finish();

  if (a.thrust_to_weight() <= 1.0) {
    std::ostringstream m;
    m.precision(10);
    m << "cannot hover: thrust-to-weight ratio 4 b Omega_max^2 / (m g) = " << a.thrust_to_weight()
      << " must be greater than 1";
    rotors.fail("speed_max_radps", m.str());
  }
  return a;
}

Airframe load_airframe(const std::string& path) { return read_airframe(JsonReader::parse_file(path), path); }

}  // namespace quadtune
