#include "quadtune/workflow/validate.hpp"

#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/flight_files.hpp"
#include "quadtune/io/output_files.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/io/requirements_file.hpp"
#include "quadtune/io/sha256.hpp"
#include "quadtune/report/figures.hpp"
#include "quadtune/report/validation_report.hpp"
#include "quadtune/sim/simulation.hpp"
#include "quadtune/workflow/interruption.hpp"

namespace quadtune {
namespace {

// The scenarios to fly: the request's disturbance set or the problem's validation section, and
// how many of them.
void choose_scenarios(ValidationJob& job, const ValidationRequest& r) {
  const Problem& p = job.problem;
  if (!r.set_file.empty()) {
    auto set = std::make_unique<DisturbanceSet>(load_disturbance_set(r.set_file));
    job.inputs["scenarios"] = {{"kind", "disturbance_set"}, {"file", set->file}, {"sha256", set->sha256}, {"name", set->name}};
    job.set = set.get();
    job.source = std::move(set);
  } else {
    if (!p.validation)
      throw InputError(p.file + ": /validation: the problem has no validation section; give --set FILE");
    if (r.worst_case)
      throw InputError("--worst-case: searches the parameter box of a disturbance set's generator; give --set FILE");
    job.source = std::make_unique<ValidationSamples>(p.name, p.validation->scenario, p.validation->count);
    job.inputs["scenarios"] = {{"kind", "problem_validation"}, {"file", p.file}, {"sha256", p.sha256}};
  }
  job.count = job.source->size();
  if (r.has_count) {
    if (r.count < 1 || r.count > job.source->size())
      throw InputError("--count: value " + std::to_string(r.count) + " is out of range: the scenarios hold 1.." +
                       std::to_string(job.source->size()));
    job.count = static_cast<int>(r.count);
  }
  job.inputs["count"] = job.count;
}

// The requirements to judge: the request's file or the problem's validation requirements.
void choose_requirements(ValidationJob& job, const ValidationRequest& r) {
  const Problem& p = job.problem;
  if (!r.requirements_file.empty()) {
    RequirementsFile file = load_requirements_file(r.requirements_file, p.mode);
    job.requirements = file.requirements;
    job.inputs["requirements"] = {{"kind", "file"}, {"file", file.file}, {"sha256", file.sha256}, {"name", file.name}};
  } else {
    if (!p.validation)
      throw InputError(p.file + ": /validation: the problem states no requirements; give --requirements FILE");
    job.requirements = p.validation->requirements;
    job.inputs["requirements"] = {{"kind", "problem"}, {"file", p.file}, {"sha256", p.sha256}};
  }
}

// The worst scenario flown again, with its trace and flight figures.
void write_worst_scenario(const ValidationJob& job, int k, const std::string& dir, const std::string& title) {
  ensure_directory(dir);
  const DrawnScenario drawn = job.source->draw(k);
  const SimulationResult r = simulate_flight(job.problem, job.gains, drawn.scenario);
  write_file_atomically(dir + "/trace.csv", flight_trace_csv(r.record, job.gains.type));
  write_flight_figures(dir + "/trace.csv", dir, title + ", worst scenario " + std::to_string(k));
}

// worst_case.json: the search, its start, the worst point in the parameter box and the
// requirements judged on its flight alone.
nlohmann::ordered_json worst_case_json(const ValidationJob& job, const WorstCaseOptions& options,
                                       const WorstCaseOutcome& outcome, int start) {
  const WorstCase& w = outcome.found;
  nlohmann::ordered_json s;
  s["algorithm"] = options.algorithm;
  s["initial_step"] = options.initial_step;
  s["evaluations"] = w.search.evaluations;
  s["stop_reason"] = w.search.stop_reason;
  s["start_scenario"] = start;
  s["start_score"] = w.start_margin;
  s["score"] = w.search.best_value;
  s["worse_than_every_scenario_flown"] = w.search.best_value < w.start_margin;
  s["replay"] = {{"set", "worst_case/worst_case_set.json"}, {"scenario", outcome.replay_index}};
  s["parameters"] = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < w.box.size(); ++i)
    s["parameters"].push_back({{"path", w.box[i].path}, {"low", w.box[i].low}, {"high", w.box[i].high},
                               {"drawn", w.box[i].drawn}, {"worst", w.values[i]}});
  bool holds = true;
  s["requirements"] = nlohmann::ordered_json::array();
  for (const Requirement& r : without_evidence(job.requirements)) {
    const RequirementResult result = evaluate(r, {{0, &w.metrics}});
    holds = holds && result.holds;
    s["requirements"].push_back(requirement_json(result));
  }
  s["holds"] = holds;
  s["metrics"] = metrics_to_json(w.metrics);
  s["history"] = w.search.values;  // every flight's severity score, in the order flown
  return s;
}

}  // namespace

