#include "quadtune/tune/nlopt_names.hpp"

#include <ceres/version.h>
#include <nlopt.h>

namespace quadtune {

int nlopt_algorithm_code(const std::string& name) {
  for (int code = 0; code < NLOPT_NUM_ALGORITHMS; ++code)
    if (name == nlopt_algorithm_to_string(static_cast<nlopt_algorithm>(code))) return code;
  return -1;
}

std::string optimizer_versions() {
  int major = 0, minor = 0, bugfix = 0;
  nlopt_version(&major, &minor, &bugfix);
  return "Ceres " CERES_VERSION_STRING ", NLopt " + std::to_string(major) + "." + std::to_string(minor) + "." +
         std::to_string(bugfix);
}

}  // namespace quadtune
