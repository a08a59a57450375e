#pragma once
// SHA-256 (FIPS 180-4) of bytes or of a file, as lowercase hex: the provenance of results.
#include <string>

namespace quadtune {

std::string sha256_hex(const std::string& bytes);
std::string read_file_bytes(const std::string& path);  // InputError if it cannot be read

}  // namespace quadtune
