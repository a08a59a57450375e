// Closed-loop flights of the runtime controllers against the plant.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "quadtune/io/problem_file.hpp"
#include "quadtune/runtime/gain_set_file.hpp"
#include "quadtune/sim/simulation.hpp"
#include "test_flights.hpp"

namespace quadtune {
namespace {

using test::fly;
using test::shipped_airframe;
using test::sines;

void print(const char* what, const FlightMetrics& m) {
  std::printf("%s: crashed %d (%s at %.2f) rms z %.4f roll %.4f pitch %.4f yaw %.4f | max %.4f %.4f %.4f %.4f | effort %.3f %.4f %.4f %.4f sat %.2f s\n", what,
              m.crashed, m.crash_reason.c_str(), m.crash_time_s, m.channel[0].rms_error, m.channel[1].rms_error, m.channel[2].rms_error,
              m.channel[3].rms_error, m.channel[0].max_abs_error, m.channel[1].max_abs_error, m.channel[2].max_abs_error,
              m.channel[3].max_abs_error, m.control_effort_rms(0), m.control_effort_rms(1), m.control_effort_rms(2),
              m.control_effort_rms(3), m.saturation_time_s);
}

TEST(ClosedLoop, NntsmcTracksThePapersSineUnderThePapersDisturbance) {
  const Airframe paper = shipped_airframe("paper");
  const GainSet gains = starting_gain_set(paper, ControllerType::nntsmc, FlightMode::attitude, 1000.0);
  const ChannelReference reference({sines(1.0), sines(1.0), sines(1.0), sines(1.0)});
  const auto flight = fly(paper, gains, reference, test::paper_scenario(1), 20.0);
  print("nntsmc paper", flight.metrics);
  EXPECT_FALSE(flight.metrics.crashed);
  // Measured RMS errors z 0.0292, roll 0.0151, pitch 0.0219, yaw 0.0147 (seed 1, 20 s): limits ~1.75x.
  const double limit[4] = {0.051, 0.027, 0.039, 0.026};
  for (int c = 0; c < 4; ++c) EXPECT_LT(flight.metrics.channel[static_cast<std::size_t>(c)].rms_error, limit[c]);
}

// With roll = pitch = sin t at amplitude 1 rad, cos(phi) cos(theta) = cos^2(sin t) falls below the
// tilt floor (0.5) whenever |sin t| > acos(sqrt(0.5)): the metrics report that time. Expected from
// the reference alone (the attitude tracks it to ~0.02 rad, which moves each crossing slightly).
TEST(ClosedLoop, TiltFloorTimeIsReportedForThePapersAttitudeAmplitude) {
  const Airframe paper = shipped_airframe("paper");
  const GainSet gains = starting_gain_set(paper, ControllerType::nntsmc, FlightMode::attitude, 1000.0);
  ASSERT_EQ(gains.structure.tilt_cos_floor, 0.5);
  const ChannelReference reference({sines(1.0), sines(1.0), sines(1.0), sines(1.0)});
  const double duration = 20.0, dt = 1e-3;
  const auto flight = fly(paper, gains, reference, Scenario::nominal(), duration);
  double expected = 0.0;
  for (long k = 0; k <= static_cast<long>(duration / dt); ++k) {
    const double c = std::cos(std::sin(k * dt));
    if (c * c < 0.5) expected += dt;
  }
  std::printf("tilt floor active %.4f s of %.0f s, expected from the reference %.4f s\n",
              flight.metrics.tilt_floor_time_s, duration, expected);
  EXPECT_NEAR(flight.metrics.tilt_floor_time_s, expected, 0.05);
  EXPECT_GT(expected, 8.0);  // 43 % of the flight: the paper's amplitude lives on the floor
}

}  // namespace
}  // namespace quadtune

