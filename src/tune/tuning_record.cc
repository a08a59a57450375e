#include "quadtune/tune/tuning_record.hpp"
#include <cmath>

namespace quadtune {

namespace {

nlohmann::json terms_json(const CostTerms& t) {
  return {{"total", t.total()}, {"track", t.track}, {"effort", t.effort}, {"chatter", t.chatter},
          {"saturation", t.saturation}, {"crash", t.crash}};
}

}  // namespace

std::vector<GainAtBound> gains_at_bounds(const SearchSpace& space, const std::vector<double>& theta) {
  constexpr double kTolerance = 1e-6;
  std::vector<GainAtBound> at;
  for (std::size_t j = 0; j < space.parameters.size(); ++j) {
    const SearchParameter& p = space.parameters[j];
    if (theta[j] <= kTolerance) at.push_back({p.label(), false, p.lo});
    if (theta[j] >= 1.0 - kTolerance) at.push_back({p.label(), true, p.hi});
  }
  return at;
}

GainSet tuned_gain_set(const Problem& problem, const TuningSpec& spec, const TuningCost& cost,
                       const TuningResult& result, const ToolIdentity& identity) {
  GainSet tuned = cost.space().apply(problem.gain_set, result.best_theta);
  nlohmann::json record;
  record["commit"] = identity.commit;
  record["seed"] = spec.seed;
  record["pipeline"] = nlohmann::json::array();
  for (std::size_t i = 0; i < spec.stages.size(); ++i)
    record["pipeline"].push_back({{"stage", spec.stages[i].describe()}, {"evaluations", result.stages[i].evaluations}});
  record["evaluations"] = result.history.size();
  if (spec.training_set) {
    nlohmann::json sets = nlohmann::json::array();
    for (const TrainingSetFile& s : spec.training_set->sets)
      sets.push_back({{"set", s.name}, {"file", s.file}, {"sha256", s.sha256}});
    record["training_scenarios"] = {{"sets", sets}, {"draws", "held-out (pool training)"}, {"count", spec.training_count}};
  } else
    record["training_scenarios"] = {{"name", spec.training.name}, {"seed", spec.training.seed}, {"count", spec.training_count}};
  record["cost_before"] = terms_json(result.start.terms);
  record["cost_after"] = terms_json(result.best.terms);
  record["searched"] = nlohmann::json::array();
  for (const SearchParameter& p : cost.space().parameters) record["searched"].push_back(p.label());
  // A run a signal stopped: its best point so far, marked (docs/formats.md §1.9); only then, so
  // that a finished run's bytes do not change.
  if (result.interrupted) {
    record["incomplete"] = true;
    record["stop_reason"] = kInterrupted;
  }
  tuned.provenance.tool = identity.tool;
  tuned.provenance.problem = problem.name;
  tuned.provenance.problem_sha256 = problem.sha256;
  tuned.provenance.note = "tuned by quadtune tune from " + problem.gain_set_file;
  if (result.interrupted)
    tuned.provenance.note = "INCOMPLETE (interrupted after " + std::to_string(result.history.size()) +
                            " evaluations; quadtune tune --resume continues it): " + tuned.provenance.note;
  tuned.provenance.tuning_json = record.dump();
  return tuned;
}

nlohmann::ordered_json sensitivity_json(const Sensitivity& s, const SearchSpace& space) {
  nlohmann::ordered_json j;
  j["cost"] = s.cost;
  j["definition"] = "docs/cost.md §7: u = ln(gain); gradient dJ/du and Gauss-Newton curvature H = J_u^T J_u from "
                    "the exact residual Jacobian; relative cost change J(gain (1 +- 0.1))/J - 1, flown and predicted "
                    "by the quadratic model";
  auto change = [](bool valid, double flown, const std::string& why) {
    return valid ? nlohmann::ordered_json(flown) : nlohmann::ordered_json(why);
  };
  nlohmann::ordered_json gains = nlohmann::ordered_json::array();
  for (const GainSensitivity& g : s.gains)
    gains.push_back({{"gain", g.label}, {"value", g.value}, {"dJ_dln_gain", g.gradient}, {"curvature", g.curvature},
                     {"minus_10_percent", {{"flown", change(g.flown_minus_valid, g.flown_minus, g.why_minus)},
                                           {"predicted", g.predicted_minus}}},
                     {"plus_10_percent", {{"flown", change(g.flown_plus_valid, g.flown_plus, g.why_plus)},
                                          {"predicted", g.predicted_plus}}}});
  j["gains"] = gains;
  j["relative_eigenvalues"] = s.relative_eigenvalues;
  nlohmann::ordered_json weak = nlohmann::ordered_json::array();
  for (const WeakDirection& w : s.weak) {
    nlohmann::ordered_json combination = nlohmann::ordered_json::object();
    for (std::size_t k = 0; k < w.combination.size(); ++k)
      if (std::abs(w.combination[k]) >= 0.1) combination[space.parameters[k].label()] = w.combination[k];
    weak.push_back({{"relative_eigenvalue", w.relative_eigenvalue},
                    {"pinned_down", w.relative_eigenvalue >= Sensitivity::kWeak},
                    {"combination_dln_gain", combination}});
  }
  j["least_determined_directions"] = weak;
  return j;
}

nlohmann::ordered_json tuning_report(const Problem& problem, const TuningSpec& spec, const TuningCost& cost,
                                     const TuningResult& result, const Sensitivity* sensitivity) {
  nlohmann::ordered_json report;
  report["problem"] = problem.name;
  report["problem_file"] = problem.file;
  report["problem_sha256"] = problem.sha256;
  report["seed"] = spec.seed;
  report["threads"] = spec.threads;
  report["wall_s"] = result.wall_s;
  report["evaluations"] = result.history.size();
  report["evaluations_per_s"] = static_cast<double>(result.history.size()) / result.wall_s;
  if (result.interrupted) report["interrupted"] = {{"signal", result.interrupted}, {"incomplete", true}};
  if (result.replayed > 0) report["replayed_evaluations"] = result.replayed;
  report["stages"] = nlohmann::ordered_json::array();
  for (const StageResult& s : result.stages) {
    report["stages"].push_back({{"optimizer", s.optimizer}, {"evaluations", s.evaluations}, {"best_cost", s.best_cost},
                                {"stop_reason", s.stop_reason}, {"wall_s", s.wall_s}});
    if (s.nonfinite_jacobians > 0) report["stages"].back()["nonfinite_jacobians"] = s.nonfinite_jacobians;
    if (s.failed_steps > 0) report["stages"].back()["failed_steps_nonfinite_residuals"] = s.failed_steps;
    if (!s.held_on_bounds.empty()) {
      nlohmann::ordered_json held = nlohmann::ordered_json::array();
      for (int j : s.held_on_bounds) held.push_back(cost.space().parameters[static_cast<std::size_t>(j)].label());
      report["stages"].back()["held_on_bounds"] = held;
    }
  }
  report["cost_before"] = terms_json(result.start.terms);
  report["cost_after"] = terms_json(result.best.terms);
  report["crashed_scenarios_after"] = result.best.crashed;
  const std::vector<GainAtBound> at = gains_at_bounds(cost.space(), result.best_theta);
  nlohmann::ordered_json gains = nlohmann::ordered_json::array();
  for (std::size_t j = 0; j < cost.space().parameters.size(); ++j) {
    const SearchParameter& p = cost.space().parameters[j];
    std::string bound = "none";
    for (const GainAtBound& b : at)
      if (b.label == p.label()) bound = b.upper ? "upper" : "lower";
    gains.push_back({{"gain", p.label()}, {"before", p.gain_value(result.start_theta[j])},
                     {"after", p.gain_value(result.best_theta[j])}, {"bounds", {p.lo, p.hi}},
                     {"scale", p.log_scale ? "log" : "linear"}, {"at_bound", bound}});
  }
  report["gains"] = gains;
  report["gains_at_bounds"] = at.size();
  const CostNormalisers& n = cost.context().normalisers;
  report["normalisers"] = {{"track", {n.track(0), n.track(1), n.track(2), n.track(3)}},
                           {"effort", {n.effort(0), n.effort(1), n.effort(2), n.effort(3)}},
                           {"chatter", n.chatter}};
  if (sensitivity) report["sensitivity"] = sensitivity_json(*sensitivity, cost.space());
  return report;
}

std::vector<std::string> history_columns(const SearchSpace& space) {
  std::vector<std::string> columns = {"evaluation", "stage", "gradient", "wall_s", "cost", "track", "effort",
                                      "chatter", "saturation", "crash", "crashed_scenarios"};
  for (const SearchParameter& p : space.parameters) columns.push_back(p.label());
  return columns;
}

std::vector<std::vector<double>> history_rows(const TuningResult& result, const SearchSpace& space) {
  std::vector<std::vector<double>> rows;
  rows.reserve(result.history.size());
  for (const HistoryRow& r : result.history) {
    std::vector<double> row = {static_cast<double>(r.evaluation), static_cast<double>(r.stage), r.gradient ? 1.0 : 0.0,
                               r.wall_s, r.cost, r.terms.track, r.terms.effort, r.terms.chatter, r.terms.saturation,
                               r.terms.crash, static_cast<double>(r.crashed)};
    for (std::size_t j = 0; j < space.parameters.size(); ++j) row.push_back(space.parameters[j].gain_value(r.theta[j]));
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace quadtune
