#include "quadtune/io/problem_file.hpp"

#include "quadtune/io/requirements_file.hpp"

#include <filesystem>
#include <tuple>

#include "quadtune/io/airframe_file.hpp"
#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/io/reference_json.hpp"
#include "quadtune/io/scenario_json.hpp"
#include "quadtune/io/sha256.hpp"
#include "quadtune/io/tuning_json.hpp"
#include "quadtune/core/strict_json.hpp"

namespace quadtune {

std::string resolve_path(const std::string& file, const std::string& relative) {
  const std::filesystem::path p(relative);
  if (p.is_absolute()) return relative;
  return (std::filesystem::path(file).parent_path() / p).lexically_normal().string();
}

namespace {

IntegratorOptions read_integrator(JsonReader r) {
  IntegratorOptions o;
  o.method = r.choice("method", {"rk4", "cvode"}) == 0 ? IntegratorMethod::rk4 : IntegratorMethod::cvode;
  o.rk4_substeps = static_cast<int>(r.integer("rk4_substeps", 1, 1000));
  o.cvode_rtol = r.number("cvode_rtol", Range::any());
  o.cvode_atol = r.number("cvode_atol", Range::any());
  o.cvode_multistep = r.choice("cvode_multistep", {"adams", "bdf"}) == 0 ? CvodeMultistep::adams : CvodeMultistep::bdf;
  enforce(o.validate(), r);
  r.finish();
  return o;
}

ValidationSpec read_validation(JsonReader r, FlightMode mode) {
  ValidationSpec v;
  std::tie(v.scenario, v.count) = read_scenario_samples(r, "scenarios", 100000);
  v.requirements = read_requirements(r, "requirements", mode);
  r.finish();
  return v;
}

struct ProblemSections {
  Problem problem;
  std::optional<TuningSpec> tuning;
};

ProblemSections read_problem_file(const std::string& path) {
  ProblemSections sections;
  Problem& p = sections.problem;
  p.file = path;
  const std::string bytes = read_input_file(path);
  p.sha256 = sha256_hex(bytes);
  const nlohmann::json json = parse_json_text(bytes, path);
  JsonReader r(json, path);
  if (r.string("format") != "quadtune.problem") r.fail("format", "must be \"quadtune.problem\"");
  r.integer("version", kProblemFormatVersion, kProblemFormatVersion);
  p.name = r.string("name");
  if (p.name.empty() || p.name.find_first_of("/\\ ") != std::string::npos)
    r.fail("name", "must be a non-empty name without spaces or slashes (it names the results directory)");
  p.description = r.string("description");
  p.airframe_file = resolve_path(path, r.string("airframe"));
  p.airframe = load_airframe(p.airframe_file);
  p.mode = r.choice("mode", {"attitude", "position"}) == 0 ? FlightMode::attitude : FlightMode::position;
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
  p.timing.duration_s = flight.number("duration_s", Range::any());
  p.timing.control_rate_hz = flight.number("control_rate_hz", Range::any());
  enforce(p.timing.validate(), flight);
  if (p.timing.control_rate_hz != p.gain_set.control_rate_hz)
    flight.fail("control_rate_hz", "value " + describe_value(p.timing.control_rate_hz) +
                                       " differs from the gain set's control_rate_hz " +
                                       describe_value(p.gain_set.control_rate_hz));
  p.integrator = read_integrator(flight.object("integrator"));
  JsonReader crash = flight.object("crash_limits");
  p.limits.max_tilt_rad = crash.number("max_tilt_rad", Range::any());
  p.limits.max_tracking_error_m = crash.number("max_tracking_error_m", Range::any());
  enforce(p.limits.validate(), crash);
  crash.finish();
  flight.finish();
  {
    JsonReader sc = r.object("scenario");
    p.scenario = read_scenario_spec(sc);
  }
  if (r.has("validation")) p.validation = read_validation(r.object("validation"), p.mode);
  if (r.has("tuning")) {
    JsonReader tuning = r.object("tuning");
    sections.tuning = read_tuning_spec(tuning, p.gain_set);
  }
  r.finish();
  return sections;
}

}  // namespace

Problem load_problem(const std::string& path) { return read_problem_file(path).problem; }

TunableProblem load_tunable_problem(const std::string& path) {
  ProblemSections sections = read_problem_file(path);
  if (!sections.tuning) throw InputError(path + ": /tuning: missing: this problem has no tuning section");
  return {std::move(sections.problem), std::move(*sections.tuning)};
}

}  // namespace quadtune
