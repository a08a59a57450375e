#include "quadtune/io/airframe_file.hpp"

#include <sstream>

#include "quadtune/core/json_format.hpp"
#include "quadtune/core/strict_json.hpp"
#include "quadtune/runtime/rotor_json.hpp"

namespace quadtune {

namespace {

FormatPtr make_airframe_format() {
  const FormatPtr source =
      share(ObjectFormat("Where the numbers come from.")
                .string("reference", "The publication or project, with the values taken from it.")
                .string("repository", "GitHub owner/name of the repository holding the source file, empty if none.")
                .string("file", "Path of the source file inside the repository, empty if none.")
                .string("commit", "Commit hash (full or abbreviated) of the version read, empty if none."));
  const FormatPtr rotors = share(
      rotor_format("Rotor geometry, aerodynamic coefficients and motor limits.", "")
          .number("motor_time_constant_s", Range::closed(0.0, 1.0),
                  "First-order motor time constant tau_m, s; 0 means ideal motors."));
  const FormatPtr aerodynamics = share(
      ObjectFormat("Rotor and frame aerodynamics (docs/plant.md §2.1): every key required, zero means the term is off. "
                   "Rotor i at r_i = (x_i, y_i, h) sees the body-frame airspeed v_i = R^T (v - v_wind) + omega x r_i.")
          .number("rotor_drag_kg_per_rad", Range::closed(0.0, 1.0),
                  "Rotor drag coefficient k_d, kg/rad (RotorS rotor_drag_coefficient): in-plane force "
                  "-Omega_i k_d (v_i,x, v_i,y) per rotor.")
          .number("induced_inflow_kg_per_rad", Range::closed(0.0, 1.0),
                  "Induced-inflow coefficient k_z, kg/rad: axial force -Omega_i k_z v_i,z per rotor along z_B.")
          .number("translational_lift_kg_per_m", Range::closed(0.0, 1.0),
                  "Translational-lift coefficient k_h, kg/m: extra thrust k_h (v_i,x^2 + v_i,y^2) per rotor.")
          .number("flapping_kgm_per_rad", Range::closed(0.0, 1.0),
                  "Blade-flapping moment coefficient k_flap, kg m/rad: moment -k_flap Omega_i (v_i x e_z) per rotor.")
          .numbers("parasitic_drag_kg_per_m", 3, Range::closed(0.0, 100.0),
                   "Quadratic frame drag coefficients (c_Dx, c_Dy, c_Dz), kg/m: force -|v_b| diag(c_D) v_b.")
          .number("rotor_hub_height_m", Range::closed(-10.0, 10.0),
                  "Height h of every rotor hub above the centre of mass along z_B, m."));
  return share(
      ObjectFormat("Physical parameters of one quadrotor with their published sources (problems/airframes/*.json), "
                   "SI units throughout (docs/formats.md). Rules the loader also checks: the principal moments of "
                   "inertia satisfy the triangle inequality, speed_max_radps > speed_min_radps, and the "
                   "thrust-to-weight ratio 4 b Omega_max^2 / (m g) is greater than 1.")
          .constant("format", "quadtune.airframe", "File format tag.")
          .integer("version", kAirframeFormatVersion, kAirframeFormatVersion, "Format version.")
          .non_empty_string("name", "Short name of the airframe, used by problem files and reports.")
          .string("description", "Free text for people.")
          .objects("sources", source, "At least one publication or repository file.")
          .at_least(1, "must cite at least one source")
          .strings("assumptions", "Every choice not stated by the sources (may be empty).")
          .number("mass_kg", Range::positive(1000.0), "Total mass m, kg.")
          .numbers("inertia_kgm2", 3, Range::positive(100.0),
                   "Principal moments of inertia diag(Ix, Iy, Iz) about the body axes, kg m^2; each at most the sum "
                   "of the other two.")
          .number("gravity_mps2", Range::positive(30.0), "Gravitational acceleration g, m/s^2.")
          .object("rotors", rotors, "")
          .numbers("drag_coefficient_B_Nspm", 3, Range::closed(0.0, 100.0),
                   "Linear body drag coefficients along x, y, z, N s/m: force -diag(B) (v - v_wind)_B.")
          .object("aerodynamics", aerodynamics, ""));
}

}  // namespace

const ObjectFormat& airframe_format() {
  static const FormatPtr format = make_airframe_format();
  return *format;
}

Airframe read_airframe(const nlohmann::json& json, const std::string& file, const std::string& pointer) {
  JsonReader r(json, file, pointer, &airframe_format());
  Airframe a;
  r.string("format");
  r.integer("version");
  a.name = r.string("name");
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
  a.assumptions = r.strings("assumptions");

  a.mass_kg = r.number("mass_kg");
  const auto inertia = r.numbers("inertia_kgm2");
  a.inertia_kgm2 = Eigen::Vector3d(inertia[0], inertia[1], inertia[2]);
  for (int i = 0; i < 3; ++i) {
    const double others = inertia[static_cast<std::size_t>((i + 1) % 3)] + inertia[static_cast<std::size_t>((i + 2) % 3)];
    if (inertia[static_cast<std::size_t>(i)] > others * (1.0 + 1e-12))
      r.fail("inertia_kgm2", "principal moments must satisfy the triangle inequality of a rigid body "
                             "(each at most the sum of the other two)");
  }
  a.gravity_mps2 = r.number("gravity_mps2");

  JsonReader rotors = r.object("rotors");
  read_rotor_parameters(rotors, a);
  a.motor_time_constant_s = rotors.number("motor_time_constant_s");
  rotors.finish();

  const auto drag = r.numbers("drag_coefficient_B_Nspm");
  a.drag_coefficient_B_Nspm = Eigen::Vector3d(drag[0], drag[1], drag[2]);

  // Rotor and frame aerodynamics (docs/plant.md §2.1): every key required, zero means off.
  JsonReader aero = r.object("aerodynamics");
  RotorAerodynamics& ad = a.aerodynamics;
  ad.rotor_drag_kg_per_rad = aero.number("rotor_drag_kg_per_rad");
  ad.induced_inflow_kg_per_rad = aero.number("induced_inflow_kg_per_rad");
  ad.translational_lift_kg_per_m = aero.number("translational_lift_kg_per_m");
  ad.flapping_kgm_per_rad = aero.number("flapping_kgm_per_rad");
  const auto parasitic = aero.numbers("parasitic_drag_kg_per_m");
  ad.parasitic_drag_kg_per_m = Eigen::Vector3d(parasitic[0], parasitic[1], parasitic[2]);
  ad.rotor_hub_height_m = aero.number("rotor_hub_height_m");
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
