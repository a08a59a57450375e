#pragma once
// Classic fourth-order Runge-Kutta across one control period with the input held (zero-order hold).
// Templated so ceres::Jet derivatives pass through it. (Our own step rather than ARKODE's ERK tables:
// docs/plant.md §4: SUNDIALS 6.4.1 treats the classic table as FSAL and loses an order.)
#include "quadtune/plant/quadrotor_dynamics.hpp"

namespace quadtune {

template <typename T>
void rk4_step(const PlantModel& model, PlantState<T>& x, const PlantInput<T>& u, double h) {
  using P = Passive<T>;
  const PlantState<T> k1 = plant_derivative<T>(model, x, u);
  const PlantState<T> k2 = plant_derivative<T>(model, PlantState<T>(x + k1 * P(0.5 * h)), u);
  const PlantState<T> k3 = plant_derivative<T>(model, PlantState<T>(x + k2 * P(0.5 * h)), u);
  const PlantState<T> k4 = plant_derivative<T>(model, PlantState<T>(x + k3 * P(h)), u);
  x += (k1 + (k2 + k3) * P(2.0) + k4) * P(h / 6.0);
  renormalize_attitude(x);
}

// Advances x by one control period dt in `substeps` equal RK4 steps.
template <typename T>
void rk4_advance(const PlantModel& model, PlantState<T>& x, const PlantInput<T>& u, double dt, int substeps) {
  apply_held_command(model, x, u);
  const double h = dt / substeps;
  for (int s = 0; s < substeps; ++s) rk4_step(model, x, u, h);
}

}  // namespace quadtune
