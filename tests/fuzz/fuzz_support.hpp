#pragma once
// Shared by the libFuzzer harnesses (docs/testing.md §3.2). A harness hands the fuzzer's bytes to
// one loader, from a string when the loader has a text-taking entry point, else from a scratch
// file. InputError is the loader's documented answer to bad input (core/strict_json.hpp; the rules
// of docs/formats.md): it is a normal outcome. Anything else that leaves the loader (another
// exception, which reaches std::terminate), a crash, a sanitizer report, a leak or a timeout is a
// finding, and so is a broken promise checked by the harness itself (FUZZ_REQUIRE).
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "quadtune/core/strict_json.hpp"

namespace quadtune::fuzz {

// A per-process scratch directory holding links to the shipped problems/ sub-directories, so a
// problem file written there resolves "airframes/paper.json" and the rest as the shipped one does.
// Removed at exit.
inline const std::string& scratch_dir() {
  static const std::string dir = [] {
    std::string tmpl = (std::filesystem::temp_directory_path() / "quadtune-fuzz-XXXXXX").string();
    if (!mkdtemp(tmpl.data())) {
      std::perror("mkdtemp");
      std::abort();
    }
    const std::filesystem::path problems = std::filesystem::path(QUADTUNE_SOURCE_DIR) / "problems";
    for (const char* sub : {"airframes", "gainsets", "disturbances", "replays", "requirements"})
      std::filesystem::create_directory_symlink(problems / sub, std::filesystem::path(tmpl) / sub);
    return tmpl;
  }();
  static const struct Cleanup {
    ~Cleanup() {
      std::error_code ignored;
      std::filesystem::remove_all(dir, ignored);  // removes the links, not what they point to
    }
  } cleanup;
  return dir;
}

// Writes the input to `name` in the scratch directory and returns its path.
inline std::string write_input(const std::uint8_t* data, std::size_t size, const char* name) {
  const std::string path = scratch_dir() + "/" + name;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f || (size && std::fwrite(data, 1, size, f) != size) || std::fclose(f) != 0) {
    std::perror(path.c_str());
    std::abort();
  }
  return path;
}

inline std::string as_text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// Runs `load`; an InputError is a rejection (false), a return is an acceptance (true).
template <typename F>
bool accepts(F&& load) {
  try {
    load();
    return true;
  } catch (const InputError&) {
    return false;
  }
}

// A promise of the loader that an accepted input must keep: its failure is a finding.
#define FUZZ_REQUIRE(condition)                                                              \
  do {                                                                                       \
    if (!(condition)) {                                                                      \
      std::fprintf(stderr, "%s:%d: FUZZ_REQUIRE failed: %s\n", __FILE__, __LINE__, #condition); \
      std::abort();                                                                          \
    }                                                                                        \
  } while (0)

}  // namespace quadtune::fuzz
