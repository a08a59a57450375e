// One closed-loop tick of the tuning cost, against a lean step of the same size written flat.
//   ClosedLoopTick/0   the default problem's cost (problems/paper.json: 2 training scenarios x 10 s
//                      at 1 kHz, RK4, one thread), per tick: aerodynamics and sensors off
//   ClosedLoopTick/1   the same with every rotor and frame aerodynamic term on (docs/plant.md §2.1)
//   ClosedLoopTick/2   the same with noisy, biased sensors on all four measured quantities
//                      (docs/plant.md §5.5)
//   LeanTick           the reference: the same tick written flat in one function with Eigen
//                      fixed-size types (17-state plant with RK4, reference sines, measurement to Z-Y-X
//                      angles and rates, four NN-TSMC channels of ten neurons with filters, estimator
//                      and switching-gain update, tilt compensation and mixer, the cost's sums), no
//                      virtual calls, no per-tick checks beyond the plant's own
// Both report ticks_per_s; the ratio of their times is the overhead of the product's structure.
//   SimulateFlight/0   the default problem's own 10 s flight as `quadtune simulate` flies it
//                      (simulate_flight_streamed, RK4), keeping only its metrics
//   SimulateFlight/1   the same writing trace.csv as it goes (FlightTraceStream, %.10g), the part
//                      of `simulate` that grows with the flight (scripts/bench_simulate.sh times
//                      the whole process)
//   FirstTouchPage     the machine's price of one page fault: 256 fresh anonymous pages mapped, each
//                      written once, unmapped (pages_per_s; its inverse is a page's). A process pays it
//                      for every page it touches first (`perf stat -e page-faults` counts them),
//                      so it sets a floor under a short command's time that a warm benchmark does
//                      not see.
#include <benchmark/benchmark.h>
#include <sys/mman.h>
#include <unistd.h>

#include <Eigen/Core>
#include <charconv>
#include <cmath>
#include <random>

#include "quadtune/io/csv.hpp"
#include "quadtune/io/flight_files.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/sim/simulation.hpp"
#include "quadtune/tune/tuning_cost.hpp"

