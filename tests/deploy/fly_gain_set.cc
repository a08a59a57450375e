// Loads a gain set with the installed runtime and runs the controller at hover, in double and
// float: the deployment contract (runtime library, headers, package config) in one program.
#include <cmath>
#include <cstdio>

#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/runtime/controller.hpp"

template <typename T>
bool hovers(const quadtune::GainSet& set) {
  quadtune::QuadrotorController<T> controller(set);
  quadtune::Measurement<T> y;
  quadtune::ReferenceSample<T> r;
  y.position_W_m(2) = T(1.0);
  if (set.mode == quadtune::FlightMode::attitude) r.value(0) = T(1.0);
  else r.value(2) = T(1.0);
  const double hover = set.nominal.hover_rotor_speed_radps();
  for (int k = 0; k < 100; ++k) {
    const auto& cmd = controller.step(y, r);
    for (int i = 0; i < 4; ++i)
      if (!(std::abs(static_cast<double>(cmd(i)) - hover) < 1e-3 * hover)) return false;
  }
  return true;
}

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const quadtune::GainSet set = quadtune::load_gain_set(argv[1]);
  const bool ok = hovers<double>(set) && hovers<float>(set);
  std::printf("%s: %s controller at hover in double and float: %s\n", argv[1], quadtune::to_string(set.type),
              ok ? "ok" : "WRONG");
  return ok ? 0 : 1;
}
