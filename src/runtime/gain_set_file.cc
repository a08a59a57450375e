#include "quadtune/runtime/gain_set_file.hpp"

#include <cmath>
#include <sstream>

#include "quadtune/core/json_format.hpp"
#include "quadtune/core/strict_json.hpp"
#include "quadtune/runtime/rotor_json.hpp"
#include "quadtune/runtime/channel_law.hpp"

namespace quadtune {
namespace {

const std::vector<std::string> kTypes = {"nntsmc", "smc", "annc", "pid", "se3"};
const std::vector<std::string> kModes = {"attitude", "position"};
const std::vector<std::string> kSurfaces = {"ntsm", "tsm"};
const std::vector<std::string> kSwitching = {"sign", "sat", "tanh"};
const std::vector<std::string> kAdaptation = {"leakage", "paper"};
const std::vector<std::string> kLeakageTarget = {"nominal", "zero"};

std::string number_text(double x) {
  std::ostringstream s;
  s.precision(10);
  s << x;
  return s.str();
}

bool uses(ControllerType t, const char* key) {
  const std::string k = key;
  if (t == ControllerType::se3) return false;  // allocates its own thrust: no tilt compensation either
  if (k == "tilt_cos_floor") return true;
  if (t == ControllerType::nntsmc) return true;
  if (t == ControllerType::smc) return k == "switching";
  if (t == ControllerType::annc) return k == "rbf_grid" || k == "constant_neuron";
  return false;
}

// ---- The format (core/json_format.hpp): `quadtune schema --format gainset` ----------------------

ObjectFormat structure_format(ControllerType type) {
  ObjectFormat f("The law's structural choices (docs/controller.md). Rule the loader also checks: an ANNC or "
                 "NN-TSMC network has at least one neuron (a non-empty rbf_grid or the constant neuron).",
                 "structure_" + kTypes[static_cast<std::size_t>(type)]);
  if (uses(type, "surface")) f.choice("surface", kSurfaces, "Terminal surface: nonsingular (ntsm, eq. 32) or plain (tsm).");
  if (uses(type, "switching")) f.choice("switching", kSwitching, "Switching function of the reaching law.");
  if (uses(type, "adaptation"))
    f.choice("adaptation", kAdaptation, "Switching-gain adaptation: with leakage, or the paper's eq. (43).");
  if (uses(type, "leakage_target"))
    f.choice("leakage_target", kLeakageTarget, "What the leakage pulls the switching gain toward.");
  if (uses(type, "rbf_grid"))
    f.integers("rbf_grid", 2, 0, 5, "Gaussian centres of the RBF network: grid_x by grid_v over [-1, 1]^2.");
  if (uses(type, "constant_neuron")) f.boolean("constant_neuron", "Whether the network has a constant neuron.");
  if (uses(type, "power_smoothing"))
    f.number("power_smoothing", Range::closed(0.0, 1.0), "Smoothing of the fractional powers near 0 (0: none).");
  if (uses(type, "tilt_cos_floor"))
    f.number("tilt_cos_floor", Range::closed(0.1, 1.0), "Floor of cos(tilt) in the mixer's thrust compensation.");
  return f;
}

FormatPtr gains_format(std::span<const GainInfo> table, const std::string& name, const std::string& description) {
  ObjectFormat f(description, name);
  for (const GainInfo& g : table)
    f.number(g.name, Range{g.min, g.max, g.min_inclusive, g.max_inclusive},
             std::string(g.description) + " [" + g.unit + "]");
  return share(std::move(f));
}

// One format per distinct gain table: every channel shares one, except se3's z (position gains).
FormatPtr channels_format(ControllerType type) {
  const std::string name = kTypes[static_cast<std::size_t>(type)];
  const auto channels = inner_channel_names();
  ObjectFormat f("The gains of each inner channel.", "channels_" + name);
  FormatPtr shared;
  for (std::size_t i = 0; i < channels.size(); ++i) {
    const auto table = channel_gain_table(type, i);
    const bool like_first = table.data() == channel_gain_table(type, 0).data();
    if (!like_first)
      f.object(channels[i], gains_format(table, "gains_" + name + "_" + channels[i], "The gains of one channel."), "");
    else {
      if (!shared) shared = gains_format(table, "gains_" + name, "The gains of one channel.");
      f.object(channels[i], shared, "");
    }
  }
  return share(std::move(f));
}

FormatPtr make_gain_set_format() {
  const FormatPtr nominal = share(
      ObjectFormat("The vehicle the gains were made for: the controller's nominal model.")
          .string("airframe", "Name of the airframe (a warning when it differs from the problem's).")
          .number("mass_kg", Range::positive(1000.0), "Nominal mass, kg.")
          .numbers("inertia_kgm2", 3, Range::positive(100.0), "Nominal principal moments of inertia, kg m^2.")
          .number("gravity_mps2", Range::positive(30.0), "Gravitational acceleration, m/s^2.")
          .object("rotors", share(rotor_format("The nominal rotor block.", "")), ""));
  const FormatPtr provenance = share(
      ObjectFormat("Where the gains come from.")
          .string("tool", "The program and version that wrote the file.")
          .string("problem", "The problem file the gains were tuned or chosen for.")
          .string("problem_sha256", "SHA-256 of that problem file.")
          .string("note", "Free text.")
          .raw("tuning", RawShape::null_or_object, "null for hand-chosen gains, else the tuning record.",
               "must be null (hand-chosen gains) or the tuning record object")
          .raw("export", RawShape::null_or_object,
               "Written by quadtune export: the exported gain set's SHA-256, its validation record and verdict, "
               "whether the gate was forced and whether odd ratios were snapped (docs/formats.md §8).",
               "must be null or the export record object")
          .optional());
  ObjectFormat f(
      "One JSON file that fully defines a controller (docs/formats.md). Rules between gains the loader also "
      "checks: Gamma dt (1 + sigma) < 2 (eq. 23 at the control rate), c_min < c_max with the nominal c* in "
      "[c_min, c_max], L_min <= L0 <= L_max, and in position mode (omega dt)^2 + 4 zeta omega dt < 4 and "
      "zeta omega dt < 1 for the command filter.");
  f.constant("format", "quadtune.gainset", "File format tag.")
      .integer("version", kGainSetFormatVersion, kGainSetFormatVersion, "Format version.")
      .choice("controller", kTypes, "The control law.")
      .choice("mode", kModes, "Attitude (z, roll, pitch, yaw) or position (x, y, z, yaw) tracking.")
      .number("control_rate_hz", kControlRateRangeHz, "The control rate the gains are made for, Hz.")
      .object("nominal_vehicle", nominal, "")
      .object("provenance", provenance, "");
  // The outer loop's gains depend on the controller; the loader requires them in position mode and
  // refuses them in attitude mode.
  // One format per distinct table: se3's k_x, k_v, and the outer loop every other controller shares.
  const auto shared_outer = outer_loop_gain_table(ControllerType::nntsmc);
  const FormatPtr outer = gains_format(shared_outer, "outer_loop",
                                       "The outer (position) loop's gains; position mode only, where they are required.");
  for (std::size_t t = 0; t < kTypes.size(); ++t) {
    const auto type = static_cast<ControllerType>(t);
    const auto table = outer_loop_gain_table(type);
    f.when("controller", kTypes[t],
           ObjectFormat()
               .object("structure", share(structure_format(type)), "")
               .object("channels", channels_format(type), "")
               .object("outer_loop",
                       table.data() == shared_outer.data()
                           ? outer
                           : gains_format(table, "outer_loop_" + kTypes[t],
                                          "The outer (position) loop's gains; position mode only, where they are required."),
                       "")
               .optional());
  }
  return share(std::move(f));
}

// ---- Reading ------------------------------------------------------------------------------------

ControllerStructure read_structure(JsonReader r, ControllerType type) {
  ControllerStructure s;
  if (uses(type, "surface")) s.surface = static_cast<SurfaceForm>(r.choice("surface"));
  if (uses(type, "switching")) s.switching = static_cast<SwitchingFunction>(r.choice("switching"));
  if (uses(type, "adaptation")) s.adaptation = static_cast<SwitchingAdaptation>(r.choice("adaptation"));
  if (uses(type, "leakage_target")) s.leakage_target = static_cast<LeakageTarget>(r.choice("leakage_target"));
  if (uses(type, "rbf_grid")) {
    const auto grid = r.integers("rbf_grid");
    s.rbf_grid_x = static_cast<int>(grid[0]);
    s.rbf_grid_v = static_cast<int>(grid[1]);
  }
  if (uses(type, "constant_neuron")) s.constant_neuron = r.boolean("constant_neuron");
  if (uses(type, "rbf_grid") && neuron_count(s) == 0)
    r.fail("constant_neuron", "the network needs at least one neuron: a non-empty rbf_grid or the constant neuron");
  if (uses(type, "power_smoothing")) s.power_smoothing = r.number("power_smoothing");
  if (uses(type, "tilt_cos_floor")) s.tilt_cos_floor = r.number("tilt_cos_floor");
  r.finish();
  return s;
}

void read_gains(JsonReader r, std::span<const GainInfo> table, double* out) {
  for (std::size_t i = 0; i < table.size(); ++i) out[i] = r.number(table[i].name);
  r.finish();
}

}  // namespace

// Rules between gains, each naming the field it puts the blame on (a JSON pointer).
std::string gain_rule_violation(const GainSet& set) {
  const double dt = 1.0 / set.control_rate_hz;
  const auto names = inner_channel_names();
  const Eigen::Vector4d nominal_c = set.nominal.nominal_c();
  for (std::size_t i = 0; i < 4; ++i) {
    const ChannelGains<double>& g = set.gains.channel[i];
    const double c_nominal = nominal_c(static_cast<int>(i));
    auto at = [&](const char* key, const std::string& message) {
      return "/channels/" + names[i] + "/" + key + ": " + message;
    };
    if (set.type == ControllerType::nntsmc) {
      using namespace nntsmc_gain;
      // The explicit step of eq. (23) contracts with factor 1 - Gamma dt (Phi^T Phi / m_n + sigma).
      const double step = g(Gamma) * dt * (1.0 + g(sigma));
      if (step >= 2.0)
        return at("Gamma", "value " + number_text(g(Gamma)) + " gives Gamma * dt * (1 + sigma) = " + number_text(step) +
                               ": must be < 2, or the update of eq. (23) is unstable at this control rate");
      if (g(c_max) <= g(c_min))
        return at("c_max", "value " + number_text(g(c_max)) + " must be greater than c_min = " + number_text(g(c_min)));
      if (c_nominal < g(c_min))
        return at("c_min", "value " + number_text(g(c_min)) + " must be <= the nominal c* = " + number_text(c_nominal) +
                               " (mass or inertia): c_hat starts there");
      if (c_nominal > g(c_max))
        return at("c_max", "value " + number_text(g(c_max)) + " must be >= the nominal c* = " + number_text(c_nominal) +
                               " (mass or inertia): c_hat starts there");
      if (g(L_max) < g(L_min))
        return at("L_max", "value " + number_text(g(L_max)) + " must be >= L_min = " + number_text(g(L_min)));
      if (g(L0) < g(L_min) || g(L0) > g(L_max))
        return at("L0", "value " + number_text(g(L0)) + " must lie in [L_min, L_max] = [" + number_text(g(L_min)) + ", " +
                            number_text(g(L_max)) + "]");
    }
    if (set.type == ControllerType::annc) {
      const double step = g(annc_gain::Gamma) * dt * (1.0 + g(annc_gain::sigma));
      if (step >= 2.0)
        return at("Gamma", "value " + number_text(g(annc_gain::Gamma)) + " gives Gamma * dt * (1 + sigma) = " +
                               number_text(step) + ": must be < 2, or the weight update is unstable at this rate");
    }
  }
  if (set.mode == FlightMode::position && set.type != ControllerType::se3) {
    using namespace outer_gain;
    // Semi-implicit Euler of the command filter is stable for h^2 + 4 zeta h < 4, h = omega dt.
    const double h = set.gains.outer(filter_omega) * dt, zeta = set.gains.outer(filter_zeta);
    if (h * h + 4.0 * zeta * h >= 4.0 || zeta * h >= 1.0)
      return "/outer_loop/filter_omega: value " + number_text(set.gains.outer(filter_omega)) +
             " gives omega * dt = " + number_text(h) +
             ": the command filter needs (omega dt)^2 + 4 zeta omega dt < 4 and zeta omega dt < 1 at this rate";
  }
  return {};
}

namespace {

VehicleParameters read_nominal(JsonReader r) {
  VehicleParameters v;
  v.name = r.string("airframe");
  v.mass_kg = r.number("mass_kg");
  const auto I = r.numbers("inertia_kgm2");
  v.inertia_kgm2 = Eigen::Vector3d(I[0], I[1], I[2]);
  v.gravity_mps2 = r.number("gravity_mps2");
  JsonReader rotors = r.object("rotors");
  read_rotor_parameters(rotors, v);
  rotors.finish();
  r.finish();
  return v;
}

}  // namespace

const ObjectFormat& gain_set_format() {
  static const FormatPtr format = make_gain_set_format();
  return *format;
}

GainSet read_gain_set(const nlohmann::json& json, const std::string& file) {
  JsonReader r(json, file, "", &gain_set_format());
  GainSet set;
  r.string("format");
  r.integer("version");
  set.type = static_cast<ControllerType>(r.choice("controller"));
  set.mode = static_cast<FlightMode>(r.choice("mode"));
  if (!flies_in_mode(set.type, set.mode))
    r.fail("mode", "value \"" + std::string(to_string(set.mode)) + "\": controller \"" + to_string(set.type) +
                       "\" flies position mode only (it needs the position reference; docs/controller.md §8.1)");
  set.control_rate_hz = r.number("control_rate_hz");
  set.structure = read_structure(r.object("structure"), set.type);
  set.nominal = read_nominal(r.object("nominal_vehicle"));

  JsonReader channels = r.object("channels");
  const auto names = inner_channel_names();
  for (std::size_t i = 0; i < 4; ++i) {
    ChannelGains<double>& g = set.gains.channel[i];
    g.setZero();
    read_gains(channels.object(names[i]), channel_gain_table(set.type, i), g.data());
  }
  channels.finish();
  set.gains.outer.setZero();
  if (set.mode == FlightMode::position) {
    read_gains(r.object("outer_loop"), outer_loop_gain_table(set.type), set.gains.outer.data());
  } else if (r.has("outer_loop")) {
    r.fail("outer_loop", "only position-mode gain sets have an outer loop (mode is \"attitude\")");
  }
  if (const std::string violation = gain_rule_violation(set); !violation.empty()) throw InputError(file + ": " + violation);

  JsonReader p = r.object("provenance");
  set.provenance.tool = p.string("tool");
  set.provenance.problem = p.string("problem");
  set.provenance.problem_sha256 = p.string("problem_sha256");
  set.provenance.note = p.string("note");
  const nlohmann::json& tuning = p.raw("tuning");
  if (tuning.is_object()) set.provenance.tuning_json = tuning.dump();
  if (p.has("export")) {
    const nlohmann::json& exported = p.raw("export");
    if (exported.is_object()) set.provenance.export_json = exported.dump();
  }
  p.finish();
  r.finish();
  return set;
}

GainSet load_gain_set(const std::string& path) { return read_gain_set(JsonReader::parse_file(path), path); }

nlohmann::ordered_json gain_set_to_json(const GainSet& set) {
  using nlohmann::ordered_json;
  ordered_json j;
  j["format"] = "quadtune.gainset";
  j["version"] = kGainSetFormatVersion;
  j["controller"] = kTypes[static_cast<std::size_t>(set.type)];
  j["mode"] = kModes[static_cast<std::size_t>(set.mode)];
  j["control_rate_hz"] = set.control_rate_hz;
  const ControllerStructure& s = set.structure;
  ordered_json st;
  if (uses(set.type, "surface")) st["surface"] = kSurfaces[static_cast<std::size_t>(s.surface)];
  if (uses(set.type, "switching")) st["switching"] = kSwitching[static_cast<std::size_t>(s.switching)];
  if (uses(set.type, "adaptation")) st["adaptation"] = kAdaptation[static_cast<std::size_t>(s.adaptation)];
  if (uses(set.type, "leakage_target")) st["leakage_target"] = kLeakageTarget[static_cast<std::size_t>(s.leakage_target)];
  if (uses(set.type, "rbf_grid")) st["rbf_grid"] = {s.rbf_grid_x, s.rbf_grid_v};
  if (uses(set.type, "constant_neuron")) st["constant_neuron"] = s.constant_neuron;
  if (uses(set.type, "power_smoothing")) st["power_smoothing"] = s.power_smoothing;
  if (uses(set.type, "tilt_cos_floor")) st["tilt_cos_floor"] = s.tilt_cos_floor;
  j["structure"] = st.is_null() ? ordered_json::object() : st;

  const auto names = inner_channel_names();
  ordered_json channels;
  for (std::size_t i = 0; i < 4; ++i) {
    const auto table = channel_gain_table(set.type, i);
    ordered_json c;
    for (std::size_t k = 0; k < table.size(); ++k) c[table[k].name] = set.gains.channel[i](static_cast<int>(k));
    channels[names[i]] = c;
  }
  j["channels"] = channels;
  if (set.mode == FlightMode::position) {
    ordered_json o;
    const auto outer = outer_loop_gain_table(set.type);
    for (std::size_t k = 0; k < outer.size(); ++k) o[outer[k].name] = set.gains.outer(static_cast<int>(k));
    j["outer_loop"] = o;
  }
  const VehicleParameters& v = set.nominal;
  ordered_json rotors;
  rotors["layout"] = to_string(v.rotors.layout);
  rotors["arm_m"] = v.rotors.arm_m;
  rotors["spin"] = ordered_json::array();
  for (RotorSpin sp : v.rotors.spin) rotors["spin"].push_back(to_string(sp));
  rotors["thrust_coefficient_N_per_radps2"] = v.thrust_coefficient;
  rotors["torque_coefficient_Nm_per_radps2"] = v.torque_coefficient;
  rotors["speed_min_radps"] = v.rotor_speed_min_radps;
  rotors["speed_max_radps"] = v.rotor_speed_max_radps;
  j["nominal_vehicle"] = {{"airframe", v.name},
                          {"mass_kg", v.mass_kg},
                          {"inertia_kgm2", {v.inertia_kgm2(0), v.inertia_kgm2(1), v.inertia_kgm2(2)}},
                          {"gravity_mps2", v.gravity_mps2},
                          {"rotors", rotors}};
  j["provenance"] = {{"tool", set.provenance.tool},
                     {"problem", set.provenance.problem},
                     {"problem_sha256", set.provenance.problem_sha256},
                     {"note", set.provenance.note},
                     // sorted keys (nlohmann::json), so that write, read, write gives the same bytes
                     {"tuning", set.provenance.tuning_json.empty() ? nlohmann::ordered_json()
                                                                   : nlohmann::ordered_json(nlohmann::json::parse(set.provenance.tuning_json))}};
  if (!set.provenance.export_json.empty())
    j["provenance"]["export"] = nlohmann::ordered_json(nlohmann::json::parse(set.provenance.export_json));
  return j;
}

std::string gain_set_to_string(const GainSet& set) { return gain_set_to_json(set).dump(2) + "\n"; }

}  // namespace quadtune
