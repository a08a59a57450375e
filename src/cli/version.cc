// quadtune --version: the build and what it was built with (the versions of the headers compiled
// in; NLopt's from the library linked).
#include <CLI/Version.hpp>
#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <string>

#include "cli/commands.hpp"
#include "quadtune/plant/cvode_integrator.hpp"
#include "quadtune/tune/nlopt_names.hpp"

namespace quadtune::cli {

std::string version_text() {
  const auto dotted = [](int a, int b, int c) {
    return std::to_string(a) + "." + std::to_string(b) + "." + std::to_string(c);
  };
  return "quadtune " QUADTUNE_VERSION " (commit " QUADTUNE_GIT_COMMIT ", " QUADTUNE_BUILD_TYPE " build)\n"
         "Eigen " + dotted(EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION) + ", " +
         optimizer_versions() + ", SUNDIALS " + sundials_version() + ", nlohmann-json " +
         dotted(NLOHMANN_JSON_VERSION_MAJOR, NLOHMANN_JSON_VERSION_MINOR, NLOHMANN_JSON_VERSION_PATCH) +
         ", CLI11 " CLI11_VERSION;
}

}  // namespace quadtune::cli
