// libFuzzer: gain-set files (runtime/gain_set_file.hpp; docs/formats.md). Text entry point:
// parse_json_text + read_gain_set, exactly what load_gain_set does after reading the file. An
// accepted gain set must keep the writer's promise: written, read and written again, the same bytes.
#include "fuzz_support.hpp"
#include "quadtune/runtime/gain_set_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadtune;
  const std::string text = fuzz::as_text(data, size);
  GainSet set;
  if (!fuzz::accepts([&] { set = read_gain_set(parse_json_text(text, "fuzz.json"), "fuzz.json"); })) return 0;
  const std::string written = gain_set_to_string(set);
  GainSet again;
  FUZZ_REQUIRE(fuzz::accepts([&] { again = read_gain_set(parse_json_text(written, "written.json"), "written.json"); }));
  FUZZ_REQUIRE(gain_set_to_string(again) == written);
  return 0;
}
