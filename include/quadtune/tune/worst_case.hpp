#pragma once
// A derivative-free search for the worst point of a box: `quadtune validate --worst-case` moves
// the continuous parameters of the worst Monte Carlo scenario within their distributions' box to
// minimise the severity score of the requirements (sim/requirements.hpp).
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "quadtune/core/rules.hpp"
#include "quadtune/sim/monte_carlo.hpp"
#include "quadtune/sim/requirements.hpp"

namespace quadtune {

struct BoxSearchResult {
  std::vector<double> best_x;   // in [0, 1]^n
  double best_value = 0.0;
  int evaluations = 0;
  std::string stop_reason;
  std::vector<double> values;  // every evaluation's value, in order
};

// Minimises f over [0, 1]^n from x0 (n >= 1) with an NLopt derivative-free algorithm (LN_* or
// GN_*), at most max_evaluations evaluations; nlopt::srand(seed) first, so a stochastic algorithm
// repeats. f's value at x0 is the first evaluation. A non-finite value of f counts as +1e30.
// InputError naming --worst-case-algorithm unless `algorithm` is an NLopt LN_* or GN_* name.
void check_worst_case_algorithm(const std::string& algorithm);

BoxSearchResult minimise_in_unit_box(const std::function<double(const std::vector<double>&)>& f,
                                     const std::vector<double>& x0, const std::string& algorithm,
                                     int max_evaluations, std::uint64_t seed);

// The worst case near scenario `start` of `source`: its searchable parameters (ScenarioSource::
// search_box) moved within their box to minimise severity_score(requirements, metrics) of the
// flight (sim/requirements.hpp). A value that breaks a scenario rule (InputError) scores +1e3: not
// a scenario at all.
struct WorstCase {
  int start = 0;
  double start_margin = 0.0;  // severity_score of scenario start as drawn
  std::vector<SearchableParameter> box;  // every searchable parameter (one of zero width stays put)
  std::vector<double> values;             // the worst point found, one per box entry, in its units
  BoxSearchResult search;
  FlightMetrics metrics;       // of the flight at the worst point
};

struct WorstCaseOptions {
  // Measured on the severe set from its worst of 40 scenarios (a crash at 7.264 s), 100 flights:
  // LN_SBPLX with steps of 0.02 of the box found a crash at 7.198 s; 0.1 steps left the crash's
  // basin; LN_BOBYQA moved less (7.257 s) and shifts its start inward by a step from the bounds.
  std::string algorithm = "LN_SBPLX";
  int max_evaluations = 200;
  double initial_step = 0.02;  // of each parameter's box
  std::uint64_t seed = 1;

  // The numbers' rules (core/rules.hpp): max_evaluations in [2, 100000], initial_step finite in
  // [1e-6, 0.5]; the algorithm is check_worst_case_algorithm's.
  RuleCheck validate() const;
};

WorstCase search_worst_case(const Problem& problem, const GainSet& gains, const ScenarioSource& source, int start,
                            const std::vector<Requirement>& requirements, const WorstCaseOptions& options);

}  // namespace quadtune
