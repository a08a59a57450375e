#include "quadtune/sim/problem.hpp"

#include <cstdio>

namespace quadtune {

std::optional<std::string> vehicle_mismatch(const Problem& problem, const GainSet& gains, const std::string& gains_file) {
  if (gains.nominal.name == problem.airframe.name) return std::nullopt;
  return gains_file + ": the gain set was made for the airframe \"" + gains.nominal.name + "\", the problem " +
         problem.file + " flies \"" + problem.airframe.name + "\"";
}

std::vector<std::string> switching_gain_shortfalls(const Problem& problem, const GainSet& gains,
                                                   const std::string& gains_file) {
  std::vector<std::string> out;
  int gain_index;
  const char* gain_name;
  if (gains.type == ControllerType::smc) {
    gain_index = smc_gain::K;
    gain_name = "K";
  } else if (gains.type == ControllerType::nntsmc) {
    gain_index = nntsmc_gain::L_max;
    gain_name = "L_max";
  } else {
    return out;
  }
  if (problem.mode != FlightMode::attitude) return out;
  Eigen::Vector4d delta = Eigen::Vector4d::Zero();
  for (const DisturbanceSpec& d : problem.scenario.disturbances)
    if (const auto* b = std::get_if<BoundedChannelDisturbanceSpec>(&d)) delta += b->bound;
  const Airframe& a = problem.airframe;
  const Eigen::Vector4d c_nom(a.mass_kg, a.inertia_kgm2(0), a.inertia_kgm2(1), a.inertia_kgm2(2));
  const Eigen::Vector4d error(problem.scenario.mass_error, problem.scenario.inertia_error,
                              problem.scenario.inertia_error, problem.scenario.inertia_error);
  Eigen::Vector4d worst_mismatch = Eigen::Vector4d::Zero();  // max |x_d_ddot - f_nom|
  const long ticks = problem.timing.ticks();
  for (long k = 0; k <= ticks; ++k) {
    const ReferenceSample<double> r = problem.reference->at(static_cast<double>(k) * problem.timing.period_s());
    worst_mismatch(0) = std::max(worst_mismatch(0), std::abs(r.accel(0) + a.gravity_mps2));
    for (int i = 1; i < 4; ++i) worst_mismatch(i) = std::max(worst_mismatch(i), std::abs(r.accel(i)));
  }
  for (int i = 0; i < 4; ++i) {
    const double bound = c_nom(i) * (1.0 + error(i)) * delta(i) + c_nom(i) * error(i) * worst_mismatch(i);
    const double gain = gains.gains.channel[static_cast<std::size_t>(i)](gain_index);
    if (gain > bound) continue;
    char text[160];
    std::snprintf(text, sizeof text, "%.6g is not above %.6g = %.6g (1 + %.6g) %.6g + %.6g %.6g %.6g", gain, bound,
                  c_nom(i), error(i), delta(i), c_nom(i), error(i), worst_mismatch(i));
    out.push_back(gains_file + ": /channels/" + inner_channel_names()[static_cast<std::size_t>(i)] + "/" + gain_name +
                  ": the switching gain " + text +
                  " = c_nom (1 + e) delta + c_nom e max|x_d_ddot - f_nom|, the worst-case mismatch of the problem " +
                  problem.file + " (docs/controller.md §8.2): the sliding surface may not be reached");
  }
  return out;
}

}  // namespace quadtune