ValidationJob load_validation_job(const ValidationRequest& r, const WarningSink& warn) {
  if (r.worst_case) check_worst_case_algorithm(r.worst.algorithm);
  if (const RuleCheck broken = r.worst.validate())  // CLI11's Range lets NaN through
    throw InputError((broken->field == "initial_step" ? "--worst-case-step: " : "--worst-case-evaluations: ") +
                     broken->message);
  ValidationJob job;
  job.problem = load_problem(r.problem_file);
  Problem& p = job.problem;
  job.gains = gains_to_fly(p, r.gains_file, warn);
  p.timing.control_rate_hz = job.gains.control_rate_hz;
  const std::string gains_file = r.gains_file.empty() ? p.gain_set_file : r.gains_file;
  job.inputs["problem"] = {{"file", p.file}, {"sha256", p.sha256}, {"name", p.name}};
  job.inputs["gain_set"] = {{"file", gains_file}, {"sha256", sha256_hex(read_file_bytes(gains_file))},
                            {"controller", to_string(job.gains.type)}, {"mode", to_string(job.gains.mode)}};
  choose_scenarios(job, r);
  choose_requirements(job, r);
  return job;
}

std::string validation_title(const ValidationJob& job) {
  return job.problem.name + ", " + to_string(job.gains.type) + ", " + std::to_string(job.count) + " scenarios";
}

ValidationVerdict write_validation_files(const ValidationJob& job, const std::vector<ScenarioOutcome>& outcomes,
                                         const std::string& out, bool figures, const std::string& tool,
                                         const std::atomic<int>* interrupt) {
  const ValidationVerdict verdict = judge(outcomes, job.requirements, job.problem.mode, job.problem.timing.duration_s);
  const std::string title = validation_title(job);
  write_file_atomically(out + "/scenarios.json", scenarios_json(job.inputs, outcomes));
  write_file_atomically(out + "/scenarios.csv", scenarios_csv(outcomes, job.problem.mode));
  write_file_atomically(out + "/aggregates.csv", aggregates_csv(verdict));
  if (figures) {
    std::vector<std::string> pngs = write_validation_figures(outcomes, verdict, job.problem.mode, out, title);
    throw_if_interrupted(interrupt);
    write_worst_scenario(job, verdict.worst_scenario, out + "/worst_scenario", title);
    throw_if_interrupted(interrupt);
    pngs.push_back(out + "/worst_scenario/tracking_error.png");
    write_file_atomically(out + "/report.html", validation_html(job.inputs, verdict, job.problem.mode, title, tool, pngs));
  }
  return verdict;
}

WorstCaseOutcome write_worst_case(const ValidationJob& job, const WorstCaseOptions& options, int start,
                                  const std::string& out, const std::string& title, bool figures) {
  WorstCaseOutcome outcome;
  outcome.found = search_worst_case(job.problem, job.gains, *job.source, start, job.requirements, options);
  const WorstCase& w = outcome.found;
  const std::string dir = out + "/worst_case";
  ensure_directory(dir);
  const ReplaySet replay = job.set->replay_set_with(
      start, w.values, "The worst case quadtune validate --worst-case found from scenario " + std::to_string(start) +
                           " of " + job.set->file + " for " + job.inputs["gain_set"]["file"].get<std::string>() +
                           " (worst_case.json names the scenario to fly).");
  write_file_atomically(dir + "/worst_case_set.json", replay.set.dump(2) + "\n");
  outcome.replay_index = replay.index;
  nlohmann::ordered_json s = worst_case_json(job, options, outcome, start);
  outcome.holds = s["holds"].get<bool>();
  write_file_atomically(dir + "/worst_case.json", s.dump(2) + "\n");
  if (figures) {
    const SimulationResult r = simulate_flight(job.problem, job.gains, job.set->draw_with(start, w.values).scenario);
    write_file_atomically(dir + "/trace.csv", flight_trace_csv(r.record, job.gains.type));
    write_flight_figures(dir + "/trace.csv", dir, title + ", worst case found");
  }
  s.erase("metrics");
  s.erase("history");
  outcome.summary = std::move(s);
  return outcome;
}

}  // namespace quadtune
