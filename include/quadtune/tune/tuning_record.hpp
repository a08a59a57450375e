#pragma once
// What a tuning run leaves behind, built from its result: the tuned gain set with its provenance
// (the tuning record travels inside it; no wall times, so the same seed gives the same bytes), the
// report (report.json: stages, wall times, costs, every searched gain before and after, the gains
// that ended on a bound of the search space) and the history rows. io writes them.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadtune/tune/sensitivity.hpp"
#include "quadtune/tune/tuner.hpp"

namespace quadtune {

// Who made the gain set: "quadtune <version>" and the source commit.
struct ToolIdentity {
  std::string tool;
  std::string commit;
};

// A searched gain that ended within 1e-6 (in theta) of a bound of its search interval: the data
// would have taken it further, so the user should widen the bound.
struct GainAtBound {
  std::string label;  // "beta[z]"
  bool upper = false;
  double bound = 0.0;
};
std::vector<GainAtBound> gains_at_bounds(const SearchSpace& space, const std::vector<double>& theta);

GainSet tuned_gain_set(const Problem& problem, const TuningSpec& spec, const TuningCost& cost,
                       const TuningResult& result, const ToolIdentity& identity);

// sensitivity: at the tuned gains (report.json "sensitivity"), or null to leave it out.
nlohmann::ordered_json tuning_report(const Problem& problem, const TuningSpec& spec, const TuningCost& cost,
                                     const TuningResult& result, const Sensitivity* sensitivity = nullptr);
nlohmann::ordered_json sensitivity_json(const Sensitivity& s, const SearchSpace& space);

// The history's column names and one row of values per evaluation (gains in their own units).
std::vector<std::string> history_columns(const SearchSpace& space);
std::vector<std::vector<double>> history_rows(const TuningResult& result, const SearchSpace& space);

}  // namespace quadtune
