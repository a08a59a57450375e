// libFuzzer: airframe files (io/airframe_file.hpp; docs/formats.md §11). Text entry point:
// parse_json_text + read_airframe, exactly what load_airframe does after reading the file.
#include "fuzz_support.hpp"
#include "quadtune/io/airframe_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadtune;
  const std::string text = fuzz::as_text(data, size);
  fuzz::accepts([&] { read_airframe(parse_json_text(text, "fuzz.json"), "fuzz.json"); });
  return 0;
}
