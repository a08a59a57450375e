// The reverse-mode gradient of a training flight (tune/adjoint_cost.hpp, docs/cost.md §5.3).
//
// A whole flight's tape (about 2160 nodes a tick, 0.5 GB for 10 s at 1 kHz) would live in main
// memory, and writing and reading it back would cost more than the arithmetic. So the flight is
// flown twice, in segments of kSegmentTicks ticks:
//   forward: the prologue (theta -> gains -> controller) is recorded and kept; the ticks are
//     numbered but not kept, and at each segment's first tick the flight's state is copied (the
//     plant, sensors, commands in flight, the controller and the cost's running sums, all in Var:
//     values and node numbers);
//   backward: from the last segment to the first, the segment is flown again from its copy, its
//     nodes recorded (they fit in the cache: the same numbers as the first time, since the same
//     operations run on the same values), and swept. An operand numbered before the segment hands
//     its adjoint on: to the segment before (a dense window), to the prologue (dense), or, rarely,
//     to an older segment (a map).
// The prologue is swept last; the adjoints of the theta inputs are the gradient.
#include "quadtune/tune/adjoint_cost.hpp"

#include <limits>
#include <optional>
#include <stdexcept>
#include <unordered_map>

#include "quadtune/plant/rk4.hpp"
#include "quadtune/tune/flight_cost_impl.hpp"
#include "quadtune/tune/reverse_mode.hpp"

namespace quadtune {
namespace {

using reverse::Var;

// About 34 500 nodes (0.8 MB) a segment: they stay in the cache between recording and sweeping.
// 8 ticks measured 1.4x slower (more copies of the state), 32 the same as 16 (bench_tune).
constexpr long kSegmentTicks = 16;

// The adjoints of the nodes before a segment that its sweep reaches.
class EarlierAdjoints {
 public:
  // prologue: numbers 1 .. prologue_end - 1.
  explicit EarlierAdjoints(std::uint32_t prologue_end) : prologue_(prologue_end, 0.0) {}

  // The window of the segment before this one: numbers first .. end - 1.
  void set_window(std::uint32_t first, std::uint32_t end) {
    window_first_ = first;
    window_.assign(end - first, 0.0);
  }
  void add(std::uint32_t number, double value) {
    if (number >= window_first_) window_[number - window_first_] += value;
    else if (number < prologue_.size()) prologue_[number] += value;
    else older_[number] += value;
  }
  std::vector<double>& window() { return window_; }
  std::vector<double>& prologue() { return prologue_; }
  // Moves the older segments' entries that fall in the window into it.
  void pull_older_into_window(std::uint32_t end) {
    for (auto it = older_.begin(); it != older_.end();) {
      if (it->first >= window_first_ && it->first < end) {
        window_[it->first - window_first_] += it->second;
        it = older_.erase(it);
      } else {
        ++it;
      }
    }
  }

