// Headers written by `quadtune export --format cpp-header` (generated at build time from the shipped
// gain sets: tests/CMakeLists.txt), loaded into the runtime: in double they configure exactly the
// controller of the JSON and fly its trajectory bit for bit; in float they configure the JSON's
// gains rounded to float and fly within a stated distance of it.
#include <gtest/gtest.h>

#include "quadtune/runtime/exported_gain_set.hpp"  // before the headers: their to_runtime() needs it

#include "crazyflie2_circle_double.hpp"
#include "crazyflie2_circle_se3_double.hpp"
#include "paper_double.hpp"
#include "paper_float.hpp"

#include "quadtune/io/flight_files.hpp"
#include "quadtune/io/gain_export.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/sim/simulation.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

const std::string kSource = test::source_dir();

// The gain set's JSON without provenance (the header drops the tuning record and adds the export's).
std::string without_provenance(GainSet set) {
  set.provenance = Provenance{};
  return gain_set_to_string(set);
}

TEST(ExportedHeader, InDoubleConfiguresExactlyTheControllerOfTheJson) {
  for (const auto& [header, json] : std::vector<std::pair<GainSet, std::string>>{
           {paper_double::to_runtime<GainSet>(), "results/paper/gains.json"},
           {crazyflie2_circle_double::to_runtime<GainSet>(), "results/crazyflie2_circle/gains.json"},
           {crazyflie2_circle_se3_double::to_runtime<GainSet>(), "results/crazyflie2_circle_se3/gains.json"}}) {
    const GainSet loaded = load_gain_set(kSource + "/" + json);
    EXPECT_EQ(without_provenance(header), without_provenance(loaded)) << json;
    EXPECT_EQ(header.provenance.problem_sha256, loaded.provenance.problem_sha256) << json;
    EXPECT_NE(header.provenance.export_json.find("\"forced\":true"), std::string::npos) << json;
  }
}

TEST(ExportedHeader, InFloatConfiguresTheGainsRoundedToFloat) {
  const GainSet header = paper_float::to_runtime<GainSet>();
  const GainSet rounded = rounded_to(load_gain_set(kSource + "/results/paper/gains.json"), ExportScalar::float32);
  EXPECT_EQ(without_provenance(header), without_provenance(rounded));
  // The rounding happened: Gamma (tuned off its bounds) is no float.
  EXPECT_NE(header.gains.channel[0](nntsmc_gain::Gamma), load_gain_set(kSource + "/results/paper/gains.json").gains.channel[0](nntsmc_gain::Gamma));
}

TEST(ExportedHeader, FliesTheTrajectoryOfTheJsonBitForBitInDoubleAndCloseInFloat) {
  const Problem problem = load_problem(kSource + "/problems/paper.json");
  const Scenario scenario = Scenario::realise(problem.scenario);
  const GainSet json = load_gain_set(kSource + "/results/paper/gains.json");
  const SimulationResult from_json = simulate_flight(problem, json, scenario);
  const SimulationResult from_double = simulate_flight(problem, paper_double::to_runtime<GainSet>(), scenario);
  EXPECT_EQ(flight_trace_csv(from_json.record, json.type), flight_trace_csv(from_double.record, json.type));

  const SimulationResult from_float = simulate_flight(problem, paper_float::to_runtime<GainSet>(), scenario);
  ASSERT_EQ(from_float.record.size(), from_json.record.size());
  double max_position = 0.0, max_attitude = 0.0;
  for (std::size_t k = 0; k < from_json.record.size(); ++k) {
    const auto& a = from_json.record.state[k];
    const auto& b = from_float.record.state[k];
    max_position = std::max(max_position, (position_W(a) - position_W(b)).norm());
    max_attitude = std::max(max_attitude, (quaternion_WB(a) - quaternion_WB(b)).norm());
  }
  // Measured 1.8e-7 m and 9.6e-10 (docs/commands.md §6): the gains rounded to float move the
  // 10 s flight by a fraction of a micrometre.
  EXPECT_GT(max_position, 0.0);
  EXPECT_LT(max_position, 4e-7);
  EXPECT_LT(max_attitude, 4e-9);
  std::cout << "float header against JSON: max position difference " << max_position << " m, attitude state "
            << max_attitude << "\n";
}

}  // namespace
}  // namespace quadtune
