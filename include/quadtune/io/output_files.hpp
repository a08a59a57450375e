#pragma once
// Result files appear whole or not at all: each is written to a temporary beside its target and
// renamed into place, so an interrupted or failed run never leaves a half-written file.
#include <string>

namespace quadtune {

void write_file_atomically(const std::string& path, const std::string& content);
// Creates the directory (and parents) if needed; an error names it.
void ensure_directory(const std::string& path);

}  // namespace quadtune
