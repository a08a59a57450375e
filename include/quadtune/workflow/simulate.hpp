#pragma once
// The work of `quadtune simulate` (docs/commands.md §3): one closed-loop flight of a
// problem, or an open-loop replay of commanded rotor speeds (docs/formats.md §10.2), its trace
// streamed to <out>/trace.csv as it goes (memory bounded whatever its length; the file appears
// under its name only once the flight has ended), and the record of what was flown: metrics.json
// of a closed-loop flight, flight.json of a replay.
#include <atomic>
#include <string>

#include <nlohmann/json.hpp>

#include "quadtune/io/csv.hpp"
#include "quadtune/plant/airframe.hpp"
#include "quadtune/sim/open_loop.hpp"
#include "quadtune/sim/simulation.hpp"

namespace quadtune {

// Which scenario a closed-loop flight flies: the problem's own (with another seed when seed >= 0),
// the nominal plant, scenario set_scenario of the disturbance set set_file, or sample
// validation_sample of the problem's validation section (negative: not asked for).
struct ScenarioChoice {
  long seed = -1;
  bool nominal = false;
  std::string set_file;
  long set_scenario = -1;
  long validation_sample = -1;
};

struct ChosenScenario {
  Scenario scenario;
  nlohmann::json record;  // the set's or the sample's record of the draw; null for the problem's own
};

// InputError naming the option when the choice mixes options that exclude each other, or asks for
// a scenario the set or the validation section does not hold.
ChosenScenario choose_scenario(const Problem& problem, const ScenarioChoice& choice);

struct TracedFlight {
  StreamedFlight flight;
  double wall_s = 0.0;  // flying and tracing
};

// Flies the scenario and streams its trace to out/trace.csv; `out` is created, and removed again
// when it was made for this flight and the flight fails. A signal (`interrupt`, looked at each
// control period; workflow/interruption.hpp) stops the flight with Interrupted, and no trace is
// left.
TracedFlight fly_traced(const Problem& problem, const GainSet& gains, const Scenario& scenario, const std::string& out,
                        NumberFormat trace_format, const std::atomic<int>* interrupt = nullptr);

// metrics.json: the problem, the gain set flown (gain_set_file), the scenario and its draw, the
// integrator and the metrics. from_set: the draw came from a disturbance set (else, when not null,
// from the validation section).
nlohmann::ordered_json flight_report(const Problem& problem, const std::string& gain_set_file, const GainSet& gains,
                                     const ChosenScenario& chosen, bool from_set, const TracedFlight& traced);

struct ReplayedFlight {
  PlantState<double> final_state;
  IntegratorStats integrator;
  double wall_s = 0.0;  // flying and tracing
};

// The open-loop replay from x0, its trace streamed to out/trace.csv (docs/formats.md §10.3); `out`
// is created, and removed again when it was made for this flight and the flight fails; a signal
// stops it as it does fly_traced.
ReplayedFlight fly_replay_traced(const Airframe& airframe, const RotorCommandSchedule& commands,
                                 const FlightTiming& timing, const IntegratorOptions& integrator,
                                 const PlantState<double>& x0, const std::string& out, NumberFormat trace_format,
                                 const std::atomic<int>* interrupt = nullptr);

// flight.json: the airframe, the commands, the timing, the integrator and the final state.
nlohmann::ordered_json replay_summary(const Airframe& airframe, const std::string& airframe_file,
                                      const std::string& rotor_commands_file, const FlightTiming& timing,
                                      const IntegratorOptions& integrator, const ReplayedFlight& replayed);

}  // namespace quadtune