 private:
  std::vector<double> prologue_;
  std::uint32_t window_first_ = 0;
  std::vector<double> window_;
  std::unordered_map<std::uint32_t, double> older_;
};

// Sweeps the tape (numbers tape.first() ..) with the adjoints `local` of its own nodes seeded.
// The nodes and adjoints are reached through locals: through `tape`, the compiler would reload the
// storage's address after every store (the rare call into `earlier` may change the tape).
void sweep(const reverse::Tape& tape, std::vector<double>& local, EarlierAdjoints& earlier) {
  const std::uint32_t first = tape.first();
  double* const adj = local.data();
  const reverse::Node* const nodes = tape.nodes();
  for (std::size_t n = tape.size(); n-- > 0;) {
    const double w = adj[n];
    const reverse::Node& node = nodes[n];
    if (node.i0 >= first) adj[node.i0 - first] += node.d0 * w;
    else earlier.add(node.i0, node.d0 * w);
    if (node.i1 >= first) adj[node.i1 - first] += node.d1 * w;
    else earlier.add(node.i1, node.d1 * w);
  }
}

// The flight's state at a segment's first tick.
struct Checkpoint {
  long k;
  std::uint32_t first_number;
  ClosedLoopState<Var> loop;
  QuadrotorController<Var> controller;
  flight_cost_detail::WindowSums<Var> sums;
};

}  // namespace

FlightCost<double> flight_cost_with_gradient(const CostContext& ctx, const Scenario& scenario, const SearchSpace& space,
                                             const double* theta, std::vector<double>& gradient) {
  using namespace flight_cost_detail;
  static thread_local reverse::Tape prologue_tape, segment_tape;  // kept between flights: no reallocation
  const Problem& problem = *ctx.problem;
  const PlantModel plant = scenario.true_plant(PlantModel::from_airframe(problem.airframe));
  const ClosedLoopSetup setup{&plant, &scenario, problem.reference.get(), ctx.base->mode, problem.timing,
                              problem.limits, problem.start};
  const int substeps = problem.integrator.rk4_substeps;
  const ResidualCoefficients coefficients = residual_coefficients(ctx);
  const auto advance = [&](PlantState<Var>& x, const PlantInput<Var>& u, double, double h, const PlantModel& tick_plant) {
    rk4_advance(tick_plant, x, u, h, substeps);
  };
  const int n = space.size();
  std::vector<std::uint32_t> theta_numbers(static_cast<std::size_t>(n));
  FlightCost<Var> flight;
  flight.residuals.assign(static_cast<std::size_t>(ctx.residual_count()), Var(0.0));

  // Forward: the prologue, kept.
  std::optional<QuadrotorController<Var>> controller;
  std::optional<ClosedLoopState<Var>> loop;
  std::optional<WindowSums<Var>> sums;
  {
    const reverse::ActiveTape recording(prologue_tape, 1);
    std::vector<Var> theta_var;
    for (int j = 0; j < n; ++j) {
      theta_var.push_back(Var::input(theta[j]));
      theta_numbers[static_cast<std::size_t>(j)] = theta_var.back().i;
    }
    controller.emplace(*ctx.base, space.gains<Var>(ctx.base->gains, theta_var.data()));
    loop.emplace(setup, initial_state(setup).template cast<Var>());
    sums.emplace(ctx, coefficients, flight.residuals);
  }
  const std::uint32_t prologue_end = prologue_tape.first() + static_cast<std::uint32_t>(prologue_tape.size());

  // Forward: the ticks, numbered, not kept; a checkpoint at each segment's start.
  std::vector<Checkpoint> checkpoints;
  checkpoints.reserve(static_cast<std::size_t>(problem.timing.ticks() / kSegmentTicks + 2));
  FlightOutcome outcome;
  std::uint32_t flight_end = 0;
  const auto observe = [&](const Tick<Var>& tick) { sums->add(tick, tracking_errors(setup.mode, tick.telemetry)); };
  {
    const reverse::ActiveTape numbering(segment_tape, prologue_end, false);
    bool flying = true;
    for (long k = 0; flying; ++k) {
      if (k % kSegmentTicks == 0) checkpoints.push_back({k, reverse::recorder.count, *loop, *controller, *sums});
      flying = closed_loop_tick(setup, k, *controller, *loop, advance, observe, outcome);
    }
    if (sums->windows_closed() < ctx.windows()) sums->close();  // the last, partial window (or the crash)
    flight_end = reverse::recorder.count;
  }
  add_window_terms(coefficients, ctx.windows(), flight);
  add_saturation_and_crash(ctx, coefficients, sums->saturated_ticks(), outcome, flight);

  FlightCost<double> out;
  out.terms = flight.terms;
  out.means = flight.means;
  out.crashed = flight.crashed;
  out.crash_time_s = flight.crash_time_s;
  out.residuals.resize(flight.residuals.size());
  for (std::size_t i = 0; i < flight.residuals.size(); ++i) out.residuals[i] = flight.residuals[i].a;
  gradient.assign(static_cast<std::size_t>(n), 0.0);
  if (outcome.crashed) return out;  // a crashed flight gives no gradient (TuningCost::scenario_residuals)

  // Backward, segment by segment.
  EarlierAdjoints earlier(prologue_end);
  std::vector<double> local;
  for (std::size_t j = checkpoints.size(); j-- > 0;) {
    const Checkpoint& c = checkpoints[j];
    const std::uint32_t end = j + 1 < checkpoints.size() ? checkpoints[j + 1].first_number : flight_end;
    loop.emplace(c.loop);
    controller.emplace(c.controller);
    sums.emplace(c.sums);
    {
      const reverse::ActiveTape recording(segment_tape, c.first_number);
      const long stop = j + 1 < checkpoints.size() ? checkpoints[j + 1].k : std::numeric_limits<long>::max();
      FlightOutcome replay;
      for (long k = c.k; k < stop; ++k)
        if (!closed_loop_tick(setup, k, *controller, *loop, advance, observe, replay)) break;
      if (j + 1 == checkpoints.size() && sums->windows_closed() < ctx.windows()) sums->close();
      if (reverse::recorder.count != end)
        throw std::logic_error("reverse-mode gradient: a replayed segment numbered its operations differently");
    }
    // This segment's adjoints: handed on by the later segment, plus d(1/2 r^2)/dr = r of its residuals.
    local.swap(earlier.window());
    local.resize(end - c.first_number, 0.0);
    earlier.set_window(j > 0 ? checkpoints[j - 1].first_number : prologue_end, c.first_number);
    for (const Var& r : flight.residuals)
      if (r.i >= c.first_number && r.i < end) local[r.i - c.first_number] += r.a;
    sweep(segment_tape, local, earlier);
    earlier.pull_older_into_window(c.first_number);
  }

  const std::vector<double>& prologue = earlier.prologue();  // numbers 0 .. prologue_end - 1
  std::vector<double> local_prologue(prologue.begin() + 1, prologue.end());
  sweep(prologue_tape, local_prologue, earlier);
  for (int j = 0; j < n; ++j)
    gradient[static_cast<std::size_t>(j)] = local_prologue[theta_numbers[static_cast<std::size_t>(j)] - 1];
  return out;
}

}  // namespace quadtune
