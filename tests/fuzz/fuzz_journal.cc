// libFuzzer: tuning journals (io/tuning_journal.hpp; docs/formats.md §9), what `tune --resume`
// reads: a journal or an InputError naming the file, never a crash or a read without bound.
#include "fuzz_support.hpp"
#include "quadtune/io/tuning_journal.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadtune;
  const std::string path = fuzz::write_input(data, size, "tuning_journal.bin");
  fuzz::accepts([&] { FUZZ_REQUIRE(read_journal(path).fingerprint.is_object()); });
  return 0;
}
