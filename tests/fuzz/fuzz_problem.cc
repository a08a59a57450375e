// libFuzzer: problem files (io/problem_file.hpp; docs/formats.md). The loader takes a path (the
// file's directory resolves the airframe, gain set and CSV paths inside), so the bytes are written
// to a scratch directory that links to the shipped problems/ sub-directories. load_problem reads
// every section, the tuning and comparison sections included.
#include "fuzz_support.hpp"
#include "quadtune/io/problem_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadtune;
  const std::string path = fuzz::write_input(data, size, "problem.json");
  fuzz::accepts([&] { load_problem(path); });
  return 0;
}
