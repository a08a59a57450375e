// quadtune export: a gain set onto a vehicle, as the runtime's JSON, a self-contained C++ header or
// a ROS 2 parameter file (docs/formats.md §8), behind a gate: a passing validation record for this
// exact gain set (its SHA-256), or --force, which the export's provenance then records. Never
// overwrites a file without --force. For NN-TSMC it reports, per channel, the odd ratios h/n nearest
// to the tuned exponent and the problem's tuning cost at each; --snap exports the best of them.
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>

#include "cli/commands.hpp"
#include "cli/tool_identity.hpp"
#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/gain_export.hpp"
#include "quadtune/io/output_files.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/io/sha256.hpp"
#include "quadtune/io/validation_files.hpp"
#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/tune/odd_ratios.hpp"
#include "quadtune/tune/tuning_cost.hpp"

namespace quadtune::cli {
namespace {

const std::string kTool = tool_description();
const char* const kChannelNames[4] = {"z", "roll", "pitch", "yaw"};

struct ExportOptions {
  std::string gains_file, format, scalar, validation_file, problem_file, out_file;
  std::string name = "quadtune_gains", node = "quadtune_controller";
  int odd_max = 99, threads = 0;
  bool snap = false, force = false, quiet = false;
};

// The validation record's verdict on this gain file, or why it gives none.
struct GateVerdict {
  bool passes = false;
  bool failed = false;  // the record judged these gains and they failed: validating again cannot help
  int scenarios_needed = 0;  // > 0: they passed on too few scenarios for the bound the gate applies
  std::string reason;  // why it does not pass
  std::string problem_file, problem_sha256;
};

// A record's verdict must follow from its own contents: at least one scenario, a crash count within
// it, and "pass" exactly when every requirement it lists holds (a hand-edited record is refused).
void check_record_agrees(const nlohmann::json& j, const std::string& path) {
  const nlohmann::json& count = j.at(nlohmann::json::json_pointer("/inputs/count"));
  if (count.get<long>() < 1) throw InputError(path + ": /inputs/count: must be at least 1 (the scenarios flown)");
  const nlohmann::json crashed = j.value("crashed_scenarios", nlohmann::json());
  if (!crashed.is_number_integer() || crashed.get<long>() < 0 || crashed.get<long>() > count.get<long>())
    throw InputError(path + ": /crashed_scenarios: must be a whole number in [0, /inputs/count]");
  const nlohmann::json requirements = j.value("requirements", nlohmann::json());
  if (!requirements.is_array() || requirements.empty())
    throw InputError(path + ": /requirements: must list the requirements judged");
  bool all_hold = true;
  for (std::size_t i = 0; i < requirements.size(); ++i) {
    const nlohmann::json& r = requirements[i];
    if (!r.is_object() || !r.contains("holds") || !r.at("holds").is_boolean())
      throw InputError(path + ": /requirements/" + std::to_string(i) + "/holds: must be true or false");
    all_hold = all_hold && r.at("holds").get<bool>();
  }
  const std::string verdict = j.at("verdict").get<std::string>();
  if (all_hold ? verdict != "pass" : verdict != "fail" && verdict != "not_enough_evidence")
    throw InputError(path + ": /verdict: \"" + verdict + "\" does not follow from its requirements (" +
                     (all_hold ? "every one holds" : "one does not hold") + ")");
  // The evidence: its counts agree with the record's, and its bound is the one they give.
  const nlohmann::json evidence = j.value("evidence", nlohmann::json());
  const auto whole = [&](const char* key) { return evidence.contains(key) && evidence.at(key).is_number_integer(); };
  if (!evidence.is_object() || !whole("scenarios") || !whole("failed_scenarios"))
    throw InputError(path + ": /evidence: must hold the scenarios and the failed_scenarios as whole numbers");
  if (evidence.at("scenarios") != count)
    throw InputError(path + ": /evidence/scenarios: must equal /inputs/count");
  const long failed = evidence.at("failed_scenarios").get<long>();
  if (failed < crashed.get<long>() || failed > count.get<long>())
    throw InputError(path + ": /evidence/failed_scenarios: must lie in [/crashed_scenarios, /inputs/count] (a crash fails)");
}

// The record's failure_probability requirement, else the gate's default: at most 5 % at 95 %.
void required_evidence(const nlohmann::json& j, const std::string& path, ExportRecord& record) {
  record.required_bound = 0.05;
  record.confidence = kEvidenceConfidence;
  record.required_by = "the export gate's default";
  const nlohmann::json& requirements = j.at("requirements");
  for (std::size_t i = 0; i < requirements.size(); ++i) {
    const nlohmann::json& r = requirements[i];
    if (!r.contains("metric") || r.at("metric") != kFailureProbability) continue;
    const std::string at = path + ": /requirements/" + std::to_string(i);
    const nlohmann::json max = r.value("max", nlohmann::json()), confidence = r.value("confidence", nlohmann::json());
    if (!max.is_number() || !(max.get<double>() > 0.0 && max.get<double>() < 1.0))
      throw InputError(at + "/max: must be a probability in (0, 1)");
    if (!confidence.is_number() || !(confidence.get<double>() > 0.0 && confidence.get<double>() < 1.0))
      throw InputError(at + "/confidence: must be in (0, 1)");
    record.required_bound = max.get<double>();
    record.confidence = confidence.get<double>();
    record.required_by = "the record's requirement";
  }
}

GateVerdict judge_record(const std::string& path, const std::string& gain_sha256, ExportRecord& record) {
  GateVerdict v;
  if (path.empty()) {
    v.reason = "no validation record was given (--validation)";
    return v;
  }
  const std::string text = read_input_file(path);
  const nlohmann::json j = parse_json_text(text, path);
  // The value at a path of object keys, or nullptr when an object on the way or the key is missing.
  auto find = [&](std::initializer_list<const char*> keys) -> const nlohmann::json* {
    const nlohmann::json* at = &j;
    for (const char* key : keys) {
      if (!at->is_object() || !at->contains(key)) return nullptr;
      at = &at->at(key);
    }
    return at;
  };
  auto field = [&](std::initializer_list<const char*> keys, const char* pointer) -> const nlohmann::json& {
    const nlohmann::json* at = find(keys);
    if (!at) throw InputError(path + ": " + pointer + ": missing (not a validation.json of quadtune validate)");
    return *at;
  };
  const nlohmann::json* format = find({"format"});
  if (!format || *format != "quadtune.validation")
    throw InputError(path + ": /format: must be \"quadtune.validation\" (the validation.json quadtune validate writes)");
  const nlohmann::json& verdict = field({"verdict"}, "/verdict");
  const nlohmann::json& sha = field({"inputs", "gain_set", "sha256"}, "/inputs/gain_set/sha256");
  const nlohmann::json& count = field({"inputs", "count"}, "/inputs/count");
  if (!verdict.is_string() || !sha.is_string() || !count.is_number_integer())
    throw InputError(path + ": /verdict, /inputs/gain_set/sha256 and /inputs/count must be two strings and an integer");
  if (count.get<double>() > 1e7)
    throw InputError(path + ": /inputs/count: must be at most 1e7 (more scenarios than one validation flies)");
  check_record_agrees(j, path);
  record.validation_file = path;
  record.validation_sha256 = sha256_hex(text);
  record.verdict = verdict.get<std::string>();
  record.validated_scenarios = count.get<long>();
  const nlohmann::json *problem_file = find({"inputs", "problem", "file"}), *problem_sha = find({"inputs", "problem", "sha256"});
  if (problem_file && problem_sha && problem_file->is_string() && problem_sha->is_string()) {
    v.problem_file = problem_file->get<std::string>();
    v.problem_sha256 = problem_sha->get<std::string>();
  }
  if (sha.get<std::string>() != gain_sha256) {
    v.reason = path + " validated another gain set (SHA-256 " + sha.get<std::string>() + ", this one is " + gain_sha256 + ")";
    record.verdict = "none";  // the record says nothing about this gain set
  } else if (record.verdict != "pass") {
    v.reason = path + " records the verdict \"" + record.verdict + "\" for this gain set";
    v.failed = record.verdict == "fail";
  } else {
    v.passes = true;
  }
  // The evidence, recomputed from the record's counts (its own bound is not trusted), against the
  // bound the deployment asks for.
  required_evidence(j, path, record);
  record.failed_scenarios = j.at("evidence").at("failed_scenarios").get<long>();
  record.failure_probability_bound =
      failure_probability_bound(static_cast<int>(record.failed_scenarios), static_cast<int>(record.validated_scenarios),
                                record.confidence);
  if (record.verdict == "not_enough_evidence")  // a record of another gain set has the verdict "none"
    v.scenarios_needed = scenarios_needed(record.required_bound, record.confidence);
  if (v.passes && record.failure_probability_bound > record.required_bound) {
    v.passes = false;
    char line[400];
    std::snprintf(line, sizeof line,
                  "%s passes on too little evidence for a deployment: %ld of %ld scenarios failed, so a scenario fails "
                  "with probability at most %.3g at %.0f %% confidence, and %s asks at most %.3g",
                  path.c_str(), record.failed_scenarios, record.validated_scenarios, record.failure_probability_bound,
                  100.0 * record.confidence, record.required_by.c_str(), record.required_bound);
    v.reason = line;
    v.failed = static_cast<double>(record.failed_scenarios) >= record.required_bound * record.validated_scenarios;
    v.scenarios_needed = v.failed ? 0 : scenarios_needed(record.required_bound, record.confidence);
  }
  return v;
}

// The problem whose tuning cost prices the odd ratios: --problem, else the validation record's
// (when it is still there, unchanged). Empty when there is none.
std::string pricing_problem(const ExportOptions& o, const GateVerdict& gate) {
  if (!o.problem_file.empty()) return o.problem_file;
  if (gate.problem_file.empty() || !std::filesystem::is_regular_file(gate.problem_file)) return "";
  if (sha256_hex(read_file_bytes(gate.problem_file)) != gate.problem_sha256) return "";
  return gate.problem_file;
}

struct RatioChoice {
  OddRatio ratio;
  double cost = 0.0;
};

// Per channel: the nearest odd ratios, the cost at each (that channel alone moved), and the one
// --snap takes (the cheaper; the nearer in value without a problem to price them).
GainSet report_odd_ratios(const ExportOptions& o, const GainSet& set, const std::string& problem_file) {
  std::unique_ptr<TunableProblem> tunable;
  std::unique_ptr<TuningCost> cost;
  if (!problem_file.empty()) {
    tunable = std::make_unique<TunableProblem>(load_tunable_problem(problem_file));
    Problem& p = tunable->problem;
    if (p.gain_set.type != set.type || p.gain_set.mode != set.mode)
      throw InputError(problem_file + ": tunes a " + std::string(to_string(p.gain_set.type)) +
                       " controller in another mode than the gain set " + o.gains_file + ": give --problem the one it was tuned for");
    p.gain_set.structure = set.structure;
    cost = std::make_unique<TuningCost>(p, tunable->tuning, o.threads > 0 ? o.threads : tunable->tuning.threads);
  }
  const double tuned_cost = cost ? cost->evaluate_gains(set.gains).cost : 0.0;
  if (!o.quiet) {
    std::cerr << "quadtune export: odd ratios h/n (h < n < 2h, n <= " << o.odd_max << ") nearest to each exponent";
    if (cost) std::cerr << ", priced by the tuning cost of " << problem_file << " (tuned: " << tuned_cost << ")";
    std::cerr << "\n";
  }
  GainSet snapped = set;
  for (std::size_t c = 0; c < 4; ++c) {
    const double a = set.gains.channel[c](nntsmc_gain::exponent);
    const std::vector<OddRatio> ratios = nearest_odd_ratios(a, o.odd_max);
    if (ratios.empty()) throw InputError("--odd-max: no odd ratio h/n with n <= " + std::to_string(o.odd_max));
    std::vector<RatioChoice> choices;
    for (const OddRatio& r : ratios) {
      RatioChoice choice{r, 0.0};
      if (cost) {
        ControllerGains<double> g = set.gains;
        g.channel[c](nntsmc_gain::exponent) = r.value();
        choice.cost = cost->evaluate_gains(g).cost;
      }
      choices.push_back(choice);
    }
    const RatioChoice* best = &choices.front();
    for (const RatioChoice& ch : choices) {
      const bool better = cost ? ch.cost < best->cost
                               : std::abs(ch.ratio.value() - a) < std::abs(best->ratio.value() - a);
      if (better) best = &ch;
    }
    snapped.gains.channel[c](nntsmc_gain::exponent) = best->ratio.value();
    if (o.quiet) continue;
    std::cerr << "  " << std::left << std::setw(6) << kChannelNames[c] << " a = " << std::setprecision(6) << a << ":";
    for (const RatioChoice& ch : choices) {
      std::cerr << "  " << ch.ratio.h << "/" << ch.ratio.n << " = " << ch.ratio.value();
      if (cost)
        std::cerr << " (cost " << ch.cost << ", " << std::showpos << 100.0 * (ch.cost / tuned_cost - 1.0) << std::noshowpos
                  << " %)";
      if (&ch == best) std::cerr << (o.snap ? " <- exported" : " <- --snap");
    }
    std::cerr << "\n";
  }
  if (cost && !o.quiet) {
    const double all = cost->evaluate_gains(snapped.gains).cost;
    std::cerr << "  all channels snapped: cost " << all << " (" << std::showpos << 100.0 * (all / tuned_cost - 1.0)
              << std::noshowpos << " %)\n";
  }
  return snapped;
}

int run_export(const ExportOptions& o) {
  if (o.scalar.size() && o.format != "cpp-header")
    throw InputError("--scalar: applies to --format cpp-header only (JSON and ROS 2 parameters hold doubles)");
  const ExportScalar scalar = o.scalar == "float" ? ExportScalar::float32 : ExportScalar::float64;
  if (o.format == "cpp-header" && !is_namespace_name(o.name))
    throw InputError("--namespace: \"" + o.name + "\" must be a C++ identifier of at most 64 characters that is no "
                     "keyword, not std, posix or quadtune and not reserved (a leading _, a __)");
  if (o.format == "ros2-params" && !is_identifier(o.node))
    throw InputError("--node: \"" + o.node + "\" must be a ROS 2 node name (letters, digits, underscores)");
  const std::string bytes = read_file_bytes(o.gains_file);
  const GainSet set = read_gain_set(parse_json_text(bytes, o.gains_file), o.gains_file);
  if (o.snap && set.type != ControllerType::nntsmc)
    throw InputError("--snap: a " + std::string(to_string(set.type)) + " gain set has no exponent h/n to snap");

  // A tune stopped by a signal wrote its best gains so far, marked incomplete (docs/formats.md §1.9).
  if (!set.provenance.tuning_json.empty() && !o.force &&
      nlohmann::json::parse(set.provenance.tuning_json).value("incomplete", false))
    throw InputError(o.gains_file + ": /provenance/tuning/incomplete: the tuning was interrupted before its end: "
                     "finish it with quadtune tune --resume DIR, or give --force");

  ExportRecord record;
  record.tool = kTool;
  record.gain_set_file = o.gains_file;
  record.gain_set_sha256 = sha256_hex(bytes);
  const GateVerdict gate = judge_record(o.validation_file, record.gain_set_sha256, record);
  if (!gate.passes && !o.force && gate.failed)
    throw InputError("refusing to export " + o.gains_file + ": " + gate.reason +
                     ". Validating the same gains again gives the same verdict: tune gains for the set's world with "
                     "`quadtune robust --problem P --set SET` (docs/robust.md), which validates what it keeps, or give "
                     "--force (the export then records \"forced\")");
  if (!gate.passes && !o.force && gate.scenarios_needed > 0)
    throw InputError("refusing to export " + o.gains_file + ": " + gate.reason +
                     ". More scenarios may give the evidence: validate again with --count " +
                     std::to_string(std::max(gate.scenarios_needed, static_cast<int>(record.validated_scenarios) + 1)) +
                     " or more (at least " + std::to_string(scenarios_needed(record.required_bound, record.confidence)) +
                     " with none failing), state the bound the deployment needs as a failure_probability requirement "
                     "(docs/formats.md §6), or give --force (the export then records \"forced\")");
  if (!gate.passes && !o.force)
    throw InputError("refusing to export " + o.gains_file + ": " + gate.reason +
                     ". An autopilot flies validated gains only: run `quadtune validate --problem P --gains " +
                     o.gains_file + " --out DIR` and pass --validation DIR/validation.json, or give --force (the "
                     "export then records \"forced\")");
  record.forced = !gate.passes;
  if (!o.problem_file.empty()) require_regular_file(o.problem_file);  // an input: --out must not be it
  check_output_file(o.out_file, o.force, "--out");

  GainSet exported = set;
  if (set.type == ControllerType::nntsmc) {
    const GainSet snapped = report_odd_ratios(o, set, pricing_problem(o, gate));
    if (o.snap) {
      exported = snapped;
      if (const std::string broken = gain_rule_violation(exported); !broken.empty())
        throw InputError("--snap: the snapped gain set breaks a rule: " + broken);
      record.snapped = true;
      record.snapped_from_sha256 = record.gain_set_sha256;
    }
  }
  exported = with_export_record(exported, record);

  std::string text;
  if (o.format == "json") {
    text = gain_set_to_string(exported);
    read_gain_set(parse_json_text(text, o.out_file), o.out_file);  // what we write must load
  } else if (o.format == "cpp-header") {
    try {
      rounded_to(exported, scalar);
    } catch (const InputError& e) {
      throw InputError(std::string("--scalar float: rounded to float, the gains break a rule: ") + e.what());
    }
    text = cpp_header_text(exported, scalar, o.name);
  } else {
    text = ros2_params_text(exported, o.node);
  }
  write_output_file(o.out_file, text);
  if (!o.quiet)
    std::cerr << "quadtune export: wrote " << o.out_file << " (" << o.format << ", validation " << record.verdict
              << (record.forced ? ", FORCED" : "") << (record.snapped ? ", snapped" : "") << ")\n";
  return 0;
}

}  // namespace

void add_export_command(CLI::App& app, Action& run) {
  auto o = std::make_shared<ExportOptions>();
  CLI::App* cmd = app.add_subcommand("export", "Export a validated gain set as JSON, a C++ header or ROS 2 parameters");
  cmd->add_option("--gains", o->gains_file, "Gain set to export (e.g. results/paper/gains.json)")->required();
  cmd->add_option("--format", o->format, "json | cpp-header | ros2-params")
      ->required()
      ->check(CLI::Validator(
          [](std::string& value) -> std::string {
            if (value == "c-header") return "c-header is now cpp-header: the header is C++17 (a namespace, constexpr), not C";
            if (value != "json" && value != "cpp-header" && value != "ros2-params")
              return "\"" + value + "\" is not one of json, cpp-header, ros2-params";
            return "";
          },
          "FORMAT"));
  cmd->add_option("--scalar", o->scalar, "float | double: the header's number type [double]")
      ->check(CLI::IsMember({"float", "double"}));
  cmd->add_option("--validation", o->validation_file,
                  "validation.json of `quadtune validate` for this gain set (the gate: its verdict must be pass)");
  cmd->add_option("--problem", o->problem_file,
                  "Problem whose tuning cost prices the odd ratios (default: the validation record's problem)");
  cmd->add_flag("--snap", o->snap, "Export the best odd ratio h/n of each channel's exponent (NN-TSMC)");
  cmd->add_option("--odd-max", o->odd_max, "Largest n of the odd ratios h/n [99]")->check(whole_number_in(3, 9999));
  cmd->add_option("--namespace", o->name, "Namespace of the C++ header [quadtune_gains]");
  cmd->add_option("--node", o->node, "ROS 2 node name of the parameter file [quadtune_controller]");
  cmd->add_option("--threads", o->threads, "Threads pricing the odd ratios")->check(whole_number_in(1, 256));
  cmd->add_option("--out", o->out_file, "File to write")->check(non_empty_path())->required();
  cmd->add_flag("--force", o->force, "Export without a passing validation record (recorded as forced), overwrite --out");
  cmd->add_flag("--quiet", o->quiet, "Print nothing but errors");
  cmd->callback([&run, o] { run = [o] { return run_export(*o); }; });
}

}  // namespace quadtune::cli
