#include "quadtune/io/problem_file.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <tuple>

#include "quadtune/io/requirements_file.hpp"
#include "quadtune/io/airframe_file.hpp"
#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/io/reference_json.hpp"
#include "quadtune/io/scenario_json.hpp"
#include "quadtune/io/sha256.hpp"
#include "quadtune/io/tuning_json.hpp"
#include "quadtune/core/json_format.hpp"
#include "quadtune/core/strict_json.hpp"

namespace quadtune {

std::string resolve_path(const std::string& file, const std::string& relative) {
  const std::filesystem::path p(relative);
  if (p.is_absolute()) return relative;
  return (std::filesystem::path(file).parent_path() / p).lexically_normal().string();
}

namespace {

// ---- The format (core/json_format.hpp): `quadtune schema --format problem` ---------------------

FormatPtr make_flight_format() {
  using I = IntegratorOptions;
  const FormatPtr integrator = share(
      ObjectFormat("How the plant is integrated between control ticks.")
          .choice("method", {"rk4", "cvode"}, "Fixed-step RK4 or adaptive CVODE.")
          .integer("rk4_substeps", I::kRk4Substeps.lo, I::kRk4Substeps.hi, "RK4 steps per control period.")
          .number("cvode_rtol", I::kCvodeRtol, "CVODE relative tolerance.")
          .number("cvode_atol", I::kCvodeAtol, "CVODE absolute tolerance.")
          .choice("cvode_multistep", {"adams", "bdf"}, "CVODE's multistep method."));
  const FormatPtr crash = share(
      ObjectFormat("A flight crashes, and stops, beyond these limits.")
          .number("max_tilt_rad", CrashLimits::kMaxTilt, "Largest tilt of body z from vertical, rad.")
          .number("max_tracking_error_m", CrashLimits::kMaxTrackingError,
                  "Largest position (position mode) or altitude (attitude mode) error, m.")
          .number("ground_z_m", CrashLimits::kGround,
                  "The ground's height, world z, m: a flight whose centre of mass is below it crashes (reason "
                  "\"ground\"). Absent: no ground.")
          .optional());
  return share(ObjectFormat("The flight. Rule the loader also checks: control_rate_hz equals the gain set's.")
                   .number("duration_s", FlightTiming::kDuration, "Flight duration, s.")
                   .number("control_rate_hz", kControlRateRangeHz, "Control rate, Hz.")
                   .object("integrator", integrator, "")
                   .object("crash_limits", crash, "")
                   .choice("start", {"at_rest", "on_reference"},
                           "Where the flight starts (docs/plant.md §7): at rest below the reference's first sample, or "
                           "on the reference, moving with it. Absent: at_rest.")
                   .optional());
}

FormatPtr validation_format(FlightMode mode) {
  return share(ObjectFormat("Monte Carlo validation of a gain set (quadtune validate without --set).",
                            std::string("validation_") + to_string(mode))
                   .object("scenarios", scenario_samples_format(100000), "The validation scenarios.")
                   .objects("requirements", requirement_format(), "What quadtune validate judges (docs/formats.md §6).")
                   .at_least(1, "must hold at least one requirement"));
}

FormatPtr comparison_format() {
  const FormatPtr entry = share(
      ObjectFormat("One controller of the comparison. Rules the loader also checks: the gain set is for the problem's "
                   "mode and rate, its controller differs from the problem's and from the other entries', and the "
                   "search space obeys the tuning section's rules for that gain set.")
          .string("gain_set", "The controller's starting gain-set file, relative to this file.")
          .objects("search_space", tuning_format()->fields.front().format, "The gains searched, as in tuning.search_space.")
          .at_least(1, "must list at least one gain to search"));
  return share(ObjectFormat("quadtune compare (docs/formats.md §2.8): the controllers tuned beside the problem's own, with "
                            "the tuning section's cost, training scenarios and optimizer budget. Rule the loader also "
                            "checks: the problem has a tuning section, and window_start_s < flight.duration_s.")
                   .number("window_start_s", Range::closed(0.0, 1e5),
                           "Metrics are reported over t >= this as well as over the whole flight, s.")
                   .objects("controllers", entry, "The other controllers.")
                   .at_least(1, "must list at least one controller"));
}

FormatPtr make_problem_format() {
  ObjectFormat f(
      "A tuning problem: vehicle, starting gains, reference, flight, scenario, validation and tuning "
      "(problems/*.json, docs/formats.md). Rules the loader also checks: the name has no spaces or slashes, the "
      "gain set is for the problem's mode, and control_rate_hz equals the gain set's.");
  f.constant("format", "quadtune.problem", "File format tag.")
      .integer("version", kProblemFormatVersion, kProblemFormatVersion, "Format version.")
      .non_empty_string("name", "Name of the problem; names the results directory: letters, digits, '_', '.' and '-' "
                                "(a rule the loader checks), not \".\" or \"..\".")
      .string("description", "Free text for people.")
      .string("airframe", "The airframe file, relative to this file.")
      .choice("mode", {"attitude", "position"}, "The flight mode.")
      .string("gain_set", "The starting gain-set file, relative to this file.")
      .object("flight", make_flight_format(), "")
      .object("scenario", scenario_format(), "The scenario `quadtune simulate` flies.")
      .object("tuning", tuning_format(), "What `quadtune tune` does.")
      .optional()
      .object("comparison", comparison_format(), "What `quadtune compare` tunes beside the problem's own controller.")
      .optional();
  for (FlightMode mode : {FlightMode::attitude, FlightMode::position})
    f.when("mode", to_string(mode),
           ObjectFormat()
               .object("reference", reference_format(mode), "")
               .object("validation", validation_format(mode), "")
               .optional());
  return share(std::move(f));
}

}  // namespace

const ObjectFormat& problem_format() {
  static const FormatPtr format = make_problem_format();
  return *format;
}

namespace {

// ---- Reading ------------------------------------------------------------------------------------

IntegratorOptions read_integrator(JsonReader r) {
  IntegratorOptions o;
  o.method = r.choice("method") == 0 ? IntegratorMethod::rk4 : IntegratorMethod::cvode;
  o.rk4_substeps = static_cast<int>(r.integer("rk4_substeps"));
  o.cvode_rtol = r.number("cvode_rtol");
  o.cvode_atol = r.number("cvode_atol");
  o.cvode_multistep = r.choice("cvode_multistep") == 0 ? CvodeMultistep::adams : CvodeMultistep::bdf;
  enforce(o.validate(), r);
  r.finish();
  return o;
}

ValidationSpec read_validation(JsonReader r, FlightMode mode) {
  ValidationSpec v;
  std::tie(v.scenario, v.count) = read_scenario_samples(r, "scenarios");
  v.requirements = read_requirements(r, "requirements", mode);
  r.finish();
  return v;
}

struct ProblemSections {
  Problem problem;
  std::optional<TuningSpec> tuning;
  std::optional<ComparisonSpec> comparison;
};

ComparisonSpec read_comparison(JsonReader r, const Problem& p) {
  ComparisonSpec c;
  c.window_start_s = r.number("window_start_s");
  if (!(c.window_start_s < p.timing.duration_s))
    r.fail("window_start_s", "value " + describe_value(c.window_start_s) + " must be below flight.duration_s " +
                                 describe_value(p.timing.duration_s));
  std::vector<ControllerType> seen{p.gain_set.type};
  if (const auto shortfalls = switching_gain_shortfalls(p, p.gain_set, p.gain_set_file); !shortfalls.empty())
    throw InputError(p.file + ": /gain_set: " + shortfalls.front() + "; a comparison must start every controller above it");
  for (JsonReader e : r.objects("controllers")) {
    ComparedController cc;
    cc.gain_set_file = resolve_path(p.file, e.string("gain_set"));
    cc.gain_set = load_gain_set(cc.gain_set_file);
    const GainSet& g = cc.gain_set;
    if (g.mode != p.mode)
      e.fail("gain_set", "the gain set " + cc.gain_set_file + " is for " + to_string(g.mode) + " mode, the problem flies " +
                             to_string(p.mode) + " mode");
    if (g.control_rate_hz != p.timing.control_rate_hz)
      e.fail("gain_set", "the gain set " + cc.gain_set_file + " runs at " + describe_value(g.control_rate_hz) +
                             " Hz, the problem at " + describe_value(p.timing.control_rate_hz) + " Hz");
    if (std::find(seen.begin(), seen.end(), g.type) != seen.end())
      e.fail("gain_set", "controller " + std::string(to_string(g.type)) + " (" + cc.gain_set_file +
                             ") is already in the comparison: each controller once");
    seen.push_back(g.type);
    // A comparison started below a law's sufficient condition measures the broken start (docs/controller.md §8.2).
    if (const auto shortfalls = switching_gain_shortfalls(p, g, cc.gain_set_file); !shortfalls.empty())
      e.fail("gain_set", shortfalls.front() + "; a comparison must start every controller above it");
    cc.space = read_search_space(e, "search_space", g);
    e.finish();
    c.controllers.push_back(std::move(cc));
  }
  r.finish();
  return c;
}

ProblemSections read_problem_file(const std::string& path) {
  ProblemSections sections;
  Problem& p = sections.problem;
  p.file = path;
  const std::string bytes = read_input_file(path);
  p.sha256 = sha256_hex(bytes);
  const nlohmann::json json = parse_json_text(bytes, path);
  JsonReader r(json, path, "", &problem_format());
  r.string("format");
  r.integer("version");
  p.name = r.string("name");
  // The name is a path component (results/<name>): a newline or a NUL in it made a directory no
  // shell names easily, or failed only when the results were written.
  const bool portable = std::all_of(p.name.begin(), p.name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-';
  });
  if (!portable || p.name == "." || p.name == "..")
    r.fail("name", "must be a non-empty name of letters, digits, '_', '.' and '-', not \".\" or \"..\" (it names the "
                   "results directory)");
  p.description = r.string("description");
  p.airframe_file = resolve_path(path, r.string("airframe"));
  p.airframe = load_airframe(p.airframe_file);
  p.mode = r.choice("mode") == 0 ? FlightMode::attitude : FlightMode::position;
  p.gain_set_file = resolve_path(path, r.string("gain_set"));
  p.gain_set = load_gain_set(p.gain_set_file);
  if (p.gain_set.mode != p.mode)
    r.fail("gain_set", "the gain set " + p.gain_set_file + " is for " + to_string(p.gain_set.mode) +
                           " mode, the problem flies " + to_string(p.mode) + " mode");
  if (auto warning = vehicle_mismatch(p, p.gain_set, p.gain_set_file)) p.warnings.push_back(*warning);
  {
    JsonReader ref = r.object("reference");
    p.reference = read_reference(ref, p.mode);
  }
  JsonReader flight = r.object("flight");
  p.timing.duration_s = flight.number("duration_s");
  p.timing.control_rate_hz = flight.number("control_rate_hz");
  enforce(p.timing.validate(), flight);
  if (p.timing.control_rate_hz != p.gain_set.control_rate_hz)
    flight.fail("control_rate_hz", "value " + describe_value(p.timing.control_rate_hz) +
                                       " differs from the gain set's control_rate_hz " +
                                       describe_value(p.gain_set.control_rate_hz));
  p.integrator = read_integrator(flight.object("integrator"));
  JsonReader crash = flight.object("crash_limits");
  p.limits.max_tilt_rad = crash.number("max_tilt_rad");
  p.limits.max_tracking_error_m = crash.number("max_tracking_error_m");
  if (crash.has("ground_z_m")) p.limits.ground_z_m = crash.number("ground_z_m");
  enforce(p.limits.validate(), crash);
  crash.finish();
  if (flight.has("start") && flight.choice("start") == 1) {
    p.start = FlightStart::on_reference;
    // The start needs an upward thrust at t = 0 (docs/plant.md §7): z_ddot + g > 0, and in attitude
    // mode a tilt below 90 degrees.
    const ReferenceSample<double> r0 = p.reference->at(0.0);
    const double up = (p.mode == FlightMode::position ? r0.accel(2) : r0.accel(0)) + p.airframe.gravity_mps2;
    const double tilt_cos = p.mode == FlightMode::position ? 1.0 : std::cos(r0.value(1)) * std::cos(r0.value(2));
    if (!(up > 0.0) || !(tilt_cos > 0.0))
      flight.fail("start", "\"on_reference\" needs an upward thrust at t = 0: the reference's vertical acceleration + g is " +
                               describe_value(up) + " m/s^2 and cos(roll) cos(pitch) " + describe_value(tilt_cos) +
                               "; both must be positive");
  }
  flight.finish();
  {
    JsonReader sc = r.object("scenario");
    p.scenario = read_scenario_spec(sc);
  }
  for (std::string& w : switching_gain_shortfalls(p, p.gain_set, p.gain_set_file)) p.warnings.push_back(std::move(w));
  if (r.has("validation")) p.validation = read_validation(r.object("validation"), p.mode);
  if (r.has("tuning")) {
    JsonReader tuning = r.object("tuning");
    sections.tuning = read_tuning_spec(tuning, p.gain_set);
  }
  if (r.has("comparison")) {
    if (!sections.tuning) r.fail("comparison", "needs a tuning section: the comparison tunes with its cost and budget");
    sections.comparison = read_comparison(r.object("comparison"), p);
  }
  r.finish();
  return sections;
}

}  // namespace

Problem load_problem(const std::string& path) { return read_problem_file(path).problem; }

TunableProblem load_tunable_problem(const std::string& path) {
  ProblemSections sections = read_problem_file(path);
  if (!sections.tuning) throw InputError(path + ": /tuning: missing: this problem has no tuning section");
  return {std::move(sections.problem), std::move(*sections.tuning), std::move(sections.comparison)};
}

}  // namespace quadtune