namespace quadtune {
namespace {

// c_hat of z at the end of a 60 s flight of the mass-learning setup: no disturbance, a sum of three
// sines in z, sigma = 0 and only the constant neuron, so the regressor [x_ddot_f, 1] is persistently
// exciting and c_hat must approach the true mass; the vehicle is 20 % heavier than the controller believes.
struct MassLearning {
  double c_hat_final = 0.0;
  double c_hat_min_last_10s = 1e300, c_hat_max_last_10s = -1e300;
  double true_mass = 0.0;
};

MassLearning learn_mass(double lambda_s) {
  const Airframe paper = test::shipped_airframe("paper");
  GainSet gains = starting_gain_set(paper, ControllerType::nntsmc, FlightMode::attitude, 1000.0);
  gains.structure.rbf_grid_x = 0;
  gains.structure.rbf_grid_v = 0;
  for (auto& k : gains.gains.channel) {
    k(nntsmc_gain::sigma) = 0.0;
    k(nntsmc_gain::lambda) = lambda_s;
  }
  const SinesSignal excitation{0.0, {{0.5, 0.7, 0.0}, {0.3, 1.9, 1.0}, {0.2, 3.1, 2.0}}};
  const ChannelReference reference({excitation, test::sines(0.0), test::sines(0.0), test::sines(0.0)});
  ScenarioSpec spec;
  spec.name = "heavier";
  Scenario scenario = Scenario::realise(spec);
  const PlantModel nominal = PlantModel::from_airframe(paper);
  PlantModel plant = nominal;
  plant.mass_kg = 1.2 * paper.mass_kg;
  ClosedLoopSetup setup{&plant, &scenario, &reference, FlightMode::attitude, FlightTiming{1000.0, 60.0}, {}};
  QuadrotorController<double> controller(gains);
  MassLearning r;
  r.true_mass = plant.mass_kg;
  const FlightOutcome outcome = fly_closed_loop<double>(
      setup, controller, initial_state(setup),
      [&](PlantState<double>& x, const PlantInput<double>& u, double, double dt) { rk4_advance(plant, x, u, dt, 1); },
      [&](const Tick<double>& tick) {
        r.c_hat_final = tick.telemetry.channel[0].c_hat;
        if (tick.t >= 50.0) {
          r.c_hat_min_last_10s = std::min(r.c_hat_min_last_10s, r.c_hat_final);
          r.c_hat_max_last_10s = std::max(r.c_hat_max_last_10s, r.c_hat_final);
        }
      });
  EXPECT_FALSE(outcome.crashed) << outcome.crash_reason;
  return r;
}

TEST(ClosedLoop, EstimatorLearnsTheMassUnderPersistentExcitationForEveryFilterConstant) {
  // x_ddot_f is the discrete derivative of the filtered rate (docs/formats.md, eqs. 15-17): unbiased
  // for every lambda. The continuous form (x_dot - x_dot_f) / lambda gave c_hat = 1.557, 1.328, 1.262,
  // 1.212 at lambda = 2, 5, 10, 50 dt for the true 1.2.
  const double dt = 1e-3;
  for (const double n : {2.0, 5.0, 10.0, 20.0, 50.0}) {
    const MassLearning r = learn_mass(n * dt);
    const double window = std::max(r.c_hat_max_last_10s - r.true_mass, r.true_mass - r.c_hat_min_last_10s) / r.true_mass;
    std::printf("lambda = %2.0f dt: c_hat z after 60 s %.8f (true mass %.4f, rel error %+.3e), over the last 10 s "
                "in [%.8f, %.8f] (max rel error %.3e)\n",
                n, r.c_hat_final, r.true_mass, r.c_hat_final / r.true_mass - 1.0, r.c_hat_min_last_10s,
                r.c_hat_max_last_10s, window);
    // Well within the 1 % asked for. Measured |c_hat / m - 1| at 60 s: 2.7e-8 (lambda = 2, 5, 10 dt), 2.9e-8
    // (20 dt), 4.0e-8 (50 dt): limit 1e-7; over the last 10 s (still converging from below at 50 s):
    // 3.7e-7, 3.7e-7, 3.8e-7, 4.1e-7, 6.3e-7: limit 1.2e-6.
    EXPECT_NEAR(r.c_hat_final, r.true_mass, 1e-7 * r.true_mass) << "lambda = " << n << " dt";
    EXPECT_LT(window, 1.2e-6) << "lambda = " << n << " dt";
  }
}

}  // namespace
}  // namespace quadtune

