// libFuzzer: rotor-command CSV files (io/csv.hpp; docs/formats.md §10.2). The loader takes
// a path. An accepted schedule keeps the documented rules: starts at 0, strictly increasing times,
// finite speeds >= 0.
#include <cmath>

#include "fuzz_support.hpp"
#include "quadtune/io/csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadtune;
  const std::string path = fuzz::write_input(data, size, "commands.csv");
  RotorCommandSchedule s;
  if (!fuzz::accepts([&] { s = load_rotor_commands_csv(path); })) return 0;
  FUZZ_REQUIRE(!s.time_s.empty() && s.time_s.size() == s.speed_radps.size() && s.time_s.front() == 0.0);
  for (std::size_t k = 0; k < s.time_s.size(); ++k) {
    FUZZ_REQUIRE(k == 0 || s.time_s[k] > s.time_s[k - 1]);
    FUZZ_REQUIRE(s.speed_radps[k].allFinite() && s.speed_radps[k].minCoeff() >= 0.0);
  }
  return 0;
}
