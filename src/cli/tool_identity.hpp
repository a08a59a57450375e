#pragma once
// The program's name, version and source commit, as every command records them (the tuned gain
// set's provenance, validation records, comparisons, exports). CMake defines QUADTUNE_VERSION and
// QUADTUNE_GIT_COMMIT for the quadtune target.
#include <string>

#include "quadtune/tune/tuning_record.hpp"

#ifndef QUADTUNE_GIT_COMMIT
#define QUADTUNE_GIT_COMMIT "unknown"
#endif

namespace quadtune::cli {

// {"quadtune 0.1.0", "<commit>"}, for tuned_gain_set.
inline ToolIdentity tool_identity() { return {"quadtune " QUADTUNE_VERSION, QUADTUNE_GIT_COMMIT}; }

// "quadtune 0.1.0 (<commit>)".
inline std::string tool_description() { return "quadtune " QUADTUNE_VERSION " (" QUADTUNE_GIT_COMMIT ")"; }

}  // namespace quadtune::cli