namespace quadtune {
namespace {

struct Limits {
  double w_excursion, L_excursion, rms;
};
// z, roll, pitch, yaw. Measured (seed 3, 60 s): max | ||w_hat|| - ||w_hat(0)|| | 4.92, 0.00571, 0.0101, 0.0208;
// max L_hat - L0 0.126, 0.00139, 0.00404, 0.00347; RMS error 0.0279, 0.0064, 0.0121, 0.0085. Limits ~1.75x.
constexpr Limits kBoundedLimits[4] = {{8.6, 0.22, 0.049}, {0.010, 0.0025, 0.0112}, {0.018, 0.0071, 0.0212}, {0.037, 0.0061, 0.0149}};

TEST(ClosedLoop, EstimatesStayBoundedUnderThePapersDisturbance) {
  // Theorem 1 promises a residual set, not convergence: under the paper's disturbance the
  // estimates must stay finite and inside their projections while tracking holds.
  const Airframe paper = test::shipped_airframe("paper");
  const GainSet gains = starting_gain_set(paper, ControllerType::nntsmc, FlightMode::attitude, 1000.0);
  const ChannelReference reference({test::sines(1.0), test::sines(1.0), test::sines(1.0), test::sines(1.0)});
  const auto flight = test::fly(paper, gains, reference, test::paper_scenario(3), 60.0);
  ASSERT_FALSE(flight.metrics.crashed);
  const auto names = inner_channel_names();
  for (std::size_t c = 0; c < 4; ++c) {
    double c_lo = 1e300, c_hi = -1e300, w_hi = 0.0, L_lo = 1e300, L_hi = -1e300;
    for (const auto& t : flight.record.channel) {
      ASSERT_TRUE(std::isfinite(t[c].c_hat) && std::isfinite(t[c].w_norm) && std::isfinite(t[c].L_hat));
      c_lo = std::min(c_lo, t[c].c_hat);
      c_hi = std::max(c_hi, t[c].c_hat);
      w_hi = std::max(w_hi, t[c].w_norm);
      L_lo = std::min(L_lo, t[c].L_hat);
      L_hi = std::max(L_hi, t[c].L_hat);
    }
    const ChannelGains<double>& g = gains.gains.channel[c];
    std::printf("%s: c_hat in [%.4g, %.4g] (nominal %.4g, projection [%.4g, %.4g]), max ||w_hat|| %.4g (bound %.4g), "
                "L_hat in [%.4g, %.4g]; RMS error %.4f\n",
                names[c].c_str(), c_lo, c_hi, gains.nominal.nominal_c()(static_cast<int>(c)), g(nntsmc_gain::c_min),
                g(nntsmc_gain::c_max), w_hi, g(nntsmc_gain::w_max), L_lo, L_hi, flight.metrics.channel[c].rms_error);
    // The projections guarantee c_min <= c_hat <= c_max, ||w_hat|| <= w_max and L_min <= L_hat <= L_max
    // whatever the law does, so checking those proves nothing. Theorem 1's residual set is much smaller
    // for w_hat and L_hat: their excursions from the initial values are checked against ~1.75x the
    // measured ones. c_hat is not: it reaches its projection in z (both bounds: the tilt floor of the
    // mixer is active every cycle at 1 rad), roll and yaw (c_min) under this disturbance.
    const double w0 = c == 0 ? gains.nominal.mass_kg * gains.nominal.gravity_mps2 : 0.0;
    const Limits& lim = kBoundedLimits[c];
    EXPECT_LT(std::abs(w_hi - w0), lim.w_excursion) << names[c];
    EXPECT_LT(L_hi - g(nntsmc_gain::L0), lim.L_excursion) << names[c];
    EXPECT_LT(flight.metrics.channel[c].rms_error, lim.rms) << names[c];
  }
}

}  // namespace
}  // namespace quadtune

