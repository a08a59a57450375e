// The runtime controller as deployed (controller.hpp): it allocates nothing after construction,
// every controller type flies the nominal plant, the estimator's projection keeps c_hat >= c_min,
// the float runtime flies like the double one, Jet derivatives through a closed-loop flight match
// finite differences, a non-finite input holds the last command, and the mixer inverts the
// allocation and clips honestly.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <new>

#include "test_flights.hpp"

// ---- allocation counting ---------------------------------------------------------------------------
// Every operator new of this binary is replaced (and malloc too, for Eigen's heap path, which calls
// std::malloc directly); while g_counting is set each call is counted.
//
// AddressSanitizer replaces malloc and operator new itself: a second replacement forwarding to glibc
// mixes two heaps and crashes (already when gtest lists the tests). Under ASan the replacement is
// left out and the sanitizer's own allocator counts instead: a hook installed with
// __sanitizer_install_malloc_and_free_hooks sees every malloc, calloc, realloc, aligned_alloc and
// operator new, so the test checks the same promise (one count for both, which ASan cannot tell apart).
#if defined(__SANITIZE_ADDRESS__)
#define QUADTUNE_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define QUADTUNE_ASAN 1
#endif
#endif
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_new_calls{0};
std::atomic<long> g_malloc_calls{0};

