// libFuzzer: requirement files (io/requirements_file.hpp; docs/formats.md §6). The loader takes a
// path and the flight mode whose metrics are allowed: each input is loaded in both modes.
#include "fuzz_support.hpp"
#include "quadtune/io/requirements_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadtune;
  const std::string path = fuzz::write_input(data, size, "requirements.json");
  for (FlightMode mode : {FlightMode::attitude, FlightMode::position})
    fuzz::accepts([&] { FUZZ_REQUIRE(!load_requirements_file(path, mode).requirements.empty()); });
  return 0;
}
