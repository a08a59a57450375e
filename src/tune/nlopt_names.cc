#include "quadtune/tune/nlopt_names.hpp"

#include <nlopt.h>

namespace quadtune {

int nlopt_algorithm_code(const std::string& name) {
  for (int code = 0; code < NLOPT_NUM_ALGORITHMS; ++code)
    if (name == nlopt_algorithm_to_string(static_cast<nlopt_algorithm>(code))) return code;
  return -1;
}

}  // namespace quadtune
