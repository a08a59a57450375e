// The checkout the tests read shipped files from, compiled into this one translation unit only: the
// path is absolute, so every other test source stays the same bytes (and the same ccache entry) in any
// clone (scripts/build-env.sh).
namespace quadtune::test {
const char* source_dir();  // declared in test_support.hpp
const char* source_dir() { return QUADTUNE_SOURCE_DIR; }
}  // namespace quadtune::test
