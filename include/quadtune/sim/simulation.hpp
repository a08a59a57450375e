#pragma once
// One closed-loop flight of a problem in double precision, with the problem's integrator (RK4 or
// CVODE): what `quadtune simulate` and `quadtune validate` run.
#include <functional>

#include "quadtune/sim/problem.hpp"
#include "quadtune/sim/flight_record.hpp"

namespace quadtune {

struct SimulationResult {
  FlightRecord record;
  FlightMetrics metrics;
  IntegratorStats integrator;
};

// Flies `gains` on the problem's airframe under `scenario` (the problem's own reference, timing,
// integrator and crash limits).
SimulationResult simulate_flight(const Problem& problem, const GainSet& gains, const Scenario& scenario);

// The same flight keeping only what its metrics need (sim/flight_record.hpp, MetricSeries): the
// metrics of simulate_flight bit for bit, in a fraction of the time and memory.
FlightMetrics simulate_flight_metrics(const Problem& problem, const GainSet& gains, const Scenario& scenario);

struct StreamedFlight {
  FlightMetrics metrics;
  IntegratorStats integrator;
};

// The same flight handed tick by tick to observe (quadtune simulate writes its trace so, as the
// flight goes on): the metrics and integrator statistics of simulate_flight bit for bit, keeping
// only the metrics' series (MetricSeries) in memory.
StreamedFlight simulate_flight_streamed(const Problem& problem, const GainSet& gains, const Scenario& scenario,
                                        const std::function<void(const Tick<double>&)>& observe);

}  // namespace quadtune
