// libFuzzer: disturbance-set files (io/disturbance_set.hpp; docs/formats.md). The loader takes a
// path; it draws and checks every sample of every generator. An accepted set must draw each of its
// scenarios without an exception.
#include "fuzz_support.hpp"
#include "quadtune/io/disturbance_set.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadtune;
  const std::string path = fuzz::write_input(data, size, "disturbances.json");
  DisturbanceSet set;
  if (!fuzz::accepts([&] { set = load_disturbance_set(path); })) return 0;
  FUZZ_REQUIRE(set.size() >= 1);
  set.draw(0);
  set.draw(set.size() - 1);
  return 0;
}
