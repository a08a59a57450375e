#pragma once
// Classic fourth-order Runge-Kutta across one control period with the input held (zero-order hold).
// Templated so ceres::Jet derivatives pass through it. (Our own step rather than ARKODE's ERK tables:
// docs/plant.md §4: SUNDIALS 6.4.1 treats the classic table as FSAL and loses an order.)
#include "quadtune/plant/quadrotor_dynamics.hpp"

namespace quadtune {

// A stage's slope, x_dot = f(x, u). The tuner's reverse mode records it in fewer nodes, its partial
// derivatives taken by hand (tune/reverse_mode.hpp); called unqualified, so that overload is found.
template <typename T>
PlantState<T> rk4_slope(const PlantModel& model, const PlantState<T>& x, const PlantInput<T>& u) {
  return plant_derivative<T>(model, x, u);
}

// x + h k, a stage's state. The tuner's reverse mode records each entry in one node instead of two
// (tune/reverse_mode.hpp); called unqualified, so that overload is found.
template <typename T>
PlantState<T> rk4_stage(const PlantState<T>& x, const PlantState<T>& k, double h) {
  return x + k * Passive<T>(h);
}

// x <- x + (k1 + 2 (k2 + k3) + k4) h / 6. The tuner's reverse mode records each entry in one node
// instead of six (tune/reverse_mode.hpp); called unqualified, so that overload is found.
template <typename T>
void rk4_combine(PlantState<T>& x, const PlantState<T>& k1, const PlantState<T>& k2, const PlantState<T>& k3,
                 const PlantState<T>& k4, double h) {
  using P = Passive<T>;
  x += (k1 + (k2 + k3) * P(2.0) + k4) * P(h / 6.0);
}

template <typename T>
void rk4_step(const PlantModel& model, PlantState<T>& x, const PlantInput<T>& u, double h) {
  const PlantState<T> k1 = rk4_slope(model, x, u);
  const PlantState<T> k2 = rk4_slope(model, rk4_stage(x, k1, 0.5 * h), u);
  const PlantState<T> k3 = rk4_slope(model, rk4_stage(x, k2, 0.5 * h), u);
  const PlantState<T> k4 = rk4_slope(model, rk4_stage(x, k3, h), u);
  rk4_combine(x, k1, k2, k3, k4, h);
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