namespace quadtune {
namespace {

// The other surface, switching functions and switching-gain law fly the paper's sine under the paper's
// disturbance as well as tracking, not only "finite". Measured RMS errors (seed 1, 20 s), z roll pitch yaw:
// tsm sat leakage 0.0120 0.0041 0.0054 0.0054; ntsm tanh leakage 0.0302 0.0151 0.0220 0.0147; ntsm sat paper
// 0.0298 0.0166 0.0267 0.0155. Limits ~1.75x.
TEST(ClosedLoop, EveryStructuralVariantTracksThePapersSine) {
  const Airframe paper = test::shipped_airframe("paper");
  const ChannelReference reference({test::sines(1.0), test::sines(1.0), test::sines(1.0), test::sines(1.0)});
  struct Variant {
    const char* name;
    SurfaceForm surface;
    SwitchingFunction switching;
    SwitchingAdaptation adaptation;
    double rms_limit[4];
  };
  const Variant variants[] = {
      {"tsm sat leakage", SurfaceForm::tsm, SwitchingFunction::sat, SwitchingAdaptation::leakage, {0.021, 0.0072, 0.0095, 0.0095}},
      {"ntsm tanh leakage", SurfaceForm::ntsm, SwitchingFunction::tanh, SwitchingAdaptation::leakage, {0.053, 0.027, 0.039, 0.026}},
      {"ntsm sat paper", SurfaceForm::ntsm, SwitchingFunction::sat, SwitchingAdaptation::paper, {0.052, 0.029, 0.047, 0.027}},
  };
  for (const Variant& v : variants) {
    GainSet gains = starting_gain_set(paper, ControllerType::nntsmc, FlightMode::attitude, 1000.0);
    gains.structure.surface = v.surface;
    gains.structure.switching = v.switching;
    gains.structure.adaptation = v.adaptation;
    const auto flight = test::fly(paper, gains, reference, test::paper_scenario(1), 20.0);
    print(v.name, flight.metrics);
    EXPECT_FALSE(flight.metrics.crashed) << v.name;
    for (std::size_t c = 0; c < 4; ++c) EXPECT_LT(flight.metrics.channel[c].rms_error, v.rms_limit[c]) << v.name << " channel " << c;
  }
}

// problems/gainsets/paper_nntsmc_literal.json flies the paper's literal law (tsm, sign, the paper's
// L law, leakage to zero) on problems/paper.json.
TEST(ClosedLoop, LiteralPaperLawFliesThePaperProblem) {
  const Problem problem = load_problem(test::source_path("problems/paper.json"));
  const GainSet gains = load_gain_set(test::source_path("problems/gainsets/paper_nntsmc_literal.json"));
  ASSERT_EQ(gains.structure.surface, SurfaceForm::tsm);
  ASSERT_EQ(gains.structure.switching, SwitchingFunction::sign);
  ASSERT_EQ(gains.structure.adaptation, SwitchingAdaptation::paper);
  ASSERT_EQ(gains.structure.leakage_target, LeakageTarget::zero);
  const SimulationResult r = simulate_flight(problem, gains, Scenario::realise(problem.scenario));
  print("literal paper law", r.metrics);
  ASSERT_FALSE(r.metrics.crashed) << r.metrics.crash_reason;
  // Measured RMS errors z 0.0285, roll 0.0071, pitch 0.0099, yaw 0.0087 (the problem's 10 s, seed 1): ~1.75x.
  const double limit[4] = {0.050, 0.0125, 0.0174, 0.0153};
  for (std::size_t c = 0; c < 4; ++c) EXPECT_LT(r.metrics.channel[c].rms_error, limit[c]) << "channel " << c;
}

// A reference with its jerk and snap withheld (not flat): position mode then takes the attitude
// references' derivatives from the command filter (docs/controller.md §7.1) instead of the flat
// outputs (§7.2). Everything else about the flight is the same.
class WithoutFlatOutputs final : public Reference {
 public:
  explicit WithoutFlatOutputs(const Reference& r) : r_(r) {}
  ReferenceSample<double> at(double t) const override {
    ReferenceSample<double> s = r_.at(t);
    s.jerk.setZero();
    s.snap.setZero();
    s.flat = false;
    return s;
  }

