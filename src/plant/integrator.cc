#include "quadtune/plant/integrator.hpp"

#include <stdexcept>

#include "quadtune/plant/cvode_integrator.hpp"
#include "quadtune/plant/rk4.hpp"

namespace quadtune {

Rk4Integrator::Rk4Integrator(const PlantModel& model, int substeps) : model_(model), substeps_(substeps) {
  if (substeps < 1) throw std::invalid_argument("RK4 needs at least one substep per control period");
}

void Rk4Integrator::advance(PlantState<double>& x, const PlantInput<double>& u, double /*t0*/, double dt) {
  rk4_advance(model_, x, u, dt, substeps_);
  stats_.steps += substeps_;
  stats_.rhs_evaluations += 4L * substeps_;
}

std::unique_ptr<PlantIntegrator> make_integrator(const PlantModel& model, const IntegratorOptions& options) {
  if (options.method == IntegratorMethod::rk4) return std::make_unique<Rk4Integrator>(model, options.rk4_substeps);
  return std::make_unique<CvodeIntegrator>(model, options);
}

RuleCheck IntegratorOptions::validate() const {
  if (auto v = check_integer("rk4_substeps", rk4_substeps, kRk4Substeps)) return v;
  if (auto v = check_number("cvode_rtol", cvode_rtol, kCvodeRtol)) return v;
  return check_number("cvode_atol", cvode_atol, kCvodeAtol);
}

const char* to_string(IntegratorMethod method) { return method == IntegratorMethod::rk4 ? "rk4" : "cvode"; }

}  // namespace quadtune
