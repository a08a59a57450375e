#include "quadtune/tune/worst_case.hpp"

#include <nlopt.hpp>

#include <cmath>
#include <stdexcept>

#include "quadtune/core/strict_json.hpp"
#include "quadtune/sim/simulation.hpp"
#include "quadtune/tune/nlopt_names.hpp"

namespace quadtune {
namespace {

struct Search {
  const std::function<double(const std::vector<double>&)>* f;
  BoxSearchResult* result;
};

double objective(const std::vector<double>& x, std::vector<double>& /*grad: derivative-free*/, void* data) {
  Search& s = *static_cast<Search*>(data);
  double v = (*s.f)(x);
  if (!std::isfinite(v)) v = 1e30;
  s.result->values.push_back(v);
  ++s.result->evaluations;
  if (s.result->evaluations == 1 || v < s.result->best_value) {
    s.result->best_value = v;
    s.result->best_x = x;
  }
  return v;
}

}  // namespace

void check_worst_case_algorithm(const std::string& algorithm) {
  const std::string kind = algorithm.substr(0, 3);
  if (nlopt_algorithm_code(algorithm) < 0 || (kind != "LN_" && kind != "GN_"))
    throw InputError("--worst-case-algorithm: \"" + algorithm +
                     "\" is not an NLopt derivative-free algorithm (LN_* or GN_*, e.g. LN_BOBYQA, LN_SBPLX, GN_CRS2_LM)");
}

RuleCheck WorstCaseOptions::validate() const {
  if (auto v = check_integer("max_evaluations", max_evaluations, 2, 100000)) return v;
  return check_number("initial_step", initial_step, Range::closed(1e-6, 0.5));
}

BoxSearchResult minimise_in_unit_box(const std::function<double(const std::vector<double>&)>& f,
                                     const std::vector<double>& x0, const std::string& algorithm,
                                     int max_evaluations, double initial_step, std::uint64_t seed) {
  if (x0.empty()) throw std::invalid_argument("minimise_in_unit_box: nothing to search (no parameter)");
  check_worst_case_algorithm(algorithm);
  const int code = nlopt_algorithm_code(algorithm);
  BoxSearchResult result;
  Search search{&f, &result};
  nlopt::srand(static_cast<unsigned long>(seed));
  nlopt::opt opt(static_cast<nlopt::algorithm>(code), static_cast<unsigned>(x0.size()));
  opt.set_lower_bounds(std::vector<double>(x0.size(), 0.0));
  opt.set_upper_bounds(std::vector<double>(x0.size(), 1.0));
  opt.set_min_objective(objective, &search);
  opt.set_maxeval(max_evaluations);
  opt.set_xtol_rel(1e-6);
  opt.set_initial_step(initial_step);
  std::vector<double> x = x0;
  double value = 0.0;
  try {
    result.stop_reason = nlopt_result_to_string(static_cast<nlopt_result>(opt.optimize(x, value)));
  } catch (const nlopt::roundoff_limited&) {
    result.stop_reason = "ROUNDOFF_LIMITED";
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("NLopt " + algorithm + " refused the search: " + e.what());
  } catch (const std::runtime_error&) {
    if (opt.last_optimize_result() != nlopt::FAILURE) throw;
    result.stop_reason = "FAILURE (the algorithm gave up; best point kept)";
  }
  return result;
}

WorstCase search_worst_case(const Problem& problem, const GainSet& gains, const ScenarioSource& source, int start,
                            const std::vector<Requirement>& requirements, const WorstCaseOptions& options) {
  if (const RuleCheck broken = options.validate())
    throw std::invalid_argument("search_worst_case: " + broken->field + ": " + broken->message);
  WorstCase w;
  w.start = start;
  w.box = source.search_box(start);
  std::vector<double> x0;  // the parameters of non-zero width, scaled to [0, 1]
  for (const SearchableParameter& p : w.box)
    if (p.high > p.low) x0.push_back((p.drawn - p.low) / (p.high - p.low));
  if (x0.empty())
    throw InputError("--worst-case: scenario " + std::to_string(start) + " has no continuous parameter to move (a fixed "
                     "scenario, or only fixed and choice distributions)");
  auto values_at = [&](const std::vector<double>& x) {
    std::vector<double> v;
    std::size_t i = 0;
    for (const SearchableParameter& p : w.box) v.push_back(p.high > p.low ? p.low + x.at(i++) * (p.high - p.low) : p.drawn);
    return v;
  };
  auto margin = [&](const std::vector<double>& x) {
    try {
      const Scenario s = source.draw_with(start, values_at(x)).scenario;
      return severity_score(requirements, simulate_flight_metrics(problem, gains, s), problem.timing.duration_s);
    } catch (const InputError&) {
      return 1e3;
    }
  };
  w.start_margin = severity_score(requirements, simulate_flight_metrics(problem, gains, source.draw(start).scenario),
                                  problem.timing.duration_s);
  w.search = minimise_in_unit_box(margin, x0, options.algorithm, options.max_evaluations, options.initial_step,
                                  options.seed);
  w.values = values_at(w.search.best_x);
  w.metrics = simulate_flight_metrics(problem, gains, source.draw_with(start, w.values).scenario);
  return w;
}

}  // namespace quadtune