namespace quadtune {
namespace {

TunableProblem problem_variant(int variant) {
  TunableProblem t = load_tunable_problem(QUADTUNE_SOURCE_DIR "/problems/paper.json");
  if (variant == 1) {
    RotorAerodynamics& a = t.problem.airframe.aerodynamics;
    a.rotor_drag_kg_per_rad = 1e-3;
    a.induced_inflow_kg_per_rad = 1e-3;
    a.translational_lift_kg_per_m = 1e-3;
    a.flapping_kgm_per_rad = 1e-4;
    a.parasitic_drag_kg_per_m = Eigen::Vector3d(0.01, 0.01, 0.02);
    a.rotor_hub_height_m = 0.02;
  } else if (variant == 2) {
    for (SensedQuantity q : {SensedQuantity::position, SensedQuantity::velocity, SensedQuantity::attitude,
                             SensedQuantity::attitude_rate}) {
      SensorSpec s;
      s.quantity = q;
      s.noise_std = Eigen::Vector3d::Constant(1e-3);
      s.bias = Eigen::Vector3d::Constant(1e-4);
      s.random_walk = Eigen::Vector3d::Constant(1e-4);
      t.tuning.training.disturbances.emplace_back(s);
    }
  }
  return t;
}

void ClosedLoopTick(benchmark::State& state) {
  const TunableProblem t = problem_variant(static_cast<int>(state.range(0)));
  const TuningCost cost(t.problem, t.tuning, 1);
  const double ticks = static_cast<double>(cost.scenario_count()) * static_cast<double>(t.problem.timing.ticks() + 1);
  for (auto _ : state) benchmark::DoNotOptimize(cost.evaluate(cost.start(), false).cost);
  state.counters["ticks_per_s"] =
      benchmark::Counter(ticks * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(ClosedLoopTick)->Arg(0)->Arg(1)->Arg(2)->ArgName("aero_or_sensors")->Unit(benchmark::kMillisecond);

void SimulateFlight(benchmark::State& state) {
  const Problem problem = load_problem(QUADTUNE_SOURCE_DIR "/problems/paper.json");
  const Scenario scenario = Scenario::realise(problem.scenario);
  const bool trace = state.range(0) == 1;
  const std::string path = "/tmp/quadtune_bench_trace_" + std::to_string(::getpid()) + ".csv";
  for (auto _ : state) {
    if (trace) {
      FlightTraceStream stream(path, problem.gain_set.mode, problem.gain_set.type);
      const StreamedFlight f = simulate_flight_streamed(problem, problem.gain_set, scenario,
                                                        [&](const Tick<double>& tick) { stream.write(tick); });
      stream.commit();
      benchmark::DoNotOptimize(f.metrics.position_rms_error_m);
    } else {
      const StreamedFlight f = simulate_flight_streamed(problem, problem.gain_set, scenario, [](const Tick<double>&) {});
      benchmark::DoNotOptimize(f.metrics.position_rms_error_m);
    }
  }
  std::remove(path.c_str());
}
BENCHMARK(SimulateFlight)->Arg(0)->Arg(1)->ArgName("trace")->Unit(benchmark::kMillisecond);

// One number of a trace as %.10g: append_number (io/csv.hpp) against std::to_chars with precision
// 10, on values spread like a trace's (magnitudes 1e-6 to 1e3, both signs).
std::vector<double> trace_like_values() {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> decade(-6, 3);
  std::vector<double> v(4096);
  for (double& x : v) x = unit(rng) * std::pow(10.0, decade(rng));
  return v;
}
void TraceNumber(benchmark::State& state) {
  const std::vector<double> values = trace_like_values();
  std::string out;
  char buf[40];
  for (auto _ : state) {
    out.clear();
    for (double x : values) {
      if (state.range(0) == 0) {
        append_number(out, x);
      } else {
        out.append(buf, std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, 10).ptr);
      }
    }
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["numbers_per_s"] = benchmark::Counter(static_cast<double>(values.size() * state.iterations()),
                                                       benchmark::Counter::kIsRate);
}
BENCHMARK(TraceNumber)->Arg(0)->Arg(1)->ArgName("to_chars");

// The same numbers as rows of 52 columns (a closed-loop trace of `simulate` has 54): 1000
// rows (about 0.7 MB) through CsvWriter::row into the buffer of a file writer, as the trace's
// (flushed to its temporary file every 64 KiB, as the trace's; the writer is dropped without
// commit), separators and line ends included; numbers_per_s counts the numbers.
void TraceNumberInRow(benchmark::State& state) {
  constexpr std::size_t kColumns = 52, kRows = 1000;
  const std::vector<double> values = trace_like_values();
  const std::string path = "/tmp/quadtune_bench_rows_" + std::to_string(::getpid()) + ".csv";
  for (auto _ : state) {
    CsvWriter w(path);
    for (std::size_t r = 0; r < kRows; ++r) w.row(values.data() + (r * kColumns) % (values.size() - kColumns), kColumns);
    benchmark::DoNotOptimize(w.text().data());
  }
  state.counters["numbers_per_s"] = benchmark::Counter(static_cast<double>(kRows * kColumns * state.iterations()),
                                                       benchmark::Counter::kIsRate);
}
BENCHMARK(TraceNumberInRow);

// ---- The lean step: the paper's vehicle (m = 1 kg, b = 0.1, k = 1, arm 0.23 m, plus layout).
namespace lean {

using Vec17 = Eigen::Matrix<double, 17, 1>;
using Vec10 = Eigen::Matrix<double, 10, 1>;
constexpr double kDt = 1e-3, kMass = 1.0, kG = 9.8, kB = 0.1, kK = 1.0, kArm = 0.23;
const Eigen::Vector3d kInertia(0.0075, 0.0075, 0.013);

struct Channel {
  double beta, a, Gamma, sigma, rho, lambda, phi_b, L0, kappa, Delta, dead_zone, L_min, L_max, c_min, c_max, w_max;
  double width, scale_x, scale_v;
  double c_hat, c_target, L_hat, alpha, x_dot_f = 0.0, u_f = 0.0, u_applied = 0.0;
  Vec10 phi, phi_f = Vec10::Zero(), w_hat, w_target;
};

Channel channel(double c_nominal, double f_nominal, double beta, double rho, double phi_b, double L0, double scale_x) {
  Channel c;
  c.beta = beta, c.a = 5.0 / 7.0, c.Gamma = 50.0, c.sigma = 0.01, c.rho = rho, c.lambda = 0.01, c.phi_b = phi_b;
  c.L0 = L0, c.kappa = 2.0, c.Delta = 1.0, c.dead_zone = phi_b / 5.0, c.L_min = L0 / 10.0, c.L_max = L0 * 20.0;
  c.c_min = c_nominal * 0.3, c.c_max = c_nominal * 3.0, c.w_max = 49.0;
  c.width = 0.5, c.scale_x = scale_x, c.scale_v = 3.0;
  c.c_hat = c_nominal, c.c_target = c_nominal, c.L_hat = L0, c.alpha = std::exp(-kDt / c.lambda);
  c.phi.setZero();
  c.w_target.setZero();
  c.w_target(0) = c_nominal * f_nominal;
  c.w_hat = c.w_target;
  return c;
}

double sig_pow(double x, double p) { return x > 0.0 ? std::exp(p * std::log(x)) : x < 0.0 ? -std::exp(p * std::log(-x)) : 0.0; }

// One channel: basis, filters, estimator update (eq. 23), ntsm surface, sat switching, leakage L law.
double step_channel(Channel& c, double x, double v, double x_d, double v_d, double a_d) {
  const double zx = x / c.scale_x, zv = v / c.scale_v, inv = 1.0 / (2.0 * c.width * c.width);
  c.phi(0) = 1.0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double dx = zx - (-1.0 + i), dv = zv - (-1.0 + j);
      c.phi(1 + 3 * i + j) = std::exp(-(dx * dx + dv * dv) * inv);
    }
  const double alpha = c.alpha, b = 1.0 - alpha;
  const double last = c.x_dot_f;
  c.x_dot_f = alpha * c.x_dot_f + b * v;
  c.u_f = alpha * c.u_f + b * c.u_applied;
  c.phi_f = alpha * c.phi_f + b * c.phi;
  const double xdd = (c.x_dot_f - last) / kDt;
  const double e_u = c.u_f - (c.c_hat * xdd - c.w_hat.dot(c.phi_f));
  const double m_n = c.Delta + xdd * xdd + c.phi_f.squaredNorm();
  const double step = kDt * c.Gamma;
  c.c_hat = std::clamp(c.c_hat + step * (xdd * e_u / m_n - c.sigma * (c.c_hat - c.c_target)), c.c_min, c.c_max);
  c.w_hat += step * (-c.phi_f * (e_u / m_n) - c.sigma * (c.w_hat - c.w_target));
  const double n2 = c.w_hat.squaredNorm();
  if (n2 > c.w_max * c.w_max) c.w_hat *= c.w_max / std::sqrt(n2);

  const double e = x - x_d, e_dot = v - v_d;
  const double k = e + sig_pow(e_dot, 1.0 / c.a) / c.beta;
  const double u_eq = c.c_hat * (a_d - c.beta * c.a * sig_pow(e_dot, 2.0 - 1.0 / c.a)) - c.w_hat.dot(c.phi);
  const double u = u_eq - c.L_hat * std::clamp(k / c.phi_b, -1.0, 1.0);
  const double abs_k = std::abs(k);
  c.L_hat = std::clamp(c.L_hat + kDt * c.rho * ((abs_k < c.dead_zone ? 0.0 : abs_k) - c.kappa * (c.L_hat - c.L0)),
                       c.L_min, c.L_max);
  return u;
}

// The plant: p, v, q (w, x, y, z), body rates, rotor speeds (ideal motors: held).
Vec17 derivative(const Vec17& x, const Eigen::Vector4d& torque_load) {
  Vec17 dx;
  const double qw = x(6), qx = x(7), qy = x(8), qz = x(9);
  const Eigen::Vector3d w = x.segment<3>(10);
  const Eigen::Vector4d o2 = x.segment<4>(13).cwiseAbs2();
  const double thrust = kB * o2.sum();
  const Eigen::Vector3d body_z(2.0 * (qx * qz + qw * qy), 2.0 * (qy * qz - qw * qx), 1.0 - 2.0 * (qx * qx + qy * qy));
  dx.segment<3>(0) = x.segment<3>(3);
  dx.segment<3>(3) = body_z * (thrust / kMass) - Eigen::Vector3d(0.0, 0.0, kG);
  dx(3 + 2) += torque_load(0) / kMass;
  dx(6) = -0.5 * (qx * w(0) + qy * w(1) + qz * w(2));
  dx(7) = 0.5 * (qw * w(0) + qy * w(2) - qz * w(1));
  dx(8) = 0.5 * (qw * w(1) + qz * w(0) - qx * w(2));
  dx(9) = 0.5 * (qw * w(2) + qx * w(1) - qy * w(0));
  const Eigen::Vector3d M(kArm * kB * (o2(3) - o2(1)) + torque_load(1), kArm * kB * (o2(0) - o2(2)) + torque_load(2),
                          kK * (o2(0) - o2(1) + o2(2) - o2(3)) + torque_load(3));
  dx.segment<3>(10) = (M - w.cross(kInertia.cwiseProduct(w))).cwiseQuotient(kInertia);
  dx.segment<4>(13).setZero();
  return dx;
}

struct Flight {
  Vec17 x = Vec17::Zero();
  Channel ch[4];
  Eigen::Vector4d u_applied = Eigen::Vector4d::Zero(), last_cmd = Eigen::Vector4d::Zero();
  Eigen::Vector4d track = Eigen::Vector4d::Zero(), effort = Eigen::Vector4d::Zero(), chatter = Eigen::Vector4d::Zero();
  Eigen::Matrix4d allocation, inverse_allocation;

  Flight()
      : ch{channel(kMass, -kG, 3.0, 5.0, 0.0625, 1.0, 2.0), channel(kInertia(0), 0.0, 8.0, 0.0375, 0.01, 0.0075, 0.5),
           channel(kInertia(1), 0.0, 8.0, 0.0375, 0.01, 0.0075, 0.5), channel(kInertia(2), 0.0, 5.0, 0.065, 0.0278, 0.013, 1.0)} {
    x(6) = 1.0;
    x.segment<4>(13).setConstant(std::sqrt(kMass * kG / (4.0 * kB)));
    allocation << kB, kB, kB, kB, 0.0, -kArm * kB, 0.0, kArm * kB, kArm * kB, 0.0, -kArm * kB, 0.0, kK, -kK, kK, -kK;
    inverse_allocation = allocation.inverse();
  }

  void tick(double t) {
    // Reference x_d = sin t in all four channels, and a bounded channel disturbance.
    const double s = std::sin(t), c = std::cos(t);
    Eigen::Vector4d load;
    for (int i = 0; i < 4; ++i) load(i) = 0.5 * std::sin((0.5 + 0.6 * i) * t + i);
    // Measurement: Z-Y-X angles and their rates from the body rates (eq. 4).
    const double qw = x(6), qx = x(7), qy = x(8), qz = x(9);
    const double phi = std::atan2(2.0 * (qw * qx + qy * qz), 1.0 - 2.0 * (qx * qx + qy * qy));
    const double theta = std::asin(std::clamp(2.0 * (qw * qy - qz * qx), -1.0, 1.0));
    const double psi = std::atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz));
    const double sphi = std::sin(phi), cphi = std::cos(phi), cth = std::cos(theta), tth = std::tan(theta);
    const Eigen::Vector3d w = x.segment<3>(10);
    const double rates[3] = {w(0) + sphi * tth * w(1) + cphi * tth * w(2), cphi * w(1) - sphi * w(2),
                             (sphi * w(1) + cphi * w(2)) / cth};
    const double angles[3] = {phi, theta, psi};
    Eigen::Vector4d u, e;
    u(0) = step_channel(ch[0], x(2), x(5), s, c, -s);
    e(0) = x(2) - s;
    for (int i = 1; i < 4; ++i) {
      u(i) = step_channel(ch[i], angles[i - 1], rates[i - 1], s, c, -s);
      e(i) = angles[i - 1] - s;
    }
    // Mixer: tilt compensation, allocation, clip, sqrt; the applied inputs back to the channels.
    const double tilt = std::max(cphi * cth, 0.5);
    Eigen::Vector4d U = u;
    U(0) /= tilt;
    const Eigen::Vector4d o2 = (inverse_allocation * U).cwiseMax(0.0).cwiseMin(400.0);
    const Eigen::Vector4d cmd = o2.cwiseSqrt();
    Eigen::Vector4d applied = allocation * o2;
    applied(0) *= tilt;
    for (int i = 0; i < 4; ++i) ch[i].u_applied = applied(i);
    // The cost's sums.
    track += e.cwiseAbs2() * kDt;
    effort += (u - Eigen::Vector4d(kMass * kG, 0.0, 0.0, 0.0)).cwiseAbs2() * kDt;
    chatter += (cmd - last_cmd).cwiseAbs2();
    last_cmd = cmd;
    // RK4 over one period with the command held.
    x.segment<4>(13) = cmd;
    const Vec17 k1 = derivative(x, load);
    const Vec17 k2 = derivative(x + 0.5 * kDt * k1, load);
    const Vec17 k3 = derivative(x + 0.5 * kDt * k2, load);
    const Vec17 k4 = derivative(x + kDt * k3, load);
    x += (kDt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    x.segment<4>(6).normalize();
  }
};

}  // namespace lean

void LeanTick(benchmark::State& state) {
  constexpr long kTicks = 10001;
  double sink = 0.0;
  for (auto _ : state) {
    lean::Flight f;
    for (long k = 0; k < kTicks; ++k) f.tick(static_cast<double>(k) * lean::kDt);
    sink += f.track.sum() + f.effort.sum() + f.chatter.sum();
    benchmark::DoNotOptimize(sink);
  }
  const double ticks = static_cast<double>(kTicks) * static_cast<double>(state.iterations());
  state.counters["ticks_per_s"] = benchmark::Counter(ticks, benchmark::Counter::kIsRate);
}
BENCHMARK(LeanTick)->Unit(benchmark::kMillisecond);

void FirstTouchPage(benchmark::State& state) {
  const auto page = static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
  constexpr std::size_t kPages = 256;
  for (auto _ : state) {
    void* mapped = ::mmap(nullptr, kPages * page, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (mapped == MAP_FAILED) {
      state.SkipWithError("mmap failed");
      break;
    }
    auto* bytes = static_cast<volatile char*>(mapped);
    for (std::size_t i = 0; i < kPages; ++i) bytes[i * page] = 1;
    ::munmap(mapped, kPages * page);
  }
  state.counters["pages_per_s"] =
      benchmark::Counter(static_cast<double>(kPages * state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(FirstTouchPage)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace quadtune
