#pragma once
// The files a run reads as input, remembered as read_input_file and require_regular_file
// (core/strict_json.hpp) find them regular: no output replaces one of them, nor a directory that
// holds one (io/output_files.hpp, docs/formats.md §0.1).
#include <string>
#include <vector>

namespace quadtune {

// Every input file this process has read or is about to read, as canonical paths, each once, in
// the order first seen.
std::vector<std::string> input_files_read();

}  // namespace quadtune