#ifdef QUADTUNE_ASAN
}  // namespace
// The sanitizer allocator's hook interface (sanitizer/allocator_interface.h: clang ships the header,
// GCC's libasan only the symbol).
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                         void (*free_hook)(const volatile void*));
namespace {
// Every allocation is counted in g_new_calls (g_malloc_calls stays 0).
void count_sanitizer_allocation(const volatile void*, std::size_t) {
  if (g_counting.load(std::memory_order_relaxed)) g_new_calls.fetch_add(1, std::memory_order_relaxed);
}
void ignore_sanitizer_free(const volatile void*) {}
// Installed before main (the hooks must be in place before the tests start any thread).
const bool g_hooks_installed =
    __sanitizer_install_malloc_and_free_hooks(&count_sanitizer_allocation, &ignore_sanitizer_free) != 0;
}  // namespace
#else
void* counted_new(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_new_calls.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* counted_new_aligned(std::size_t size, std::align_val_t align) {
  if (g_counting.load(std::memory_order_relaxed)) g_new_calls.fetch_add(1, std::memory_order_relaxed);
  const std::size_t a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t size) { return counted_new(size); }
void* operator new[](std::size_t size) { return counted_new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return counted_new(size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return counted_new(size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t size, std::align_val_t align) { return counted_new_aligned(size, align); }
void* operator new[](std::size_t size, std::align_val_t align) { return counted_new_aligned(size, align); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

// glibc lets a program replace malloc (forwarding to its own __libc_* entry points keeps one heap).
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);
void* malloc(std::size_t size) noexcept {
  if (g_counting.load(std::memory_order_relaxed)) g_malloc_calls.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  if (g_counting.load(std::memory_order_relaxed)) g_malloc_calls.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  if (g_counting.load(std::memory_order_relaxed)) g_malloc_calls.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, size);
}
void free(void* p) noexcept { __libc_free(p); }
}
#endif  // QUADTUNE_ASAN

namespace quadtune {
namespace {

using test::fly;
using test::shipped_airframe;

// The channel-law controllers (se3, one law for the whole vehicle in position mode only, is flown
// by the tests that loop over kModes, and by its own tests in test_se3_law.cc and test_closed_loop.cc).
constexpr ControllerType kTypes[] = {ControllerType::nntsmc, ControllerType::smc, ControllerType::annc,
                                     ControllerType::pid};
constexpr ControllerType kAllTypes[] = {ControllerType::nntsmc, ControllerType::smc, ControllerType::annc,
                                        ControllerType::pid, ControllerType::se3};
constexpr FlightMode kModes[] = {FlightMode::attitude, FlightMode::position};

template <typename To, typename From>
Measurement<To> cast_measurement(const Measurement<From>& y) {
  Measurement<To> out;
  out.position_W_m = y.position_W_m.template cast<To>();
  out.velocity_W_mps = y.velocity_W_mps.template cast<To>();
  out.euler_rad = y.euler_rad.template cast<To>();
  out.euler_rate_radps = y.euler_rate_radps.template cast<To>();
  return out;
}

// ---- 1. no allocation after construction --------------------------------------------------------

template <typename T>
void expect_no_allocation(const GainSet& set) {
  QuadrotorController<T> controller(set);  // construction may allocate
  Measurement<T> y;
  ReferenceSample<T> r;
  T checksum = T(0.0);
  g_new_calls = 0;
  g_malloc_calls = 0;
  g_counting = true;
  controller.reset();
  for (int k = 0; k < 1000; ++k) {
    const double t = 1e-3 * k;
    y.position_W_m << T(0.3 * std::sin(t)), T(-0.2 * std::cos(2.0 * t)), T(1.0 + 0.1 * std::sin(3.0 * t));
    y.velocity_W_mps << T(0.3 * std::cos(t)), T(0.4 * std::sin(2.0 * t)), T(0.3 * std::cos(3.0 * t));
    y.euler_rad << T(0.05 * std::sin(5.0 * t)), T(-0.04 * std::sin(4.0 * t)), T(0.1 * std::cos(t));
    y.euler_rate_radps << T(0.25 * std::cos(5.0 * t)), T(-0.16 * std::cos(4.0 * t)), T(-0.1 * std::sin(t));
    r.value << T(0.5 * std::sin(t)), T(0.1 * t), T(1.0 + 0.2 * t), T(0.3);
    r.rate << T(0.5 * std::cos(t)), T(0.1), T(0.2), T(0.0);
    r.accel << T(-0.5 * std::sin(t)), T(0.0), T(0.0), T(0.0);
    if (k == 500) y.position_W_m(2) = T(std::numeric_limits<double>::quiet_NaN());  // the fault path too
    checksum += controller.step(y, r).sum() + controller.telemetry().channel[0].u;
  }
  g_counting = false;
  EXPECT_EQ(g_new_calls.load(), 0) << to_string(set.type) << " " << to_string(set.mode);
  EXPECT_EQ(g_malloc_calls.load(), 0) << to_string(set.type) << " " << to_string(set.mode);
  EXPECT_TRUE(std::isfinite(static_cast<double>(checksum)));
}

TEST(ControllerRuntime, CountingAllocatorSeesAllocations) {
  // The counters work: a vector's growth is seen, by operator new and by malloc (under ASan, by the
  // sanitizer allocator's hook, which sees both).
#ifdef QUADTUNE_ASAN
  ASSERT_TRUE(g_hooks_installed);
#endif
  g_new_calls = 0;
  g_malloc_calls = 0;
  g_counting = true;
  auto* v = new std::vector<double>(100, 1.0);
  g_counting = false;
  delete v;
  EXPECT_GE(g_new_calls.load(), 2);
#ifndef QUADTUNE_ASAN
  EXPECT_GE(g_malloc_calls.load(), 2);
#endif
}

TEST(ControllerRuntime, StepAllocatesNothingAfterConstruction) {
  for (const char* airframe : {"x500", "paper"}) {
    const Airframe a = shipped_airframe(airframe);
    for (ControllerType type : kAllTypes)
      for (FlightMode mode : kModes) {
        if (!flies_in_mode(type, mode)) continue;
        GainSet set = starting_gain_set(a, type, mode, 1000.0);
        expect_no_allocation<double>(set);
        expect_no_allocation<float>(set);
        set.structure.surface = SurfaceForm::tsm;  // the other surface, switching and adaptation too
        set.structure.switching = SwitchingFunction::tanh;
        set.structure.adaptation = SwitchingAdaptation::paper;
        set.structure.power_smoothing = 1e-3;
        expect_no_allocation<double>(set);
        expect_no_allocation<float>(set);
      }
  }
}

// ---- 2. every controller type flies the nominal plant -------------------------------------------

struct HoverNumbers {
  double max_z_error_after_5s = 0.0, max_z_error = 0.0, max_angle = 0.0;
};

double max_abs_angle(const PlantState<double>& x) {
  return euler_zyx<double>(rotation_WB<double>(quaternion_WB(x))).cwiseAbs().maxCoeff();
}

TEST(ControllerRuntime, EveryControllerHoversAndTracksAnAltitudeStepOnTheNominalPlant) {
  const ChannelReference hover({HoldSignal{0.0}, HoldSignal{0.0}, HoldSignal{0.0}, HoldSignal{0.0}});
  const ChannelReference step({StepSignal{0.0, 1.0, 1.0, 1.0}, HoldSignal{0.0}, HoldSignal{0.0}, HoldSignal{0.0}});
  const Scenario nominal = Scenario::nominal();
  for (const char* airframe : {"x500", "paper"}) {
    const Airframe a = shipped_airframe(airframe);
    for (ControllerType type : kTypes) {
      const GainSet set = starting_gain_set(a, type, FlightMode::attitude, 1000.0);
      SCOPED_TRACE(std::string(airframe) + " " + to_string(type));

      const auto h = fly(a, set, hover, nominal, 8.0);
      ASSERT_FALSE(h.record.outcome.crashed) << h.record.outcome.crash_reason;
      double z_err_late = 0.0, z_err = 0.0, angle = 0.0;
      for (std::size_t k = 0; k < h.record.size(); ++k) {
        const double e = std::abs(h.record.state[k](2));
        z_err = std::max(z_err, e);
        if (h.record.time_s[k] >= 5.0) z_err_late = std::max(z_err_late, e);
        angle = std::max(angle, max_abs_angle(h.record.state[k]));
      }
      std::printf("hover %-6s %-6s: max |z error| after 5 s %.3e m (whole flight %.3e), max |angle| %.3e rad\n",
                  airframe, to_string(type), z_err_late, z_err, angle);
      EXPECT_LT(z_err_late, 0.01);
      EXPECT_LT(angle, 1e-3);

      const auto s = fly(a, set, step, nominal, 10.0);
      ASSERT_FALSE(s.record.outcome.crashed) << s.record.outcome.crash_reason;
      double late_error = 0.0, z_max = -1e9, step_angle = 0.0;
      for (std::size_t k = 0; k < s.record.size(); ++k) {
        const double z = s.record.state[k](2);
        z_max = std::max(z_max, z);
        if (s.record.time_s[k] >= 6.0) late_error = std::max(late_error, std::abs(z - s.record.reference[k](0)));
        step_angle = std::max(step_angle, max_abs_angle(s.record.state[k]));
      }
      const double overshoot_percent = 100.0 * std::max(0.0, z_max - 1.0);
      std::printf("step  %-6s %-6s: max |z error| after 6 s %.3e m, overshoot %.2f %%, max |angle| %.3e rad\n",
                  airframe, to_string(type), late_error, overshoot_percent, step_angle);
      EXPECT_LT(late_error, 0.02);
      EXPECT_LT(overshoot_percent, 20.0);
    }
  }
}

TEST(ControllerRuntime, EveryControllerRecoversHoverFromAPerturbedStart) {
  // test::fly starts exactly at the hover equilibrium, where holding it is trivial; here the
  // vehicle starts 20 cm low, tilted and rotating, and must settle into the same hover bounds.
  const ChannelReference hover({HoldSignal{0.0}, HoldSignal{0.0}, HoldSignal{0.0}, HoldSignal{0.0}});
  const Scenario nominal = Scenario::nominal();
  for (const char* airframe : {"x500", "paper"}) {
    const Airframe a = shipped_airframe(airframe);
    const PlantModel plant = PlantModel::from_airframe(a);
    for (ControllerType type : kTypes) {
      const GainSet set = starting_gain_set(a, type, FlightMode::attitude, 1000.0);
      SCOPED_TRACE(std::string(airframe) + " " + to_string(type));
      ClosedLoopSetup setup{&plant, &nominal, &hover, FlightMode::attitude, FlightTiming{1000.0, 8.0}, {}};
      PlantState<double> x0 = initial_state(setup);
      x0(2) = -0.2;
      x0(5) = 0.1;
      quaternion_WB(x0) = quaternion_from_euler_zyx(0.05, -0.04, 0.1);
      rates_B(x0) = Eigen::Vector3d(0.2, -0.1, 0.05);
      QuadrotorController<double> controller(set);
      double z_err = 0.0, angle = 0.0, angle_start = 0.0;
      const FlightOutcome outcome = fly_closed_loop<double>(
          setup, controller, x0,
          [&](PlantState<double>& x, const PlantInput<double>& u, double, double dt) { rk4_advance(plant, x, u, dt, 1); },
          [&](const Tick<double>& tick) {
            const double tilt = max_abs_angle(tick.state);
            if (tick.k == 0) angle_start = tilt;
            if (tick.t < 5.0) return;
            z_err = std::max(z_err, std::abs(tick.state(2)));
            angle = std::max(angle, tilt);
          });
      ASSERT_FALSE(outcome.crashed) << outcome.crash_reason;
      std::printf("perturbed hover %-6s %-6s: after 5 s max |z error| %.3e m, max |angle| %.3e rad (start %.3f rad)\n",
                  airframe, to_string(type), z_err, angle, angle_start);
      EXPECT_LT(z_err, 0.01);
      EXPECT_LT(angle, 1e-3);
    }
  }
}

// ---- 3. the projection keeps c_hat >= c_min ------------------------------------------------------

TEST(ControllerRuntime, ProjectionKeepsCHatAboveCMinUnderAHeavyDisturbance) {
  const Airframe paper = shipped_airframe("paper");
  GainSet set = starting_gain_set(paper, ControllerType::nntsmc, FlightMode::attitude, 1000.0);
  const Eigen::Vector4d c = set.nominal.nominal_c();
  for (int i = 0; i < 4; ++i) {
    auto& k = set.gains.channel[static_cast<std::size_t>(i)];
    k(nntsmc_gain::c_min) = 0.95 * c(i);  // just below the nominal value
    k(nntsmc_gain::Gamma) = 500.0;        // fast learning (Gamma dt = 0.5)
    k(nntsmc_gain::sigma) = 0.0;          // nothing pulls c_hat back to the nominal value
  }
  // The true vehicle is 40 % lighter than the controller believes (its true c* is 0.6 c_nom, far
  // below c_min), a persistently exciting reference, and a disturbance of 6 times the paper's delta.
  const PlantModel nominal = PlantModel::from_airframe(paper);
  PlantModel plant = nominal;
  plant.mass_kg *= 0.6;
  plant.inertia_kgm2 *= 0.6;
  ScenarioSpec spec;
  spec.name = "heavy";
  spec.seed = 7;
  BoundedChannelDisturbanceSpec d;
  d.bound = Eigen::Vector4d::Constant(3.0);
  spec.disturbances.push_back(d);
  const Scenario scenario = Scenario::realise(spec);
  const SinesSignal z_ref{0.0, {{0.5, 0.7, 0.0}, {0.3, 1.9, 1.0}, {0.2, 3.1, 2.0}}};
  const SinesSignal angle_ref{0.0, {{0.1, 1.1, 0.0}, {0.05, 2.3, 0.5}}};
  const ChannelReference reference({z_ref, angle_ref, angle_ref, angle_ref});
  ClosedLoopSetup setup{&plant, &scenario, &reference, FlightMode::attitude, FlightTiming{1000.0, 30.0}, {}};
  QuadrotorController<double> controller(set);
  Eigen::Vector4d c_hat_min = Eigen::Vector4d::Constant(1e9);
  long violations = 0;
  Eigen::Vector4i ticks_at_floor = Eigen::Vector4i::Zero();
  const FlightOutcome outcome = fly_closed_loop<double>(
      setup, controller, initial_state(setup),
      [&](PlantState<double>& x, const PlantInput<double>& u, double, double dt) { rk4_advance(plant, x, u, dt, 1); },
      [&](const Tick<double>& tick) {
        for (int i = 0; i < 4; ++i) {
          const double c_hat = tick.telemetry.channel[static_cast<std::size_t>(i)].c_hat;
          const double c_min = set.gains.channel[static_cast<std::size_t>(i)](nntsmc_gain::c_min);
          if (!(c_hat >= c_min)) ++violations;  // NaN counts as a violation
          if (c_hat == c_min) ++ticks_at_floor(i);
          c_hat_min(i) = std::min(c_hat_min(i), c_hat);
        }
      });
  std::printf("heavy disturbance: crashed %d after %ld ticks; min c_hat / c_nom = %.4f %.4f %.4f %.4f (c_min 0.95); "
              "ticks at c_min %d %d %d %d\n",
              outcome.crashed, outcome.ticks, c_hat_min(0) / c(0), c_hat_min(1) / c(1), c_hat_min(2) / c(2),
              c_hat_min(3) / c(3), ticks_at_floor(0), ticks_at_floor(1), ticks_at_floor(2), ticks_at_floor(3));
  EXPECT_FALSE(outcome.crashed) << outcome.crash_reason;
  EXPECT_EQ(violations, 0);
  // The projection was active in every channel: without it c_hat would have gone below c_min.
  for (int i = 0; i < 4; ++i) EXPECT_GT(ticks_at_floor(i), 0) << "channel " << i;
}

// ---- 4. the float runtime flies like the double one ---------------------------------------------

// The plant in double; the controller in scalar C, fed the measurement cast to C, its command cast
// back. Mirrors fly_closed_loop (the double case is checked against it below).
template <typename C>
std::vector<PlantState<double>> fly_mixed(const PlantModel& plant, const Scenario& scenario, const Reference& reference,
                                          const GainSet& set, double duration_s) {
  ClosedLoopSetup setup{&plant, &scenario, &reference, set.mode, FlightTiming{set.control_rate_hz, duration_s}, {}};
  QuadrotorController<C> controller(set);
  PlantState<double> x = initial_state(setup);
  const long n = setup.timing.ticks();
  const double dt = setup.timing.period_s();
  std::vector<PlantState<double>> states;
  PlantInput<double> input;
  for (long k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) * dt;
    const ReferenceSample<double> r = reference.at(t);
    input.rotor_speed_cmd_radps =
        controller.step(cast_measurement<C>(measure<double>(x)), r.template cast<C>()).template cast<double>();
    states.push_back(x);
    if (k == n) break;
    input.force_ext_W_N.setZero();
    input.torque_ext_B_Nm.setZero();
    input.wind_W_mps.setZero();
    scenario.apply(t, plant, input);
    rk4_advance(plant, x, input, dt, 1);
  }
  return states;
}

TEST(ControllerRuntime, FloatRuntimeTracksTheDoubleRuntime) {
  const Airframe paper = shipped_airframe("paper");
  const GainSet set = starting_gain_set(paper, ControllerType::nntsmc, FlightMode::attitude, 1000.0);
  const ChannelReference reference({test::sines(1.0), test::sines(1.0), test::sines(1.0), test::sines(1.0)});
  const Scenario scenario = test::paper_scenario(1);
  const PlantModel plant = scenario.true_plant(PlantModel::from_airframe(paper));

  const auto xd = fly_mixed<double>(plant, scenario, reference, set, 10.0);
  const auto xf = fly_mixed<float>(plant, scenario, reference, set, 10.0);
  // The harness flies exactly as fly_closed_loop does.
  const auto reference_flight = fly(paper, set, reference, scenario, 10.0);
  ASSERT_EQ(reference_flight.record.state.size(), xd.size());
  for (std::size_t k = 0; k < xd.size(); ++k) ASSERT_EQ(reference_flight.record.state[k], xd[k]) << "tick " << k;

  ASSERT_EQ(xf.size(), xd.size());
  double max_position = 0.0, max_z = 0.0, max_angle = 0.0;
  for (std::size_t k = 0; k < xd.size(); ++k) {
    max_position = std::max(max_position, (position_W(xd[k]) - position_W(xf[k])).norm());
    max_z = std::max(max_z, std::abs(xd[k](2) - xf[k](2)));
    const Eigen::Vector3d ed = euler_zyx<double>(rotation_WB<double>(quaternion_WB(xd[k])));
    const Eigen::Vector3d ef = euler_zyx<double>(rotation_WB<double>(quaternion_WB(xf[k])));
    max_angle = std::max(max_angle, (ed - ef).cwiseAbs().maxCoeff());
  }
  std::printf("float vs double runtime over 10 s of sin t: max |p_f - p_d| %.3e m (z %.3e m), max angle diff %.3e rad\n",
              max_position, max_z, max_angle);
  EXPECT_LT(max_position, 1e-3);
  EXPECT_LT(max_angle, 1e-3);
}

// ---- 5. Jet derivatives through a closed-loop flight --------------------------------------------

using Jet2 = ceres::Jet<double, 2>;  // slot 0: beta of z, slot 1: Gamma of z

struct JetFlightSetup {
  Airframe airframe = shipped_airframe("paper");
  GainSet set;
  ChannelReference reference{{StepSignal{0.0, 1.0, 0.2, 1.0}, HoldSignal{0.0}, HoldSignal{0.0}, HoldSignal{0.0}}};
  Scenario scenario = test::paper_scenario(2);
  PlantModel plant = scenario.true_plant(PlantModel::from_airframe(airframe));
  ClosedLoopSetup setup() const {
    return {&plant, &scenario, &reference, FlightMode::attitude, FlightTiming{1000.0, 2.0}, {}};
  }
  JetFlightSetup() {
    set = starting_gain_set(airframe, ControllerType::nntsmc, FlightMode::attitude, 1000.0);
    set.structure.switching = SwitchingFunction::tanh;
    set.structure.power_smoothing = 1e-3;
  }
};

// The final altitude error z - z_d of the 2 s flight, in double, with the z channel's gain `index`
// replaced.
double final_error(const JetFlightSetup& f, int index, double value) {
  GainSet set = f.set;
  set.gains.channel[0](index) = value;
  QuadrotorController<double> controller(set);
  const ClosedLoopSetup setup = f.setup();
  double error = 0.0;
  const FlightOutcome outcome = fly_closed_loop<double>(
      setup, controller, initial_state(setup),
      [&](PlantState<double>& x, const PlantInput<double>& u, double, double dt) { rk4_advance(f.plant, x, u, dt, 1); },
      [&](const Tick<double>& tick) { error = tick.state(2) - tick.reference.value(0); });
  EXPECT_FALSE(outcome.crashed);
  return error;
}

TEST(ControllerRuntime, JetDerivativesOfAClosedLoopFlightMatchCentralDifferences) {
  const JetFlightSetup f;
  ControllerGains<Jet2> gains = f.set.gains.cast<Jet2>();
  gains.channel[0](nntsmc_gain::beta).v[0] = 1.0;
  gains.channel[0](nntsmc_gain::Gamma).v[1] = 1.0;
  QuadrotorController<Jet2> controller(f.set, gains);
  const ClosedLoopSetup setup = f.setup();
  const PlantState<Jet2> x0 = initial_state(setup).cast<Jet2>();
  Jet2 error;
  long non_finite = 0, ticks = 0;
  bool saturated = false;
  const FlightOutcome outcome = fly_closed_loop<Jet2>(
      setup, controller, x0,
      [&](PlantState<Jet2>& x, const PlantInput<Jet2>& u, double, double dt) { rk4_advance(f.plant, x, u, dt, 1); },
      [&](const Tick<Jet2>& tick) {
        ++ticks;
        for (int i = 0; i < kStateSize; ++i)
          if (!tick.state(i).v.allFinite() || !std::isfinite(tick.state(i).a)) ++non_finite;
        for (const auto& c : tick.telemetry.channel)
          for (const Jet2* j : {&c.u, &c.c_hat, &c.L_hat, &c.w_norm, &c.sliding})
            if (!j->v.allFinite()) ++non_finite;
        for (int i = 0; i < 4; ++i)
          if (!tick.telemetry.rotor_speed_cmd_radps(i).v.allFinite()) ++non_finite;
        saturated = saturated || tick.telemetry.saturated_rotors > 0;
        error = tick.state(2) - tick.reference.value(0);
      });
  ASSERT_FALSE(outcome.crashed) << outcome.crash_reason;
  EXPECT_EQ(ticks, 2001);
  EXPECT_EQ(non_finite, 0);
  EXPECT_FALSE(saturated);  // a clipped rotor would carry no derivative

  const double beta = f.set.gains.channel[0](nntsmc_gain::beta);
  const double Gamma = f.set.gains.channel[0](nntsmc_gain::Gamma);
  const double e0 = final_error(f, nntsmc_gain::beta, beta);
  EXPECT_NEAR(error.a, e0, 1e-12);  // the Jet's value part is the double flight
  const double hb = 1e-5 * beta, hg = 1e-5 * Gamma;
  const double fd_beta = (final_error(f, nntsmc_gain::beta, beta + hb) - final_error(f, nntsmc_gain::beta, beta - hb)) / (2 * hb);
  const double fd_Gamma =
      (final_error(f, nntsmc_gain::Gamma, Gamma + hg) - final_error(f, nntsmc_gain::Gamma, Gamma - hg)) / (2 * hg);
  std::printf("final altitude error %.6e m; d/d beta: Jet %.10e, central FD %.10e (rel diff %.2e); "
              "d/d Gamma: Jet %.10e, central FD %.10e (rel diff %.2e)\n",
              error.a, error.v[0], fd_beta, std::abs(error.v[0] - fd_beta) / std::abs(fd_beta), error.v[1], fd_Gamma,
              std::abs(error.v[1] - fd_Gamma) / std::abs(fd_Gamma));
  EXPECT_GT(std::abs(fd_beta), 1e-6);  // the derivative is not trivially zero
  EXPECT_NEAR(error.v[0], fd_beta, 1e-4 * std::abs(fd_beta));
  EXPECT_NEAR(error.v[1], fd_Gamma, 1e-4 * std::abs(fd_Gamma) + 1e-9);
}

// ---- 6. a non-finite input holds the last command ------------------------------------------------

template <typename T>
void expect_fault_holds_the_command() {
  const GainSet set = starting_gain_set(shipped_airframe("x500"), ControllerType::nntsmc, FlightMode::position, 1000.0);
  QuadrotorController<T> faulty(set), clean(set);
  Measurement<T> y;
  ReferenceSample<T> r;
  auto measurement_at = [&](int k) {
    y.position_W_m << T(0.01 * k), T(-0.02 * k), T(0.03 * k);
    y.velocity_W_mps << T(0.1), T(-0.2), T(0.3);
    y.euler_rad << T(0.001 * k), T(-0.002 * k), T(0.0005 * k);
    y.euler_rate_radps << T(0.01), T(-0.02), T(0.005);
    return y;
  };
  r.value << T(1.0), T(-1.0), T(2.0), T(0.2);
  for (int k = 0; k < 5; ++k) {
    faulty.step(measurement_at(k), r);
    clean.step(measurement_at(k), r);
  }
  const Eigen::Matrix<T, 4, 1> last = faulty.step(measurement_at(5), r);
  clean.step(measurement_at(5), r);
  EXPECT_FALSE(faulty.telemetry().input_fault);

  const T nan = std::numeric_limits<T>::quiet_NaN(), inf = std::numeric_limits<T>::infinity();
  for (int field = 0; field < 7; ++field) {
    Measurement<T> bad = measurement_at(6);
    ReferenceSample<T> bad_r = r;
    switch (field) {
      case 0: bad.position_W_m(2) = nan; break;
      case 1: bad.velocity_W_mps(0) = inf; break;
      case 2: bad.euler_rad(1) = -inf; break;
      case 3: bad.euler_rate_radps(2) = nan; break;
      case 4: bad_r.value(0) = nan; break;
      case 5: bad_r.rate(3) = inf; break;
      case 6: bad_r.accel(1) = nan; break;
    }
    const Eigen::Matrix<T, 4, 1> held = faulty.step(bad, bad_r);
    EXPECT_EQ(held, last) << "field " << field;
    EXPECT_TRUE(held.allFinite());
    EXPECT_TRUE(faulty.telemetry().input_fault) << "field " << field;
  }
  // The next finite input clears the flag, and the skipped ticks left no trace in the state: the
  // controller goes on exactly as one that never saw the fault.
  const Eigen::Matrix<T, 4, 1> after = faulty.step(measurement_at(6), r);
  EXPECT_FALSE(faulty.telemetry().input_fault);
  EXPECT_EQ(after, clean.step(measurement_at(6), r));
  EXPECT_NE(after, last);
}

TEST(ControllerRuntime, NonFiniteInputHoldsTheLastCommandAndIsFlagged) {
  expect_fault_holds_the_command<double>();
  expect_fault_holds_the_command<float>();
}

TEST(ControllerRuntime, FaultBeforeTheFirstTickHoldsHover) {
  const Airframe a = shipped_airframe("x500");
  const GainSet set = starting_gain_set(a, ControllerType::pid, FlightMode::attitude, 1000.0);
  QuadrotorController<double> controller(set);
  Measurement<double> y;
  y.euler_rad(0) = std::numeric_limits<double>::quiet_NaN();
  const Eigen::Vector4d held = controller.step(y, ReferenceSample<double>());
  EXPECT_TRUE(controller.telemetry().input_fault);
  const double hover = std::sqrt(a.mass_kg * a.gravity_mps2 / (4.0 * a.thrust_coefficient));
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(held(i), hover, 1e-9 * hover);
}

// ---- 7. the mixer ---------------------------------------------------------------------------------

TEST(Mixer, PureThrustGivesEqualRotorsAndInvertsTheAllocation) {
  for (const char* airframe : {"x500", "paper", "crazyflie2", "hummingbird"}) {
    const Airframe a = shipped_airframe(airframe);
    const VehicleParameters v = nominal_vehicle(a);
    const Mixer mixer(v, 0.5);
    const Eigen::Matrix4d A = v.rotors.allocation(v.thrust_coefficient, v.torque_coefficient);
    EXPECT_EQ(mixer.allocation(), A);
    const double hover = a.mass_kg * a.gravity_mps2;
    for (double thrust : {0.5 * hover, hover, 1.2 * hover}) {
      const MixerOutput<double> out = mixer.mix(Eigen::Vector4d(thrust, 0, 0, 0), 0.0, 0.0);
      EXPECT_EQ(out.saturated_rotors, 0) << airframe;
      const Eigen::Vector4d w = out.rotor_speed_cmd_radps;
      for (int i = 1; i < 4; ++i) EXPECT_NEAR(w(i), w(0), 1e-12 * w(0)) << airframe << " rotor " << i;
      EXPECT_NEAR(w(0), std::sqrt(thrust / (4.0 * v.thrust_coefficient)), 1e-12 * w(0));
      const Eigen::Vector4d U = A * w.cwiseAbs2();
      EXPECT_NEAR(U(0), thrust, 1e-12 * thrust) << airframe;
      for (int i = 1; i < 4; ++i) EXPECT_NEAR(U(i), 0.0, 1e-12 * thrust) << airframe;
      EXPECT_NEAR((out.virtual_input_applied - Eigen::Vector4d(thrust, 0, 0, 0)).norm(), 0.0, 1e-12 * thrust);
    }
    // A general request inside the limits is reproduced exactly, tilt compensation included.
    const Eigen::Vector4d u(0.9 * hover, 0.01 * hover * v.rotors.arm_m, -0.02 * hover * v.rotors.arm_m,
                            0.1 * hover * v.torque_coefficient / v.thrust_coefficient);
    const double roll = 0.3, pitch = -0.2;
    const MixerOutput<double> out = mixer.mix(u, roll, pitch);
    EXPECT_EQ(out.saturated_rotors, 0) << airframe;
    const Eigen::Vector4d U = A * out.rotor_speed_cmd_radps.cwiseAbs2();
    EXPECT_NEAR(U(0), u(0) / (std::cos(roll) * std::cos(pitch)), 1e-10 * hover) << airframe;
    for (int i = 1; i < 4; ++i) EXPECT_NEAR(U(i), u(i), 1e-10 * std::abs(u(i))) << airframe << " " << i;
    EXPECT_NEAR((out.virtual_input_applied - u).norm(), 0.0, 1e-10 * hover);
    // Beyond the tilt floor, the floor is used: U1 = u_z / 0.5.
    const MixerOutput<double> steep = mixer.mix(Eigen::Vector4d(0.3 * hover, 0, 0, 0), 1.2, 0.0);
    EXPECT_NEAR(A.row(0).dot(steep.rotor_speed_cmd_radps.cwiseAbs2()), 0.6 * hover, 1e-12 * hover);
  }
}

TEST(Mixer, HugeRequestSaturatesAllRotorsAndReportsTheClippedInput) {
  for (const char* airframe : {"x500", "paper"}) {
    const Airframe a = shipped_airframe(airframe);
    const VehicleParameters v = nominal_vehicle(a);
    const Mixer mixer(v, 0.5);
    const Eigen::Matrix4d A = mixer.allocation();
    const double w_max = v.rotor_speed_max_radps;
    const Eigen::Vector4d all_max = A * Eigen::Vector4d::Constant(w_max * w_max);
    const MixerOutput<double> out = mixer.mix(Eigen::Vector4d(1000.0 * a.mass_kg * a.gravity_mps2, 0, 0, 0), 0.0, 0.0);
    EXPECT_EQ(out.saturated_rotors, 4) << airframe;
    EXPECT_EQ(out.rotor_speed_cmd_radps, Eigen::Vector4d::Constant(w_max)) << airframe;
    EXPECT_EQ(out.virtual_input_applied, all_max) << airframe;
    EXPECT_NEAR(all_max(0), 4.0 * v.thrust_coefficient * w_max * w_max, 1e-12 * all_max(0));
    // Tilted: the applied u_z is the clipped thrust times the tilt.
    const MixerOutput<double> tilted = mixer.mix(Eigen::Vector4d(1000.0 * a.mass_kg * a.gravity_mps2, 0, 0, 0), 0.4, 0.0);
    EXPECT_EQ(tilted.saturated_rotors, 4);
    EXPECT_NEAR(tilted.virtual_input_applied(0), all_max(0) * std::cos(0.4), 1e-12 * all_max(0));
    // A negative thrust request clips every rotor at its minimum.
    const MixerOutput<double> low = mixer.mix(Eigen::Vector4d(-10.0, 0, 0, 0), 0.0, 0.0);
    EXPECT_EQ(low.saturated_rotors, 4);
    EXPECT_EQ(low.rotor_speed_cmd_radps, Eigen::Vector4d::Constant(v.rotor_speed_min_radps));
    EXPECT_EQ(low.virtual_input_applied, A * Eigen::Vector4d::Constant(std::pow(v.rotor_speed_min_radps, 2)));
    // A yaw request beyond the limits (Omega_i^2 moved by +-Omega_max^2 / 2 from hover) saturates two
    // rotors only; the applied input is A Omega_clipped^2.
    const double yaw_request = 2.0 * v.torque_coefficient * w_max * w_max;
    const MixerOutput<double> yaw = mixer.mix(Eigen::Vector4d(a.mass_kg * a.gravity_mps2, 0, 0, yaw_request), 0.0, 0.0);
    EXPECT_EQ(yaw.saturated_rotors, 2) << airframe;
    EXPECT_NEAR((yaw.virtual_input_applied - A * yaw.rotor_speed_cmd_radps.cwiseAbs2()).norm(), 0.0,
                1e-9 * all_max(0));
  }
}

TEST(Mixer, ControllerReportsSaturationAndTheAppliedInput) {
  const Airframe a = shipped_airframe("paper");
  const GainSet set = starting_gain_set(a, ControllerType::smc, FlightMode::attitude, 1000.0);
  QuadrotorController<double> controller(set);
  ReferenceSample<double> r;
  r.accel(0) = 1e4;  // an absurd vertical acceleration
  const Eigen::Vector4d cmd = controller.step(Measurement<double>(), r);
  const auto& t = controller.telemetry();
  EXPECT_EQ(t.saturated_rotors, 4);
  EXPECT_EQ(cmd, Eigen::Vector4d::Constant(a.rotor_speed_max_radps));
  EXPECT_GT(t.virtual_input_cmd(0), 1e3);
  EXPECT_NEAR(t.virtual_input_applied(0), 4.0 * a.thrust_coefficient * std::pow(a.rotor_speed_max_radps, 2), 1e-9);
}

}  // namespace
}  // namespace quadtune
