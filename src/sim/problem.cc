#include "quadtune/sim/problem.hpp"

namespace quadtune {

std::optional<std::string> vehicle_mismatch(const Problem& problem, const GainSet& gains, const std::string& gains_file) {
  if (gains.nominal.name == problem.airframe.name) return std::nullopt;
  return gains_file + ": the gain set was made for the airframe \"" + gains.nominal.name + "\", the problem " +
         problem.file + " flies \"" + problem.airframe.name + "\"";
}

}  // namespace quadtune