 private:
  const Reference& r_;
};

struct FeedforwardEffect {
  double with_rms, without_rms;  // position RMS after the first 2 s [m]
};

// The problem's reference flown with its tuned gains (results/<name>/gains.json) on `airframe`, from
// the problem's start (docs/plant.md §7), with the flat outputs and without them. The gains' drag
// model (drag_ff, docs/controller.md §7) is that of the airframe flown: k_h / m.
FeedforwardEffect feedforward_effect(const std::string& name, const Airframe& airframe, const Scenario& scenario) {
  const Problem problem = load_problem(test::source_path("problems/" + name + ".json"));
  GainSet gains = load_gain_set(test::source_path("results/" + name + "/gains.json"));
  gains.gains.outer(outer_gain::drag_ff) =
      0.5 * (airframe.drag_coefficient_B_Nspm(0) + airframe.drag_coefficient_B_Nspm(1)) / airframe.mass_kg;
  const double duration = problem.timing.duration_s;
  const auto with = fly(airframe, gains, *problem.reference, scenario, duration, 1, problem.start);
  const auto without = fly(airframe, gains, WithoutFlatOutputs(*problem.reference), scenario, duration, 1, problem.start);
  EXPECT_FALSE(with.metrics.crashed);
  EXPECT_FALSE(without.metrics.crashed);
  const FeedforwardEffect e{position_rms_error_after(with.record, 2.0), position_rms_error_after(without.record, 2.0)};
  std::printf("%s (%s, %s): position RMS after 2 s with the flat feedforward %.6g m, with the command filter %.6g m\n",
              name.c_str(), airframe.name.c_str(), scenario.name().c_str(), e.with_rms, e.without_rms);
  return e;
}

// The airframe with its drag and rotor aerodynamics removed: what is left of the position error on a
// circle is the controller's own lag and tracking error, which the feedforward is for.
Airframe without_drag(Airframe a) {
  a.drag_coefficient_B_Nspm.setZero();
  a.aerodynamics = RotorAerodynamics{};
  a.name += " without drag";
  return a;
}

TEST(ClosedLoop, FlatFeedforwardLowersTheTrackingErrorOfTheTunedNntsmc) {
  // Same gains, same flight; only the source of the attitude references' derivatives differs
  // (docs/controller.md §7.1 against §7.2). Nominal plant, drag removed.
  const FeedforwardEffect circle =
      feedforward_effect("crazyflie2_circle", without_drag(shipped_airframe("crazyflie2")), Scenario::nominal());
  const FeedforwardEffect eight =
      feedforward_effect("x500_figure_eight", without_drag(shipped_airframe("x500")), Scenario::nominal());
  // Measured (the shipped tuned gains, docs/comparison.md §2): circle 0.71 mm with the flat
  // outputs against 3.20 mm with the command filter (started at rest). The figure-eight starts on the
  // reference (docs/plant.md §7): with the flat outputs the drag-free nominal x500 then has almost nothing
  // to correct, 0.17 um, against 1.00 mm with the command filter's lag.
  EXPECT_NEAR(circle.with_rms, 0.000709, 0.0002);
  EXPECT_NEAR(circle.without_rms, 0.003198, 0.0002);
  EXPECT_LT(circle.with_rms, circle.without_rms - 0.0004);
  EXPECT_LT(eight.with_rms, 3e-7);
  EXPECT_NEAR(eight.without_rms, 0.000997, 0.0001);
}

TEST(ClosedLoop, FlatFeedforwardOnTheShippedProblemsWithDrag) {
  // With the airframes' drag. The Crazyflie's is in its rotor aerodynamics, which drag_ff does not
  // model: the along-track drag dominates its error, and the command filter's lag happens to help (it
  // turns the centripetal thrust slightly forward, against the drag; docs/comparison.md §2). The x500's
  // is linear, which drag_ff = k_h / m feeds forward: the flat outputs then beat the filter. Recorded
  // as measured, 1 % tolerance:
  //   crazyflie2_circle nominal 10.75 mm (flat) / 7.81 mm (filter), own scenario 10.73 / 7.80 mm;
  //   x500_figure_eight (on the reference, tuned on the SE(3)'s normalisers) nominal 0.078 / 0.955 mm,
  //   own scenario 11.44 / 11.52 mm.
  const double expected[2][4] = {{0.010746, 0.007813, 0.010726, 0.007797}, {7.8248e-05, 0.00095480, 0.011438, 0.011521}};
  int p = 0;
  for (const char* name : {"crazyflie2_circle", "x500_figure_eight"}) {
    const Problem problem = load_problem(test::source_path(std::string("problems/") + name + ".json"));
    const FeedforwardEffect nominal = feedforward_effect(name, problem.airframe, Scenario::nominal());
    const FeedforwardEffect own = feedforward_effect(name, problem.airframe, Scenario::realise(problem.scenario));
    const double* e = expected[p++];
    EXPECT_NEAR(nominal.with_rms, e[0], 0.01 * e[0]) << name;
    EXPECT_NEAR(nominal.without_rms, e[1], 0.01 * e[1]) << name;
    EXPECT_NEAR(own.with_rms, e[2], 0.01 * e[2]) << name;
    EXPECT_NEAR(own.without_rms, e[3], 0.01 * e[3]) << name;
  }
}

TEST(ClosedLoop, DragFeedforwardCancelsTheX500sLinearDrag) {
  // docs/controller.md §7: with drag_ff = k_h / m the flat outputs give the thrust direction that flies
  // the reference on the x500 with its linear drag (K = diag(0.244, 0.244, 0) N s/m, m = 2 kg; nominal
  // plant, on the reference). The same gains with drag_ff = 0 see the drag only through the feedback.
  const Problem problem = load_problem(test::source_path("problems/x500_figure_eight.json"));
  GainSet gains = load_gain_set(test::source_path("results/x500_figure_eight/gains.json"));
  ASSERT_DOUBLE_EQ(gains.gains.outer(outer_gain::drag_ff), 0.244 / 2.0);
  const double duration = problem.timing.duration_s;
  const auto with = fly(problem.airframe, gains, *problem.reference, Scenario::nominal(), duration, 1, problem.start);
  gains.gains.outer(outer_gain::drag_ff) = 0.0;
  const auto without = fly(problem.airframe, gains, *problem.reference, Scenario::nominal(), duration, 1, problem.start);
  const double rms_with = position_rms_error_after(with.record, 2.0), rms_without = position_rms_error_after(without.record, 2.0);
  std::printf("x500 figure-eight, nominal plant with drag: position RMS after 2 s %.6g m with drag_ff, %.6g m without\n",
              rms_with, rms_without);
  // Measured: 0.078 mm with drag_ff, 3.40 mm without (43x).
  EXPECT_NEAR(rms_with, 7.8248e-05, 0.01 * 7.8248e-05);
  EXPECT_NEAR(rms_without, 0.0034032, 0.01 * 0.0034032);
}

TEST(ClosedLoop, Se3TextbookGainsTrackTheCircle) {
  // Lee et al.'s gains scaled to the Crazyflie (problems/gainsets/crazyflie2_se3.json) on the circle:
  // drag-free nominal plant, then the problem's airframe and scenario.
  const Problem problem = load_problem(test::source_path("problems/crazyflie2_circle.json"));
  const GainSet se3 = load_gain_set(test::source_path("problems/gainsets/crazyflie2_se3.json"));
  ASSERT_EQ(se3.type, ControllerType::se3);
  const double duration = problem.timing.duration_s;
  const auto ideal = fly(without_drag(problem.airframe), se3, *problem.reference, Scenario::nominal(), duration);
  const auto own = fly(problem.airframe, se3, *problem.reference, Scenario::realise(problem.scenario), duration);
  ASSERT_FALSE(ideal.metrics.crashed);
  ASSERT_FALSE(own.metrics.crashed);
  const double ideal_rms = position_rms_error_after(ideal.record, 2.0), own_rms = position_rms_error_after(own.record, 2.0);
  std::printf("se3 textbook on the circle: position RMS after 2 s %.6f m without drag, %.6f m in the problem's scenario\n",
              ideal_rms, own_rms);
  // Measured: 0.260 mm without drag (the textbook SE(3) tracks the flat outputs almost exactly), 62.7 mm
  // with the rotor drag, whose rolling moment at the hub height (docs/plant.md) the law has no term
  // for: it holds a steady attitude error of about 0.08 rad.
  EXPECT_NEAR(ideal_rms, 0.000260, 0.00002);
  EXPECT_NEAR(own_rms, 0.0627, 0.0006);
}


// A constant disturbance (docs/controller.md §10): a step of torque about the roll axis and one of
// force along z, each the paper's design disturbance 0.5 (rad/s^2 on roll: 0.5 Ixx N m; m/s^2 on z:
// 0.5 m N), from t = 2 s, while the shipped tuned gains of problems/paper.json hold every channel
// at 0. The error must settle below a bound within 3 s of the step and stay there.
struct StepRejection {
  double peak = 0.0;     // max |e| of the disturbed channel after the step
  double settled = 0.0;  // max |e| from 3 s after the step to the end
};

StepRejection reject_step(const GainSet& gains, const ExternalLoadSpec& load, int channel) {
  const Airframe paper = shipped_airframe("paper");
  ScenarioSpec spec;
  spec.name = "step";
  spec.disturbances.push_back(load);
  const ChannelReference hold({sines(0.0), sines(0.0), sines(0.0), sines(0.0)});
  const auto flight = fly(paper, gains, hold, Scenario::realise(spec), 10.0);
  EXPECT_FALSE(flight.metrics.crashed);
  StepRejection r;
  for (std::size_t k = 0; k < flight.record.size(); ++k) {
    const double t = flight.record.time_s[k], e = std::abs(flight.record.channel[k][static_cast<std::size_t>(channel)].error);
    if (t >= load.start_s) r.peak = std::max(r.peak, e);
    if (t >= load.start_s + 3.0) r.settled = std::max(r.settled, e);
  }
  return r;
}

TEST(ClosedLoop, TunedNntsmcRejectsAStepOfTorqueAndOfForce) {
  const Airframe paper = shipped_airframe("paper");
  const GainSet tuned = load_gain_set(test::source_path("results/paper/gains.json"));
  ExternalLoadSpec torque;
  torque.quantity = LoadQuantity::torque;
  torque.frame = LoadFrame::body;
  torque.profile = LoadProfile::step;
  torque.amplitude = Eigen::Vector3d(0.5 * paper.inertia_kgm2(0), 0.0, 0.0);
  torque.start_s = 2.0;
  ExternalLoadSpec force = torque;
  force.quantity = LoadQuantity::force;
  force.frame = LoadFrame::world;
  force.amplitude = Eigen::Vector3d(0.0, 0.0, 0.5 * paper.mass_kg);
  const StepRejection roll = reject_step(tuned, torque, 1), z = reject_step(tuned, force, 0);
  std::printf("step torque 0.5 Ixx on roll: peak %.3g rad, after 3 s %.3g rad; step force 0.5 m on z: peak %.3g m, "
              "after 3 s %.3g m\n", roll.peak, roll.settled, z.peak, z.settled);
  // Measured: 6.55e-6 rad and 3.4e-5 m, about 3 s after steps that peak at 1.26e-4 rad and 2.59e-4 m.
  EXPECT_LT(roll.settled, 2e-5);
  EXPECT_LT(z.settled, 1e-4);
  // The offset left is the leak's (sigma pulls the weights toward their targets, docs/controller.md
  // §10): without it the constant neuron integrates the disturbance away (measured 1.65e-12 rad and
  // 9.4e-8 m); sigma = 0.5 leaves 4.5e-4 rad and 2.3e-3 m. rho changes neither (x0 to x100).
  GainSet no_leak = tuned;
  for (ChannelGains<double>& c : no_leak.gains.channel) c(nntsmc_gain::sigma) = 0.0;
  EXPECT_LT(reject_step(no_leak, torque, 1).settled, 1e-10);
  EXPECT_LT(reject_step(no_leak, force, 0).settled, 1e-6);
}

}  // namespace
}  // namespace quadtune
