#pragma once
// One interface over the two integrators the simulator offers (double precision):
//   rk4   fixed-step classic Runge-Kutta with `rk4_substeps` steps per control period (sim/rk4.hpp);
//   cvode SUNDIALS CVODE, adaptive, re-initialised at every control tick because the held input
//         jumps there (sim/cvode_integrator.hpp).
#include <memory>
#include <stdexcept>
#include <string>

#include "quadtune/core/rules.hpp"
#include "quadtune/plant/quadrotor_dynamics.hpp"

namespace quadtune {

enum class IntegratorMethod { rk4, cvode };
enum class CvodeMultistep { adams, bdf };

struct IntegratorOptions {
  IntegratorMethod method = IntegratorMethod::rk4;
  int rk4_substeps = 1;
  double cvode_rtol = 1e-8;
  double cvode_atol = 1e-10;
  CvodeMultistep cvode_multistep = CvodeMultistep::adams;  // Adams + fixed point: the plant is not stiff
  long cvode_max_steps_per_tick = 100000;

  // The rules of validate(), which the problem file's format states too (io/problem_file.cc).
  static constexpr IntegerRange kRk4Substeps{1, 1000};
  static inline const Range kCvodeRtol = Range::closed(1e-14, 1e-2);
  static inline const Range kCvodeAtol = Range::closed(1e-16, 1.0);
  RuleCheck validate() const;
};

// Counters a benchmark or a report can show.
struct IntegratorStats {
  long steps = 0;
  long rhs_evaluations = 0;
};

// The integrator could not advance the plant across a control period (CVODE's error test or
// nonlinear iteration failing, typically on a state that is running away): the flight ends there
// with this reason (sim/closed_loop.hpp), the run goes on.
struct IntegratorFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class PlantIntegrator {
 public:
  virtual ~PlantIntegrator() = default;
  // Advances x from t0 across one control period dt with the input u held.
  virtual void advance(PlantState<double>& x, const PlantInput<double>& u, double t0, double dt) = 0;
  virtual IntegratorStats stats() const = 0;
  // The motor efficiencies eta_i of the model integrated from now on (a scenario's actuator faults,
  // set per control tick: sim/closed_loop.hpp).
  virtual void set_motor_efficiency(const Eigen::Vector4d& eta) = 0;
};

class Rk4Integrator final : public PlantIntegrator {
 public:
  Rk4Integrator(const PlantModel& model, int substeps);
  void advance(PlantState<double>& x, const PlantInput<double>& u, double t0, double dt) override;
  IntegratorStats stats() const override { return stats_; }
  void set_motor_efficiency(const Eigen::Vector4d& eta) override { model_.motor_efficiency = eta; }

 private:
  PlantModel model_;
  int substeps_;
  IntegratorStats stats_;
};

std::unique_ptr<PlantIntegrator> make_integrator(const PlantModel& model, const IntegratorOptions& options);

const char* to_string(IntegratorMethod method);

}  // namespace quadtune
