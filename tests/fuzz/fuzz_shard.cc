// libFuzzer: validation shards (io/validation_files.hpp; docs/formats.md §7), what `quadtune merge`
// and the MPI ranks read. A shard read whole is merged alone when it is the only one of its set.
#include "fuzz_support.hpp"
#include "quadtune/io/validation_files.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadtune;
  const std::string path = fuzz::write_input(data, size, "shard.json");
  fuzz::accepts([&] {
    const Shard shard = load_shard(path);
    FUZZ_REQUIRE(shard.shard >= 1 && shard.shard <= shard.shards);
    if (shard.shards == 1) merge_shards({shard});
  });
  return 0;
}
