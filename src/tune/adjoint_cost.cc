// The reverse-mode gradient of a training flight (tune/adjoint_cost.hpp, docs/cost.md §5.3).
//
// A whole flight's tape (about 1830 nodes a tick, 0.44 GB for 10 s at 1 kHz) would live in main
// memory, and writing and reading it back would cost more than the arithmetic. So the flight is
// flown in segments of kSegmentTicks ticks:
//   prologue: theta -> gains -> controller, the plant's first state and the cost's sums, recorded
//     and kept;
//   forward: the flight flown once on copies of them whose every scalar is a constant
//     (core/state_visitor.hpp): nothing is recorded, an operation costs about what a double's does;
//     at each segment's first tick the flight's state is copied (the plant, sensors, commands in
//     flight, the controller with its gains, the cost's running sums);
//   backward: from the last segment to the first, the segment is flown again from its copy, whose
//     scalars are first made the segment's own inputs, its nodes recorded (they fit in the cache)
//     and swept. Its seeds: d(1/2 r^2)/dr = r of the residuals it closes, and the adjoints the later
//     segment found for its inputs, each handed to the same scalar of this segment's end state.
// Segment 0 hands its inputs' adjoints to the prologue's objects, and the prologue is swept last;
// the adjoints of the theta inputs are the gradient.
#include "quadtune/tune/adjoint_cost.hpp"

#include <bit>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>

#include "quadtune/plant/rk4.hpp"
#include "quadtune/tune/flight_cost_impl.hpp"
#include "quadtune/tune/reverse_mode.hpp"

namespace quadtune {
namespace {

using reverse::Var;

// About 59 000 nodes (1.4 MB) a segment: they stay in the cache between recording and sweeping.
// 32 ticks measured 4 % faster than 16 and 8 % faster than 8; 64 the same as 32 (bench_tune).
constexpr long kSegmentTicks = 32;

// Sweeps a tape numbered from 1 with the adjoints of its nodes seeded (adjoint[number], 0 unused).
// Every operand is a node of the same tape (a constant operand is the node itself): a segment
// starts from its own inputs and the prologue from theta, so no number reaches outside
// 1 .. tape.size().
void sweep(const reverse::Tape& tape, std::vector<double>& adjoint) {
  double* const adj = adjoint.data();  // through locals: through `adjoint` the compiler would reload
  const reverse::Node* const nodes = tape.nodes();  // the storage's address after every store
  for (std::size_t n = tape.size(); n-- > 0;) {
    const double w = adj[n + 1];
    const reverse::Node& node = nodes[n];
    adj[node.i0] += node.d0 * w;
    adj[node.i1] += node.d1 * w;
  }
}

// The flight's state, one scalar at a time, always in this order.
void visit_flight(StateVisitor<Var>& v, ClosedLoopState<Var>& loop, QuadrotorController<Var>& controller,
                  flight_cost_detail::WindowSums<Var>& sums) {
  loop.visit_state(v);
  controller.visit_state(v);
  sums.visit_state(v);
}

// Every scalar a constant (node 0), its value kept.
class MakeConstant final : public StateVisitor<Var> {
 public:
  void operator()(Var& x) override { x.i = 0; }
};

// Every scalar a new input of the current tape: consecutive numbers, their values kept as well.
class MakeInput final : public StateVisitor<Var> {
 public:
  void operator()(Var& x) override {
    values.push_back(x.a);
    x = Var::input(x.a);
  }
  std::vector<double> values;
};

// Adds seeds[k] to adjoint[number] of the k-th scalar's node; the scalars' values must be
// `values`, bit for bit: the state the seeds' segment started from.
class SeedAdjoints final : public StateVisitor<Var> {
 public:
  SeedAdjoints(const std::vector<double>& seeds, const std::vector<double>& values, std::vector<double>& adjoint)
      : seeds_(seeds), values_(values), adjoint_(adjoint) {}
  void operator()(Var& x) override {
    if (k_ >= seeds_.size() || std::bit_cast<std::uint64_t>(x.a) != std::bit_cast<std::uint64_t>(values_[k_]))
      throw std::logic_error("reverse-mode gradient: a replayed segment did not end in the state the next one starts from");
    if (x.i >= adjoint_.size())
      throw std::logic_error("reverse-mode gradient: a state scalar's node lies outside its segment");
    if (x.i != 0) adjoint_[x.i] += seeds_[k_];
    ++k_;
  }
  bool used_all() const { return k_ == seeds_.size(); }

 private:
  const std::vector<double>& seeds_;
  const std::vector<double>& values_;
  std::vector<double>& adjoint_;
  std::size_t k_ = 0;
};

// The flight's state at a segment's first tick, every scalar a constant.
struct Checkpoint {
  long k;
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

  // The prologue, kept.
  std::optional<QuadrotorController<Var>> controller;
  std::optional<ClosedLoopState<Var>> loop;
  std::optional<WindowSums<Var>> sums;
  do {
    const reverse::ActiveTape recording(prologue_tape);
    std::vector<Var> theta_var;
    for (int j = 0; j < n; ++j) {
      theta_var.push_back(Var::input(theta[j]));
      theta_numbers[static_cast<std::size_t>(j)] = theta_var.back().i;
    }
    controller.emplace(*ctx.base, space.gains<Var>(ctx.base->gains, theta_var.data()));
    loop.emplace(setup, initial_state(setup).template cast<Var>());
    sums.emplace(ctx, coefficients, flight.residuals);
  } while (!prologue_tape.complete());

  // Forward, on constant copies: a checkpoint at each segment's start.
  std::vector<Checkpoint> checkpoints;
  checkpoints.reserve(static_cast<std::size_t>(problem.timing.ticks() / kSegmentTicks + 2));
  FlightOutcome outcome;
  long saturated_ticks = 0;
  WindowSums<Var>* observed = nullptr;  // the sums the flying flight adds to
  const auto observe = [&](const Tick<Var>& tick) { observed->add(tick, tracking_errors(setup.mode, tick.telemetry)); };
  {
    ClosedLoopState<Var> fwd_loop(*loop);
    QuadrotorController<Var> fwd_controller(*controller);
    WindowSums<Var> fwd_sums(*sums);
    MakeConstant constant;
    visit_flight(constant, fwd_loop, fwd_controller, fwd_sums);
    observed = &fwd_sums;
    // Operations on constants record nothing: a node numbered here has an operand from the
    // prologue, reached through a scalar the flight's visit_state does not give.
    const reverse::ActiveTape guard(segment_tape, false);
    bool flying = true;
    for (long k = 0; flying; ++k) {
      if (k % kSegmentTicks == 0) checkpoints.push_back({k, fwd_loop, fwd_controller, fwd_sums});
      flying = closed_loop_tick(setup, k, fwd_controller, fwd_loop, advance, observe, outcome);
    }
    if (fwd_sums.windows_closed() < ctx.windows()) fwd_sums.close();  // the last, partial window (or the crash)
    saturated_ticks = fwd_sums.saturated_ticks();
    if (reverse::ActiveTape::recorded() != 0)
      throw std::logic_error("reverse-mode gradient: a scalar of the flight's state is missing from its visit_state");
  }
  add_window_terms(coefficients, ctx.windows(), flight);
  add_saturation_and_crash(ctx, coefficients, saturated_ticks, outcome, flight);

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
  std::vector<double> later_adjoints, later_values;  // of the later segment's inputs, in visit order
  std::vector<double> adjoint;  // of the segment's nodes, by number
  std::optional<ClosedLoopState<Var>> seg_loop;
  std::optional<QuadrotorController<Var>> seg_controller;
  std::optional<WindowSums<Var>> seg_sums;
  for (std::size_t j = checkpoints.size(); j-- > 0;) {
    const Checkpoint& c = checkpoints[j];
    MakeInput inputs;
    do {  // again if the tape's storage was too small: it has grown
      seg_loop.emplace(c.loop);
      seg_controller.emplace(c.controller);
      seg_sums.emplace(c.sums);
      observed = &*seg_sums;
      for (Var& r : flight.residuals) r.i = 0;  // a residual this segment closes takes its node
      inputs.values.clear();
      inputs.values.reserve(later_values.size());
      const reverse::ActiveTape recording(segment_tape);  // every segment numbers its nodes from 1
      visit_flight(inputs, *seg_loop, *seg_controller, *seg_sums);
      const long stop = j + 1 < checkpoints.size() ? checkpoints[j + 1].k : std::numeric_limits<long>::max();
      FlightOutcome replay;
      for (long k = c.k; k < stop; ++k) {
        reverse::ActiveTape::check_numbers();
        if (!closed_loop_tick(setup, k, *seg_controller, *seg_loop, advance, observe, replay)) break;
      }
      if (j + 1 == checkpoints.size() && seg_sums->windows_closed() < ctx.windows()) seg_sums->close();
    } while (!segment_tape.complete());
    adjoint.assign(segment_tape.size() + 1, 0.0);
    for (const Var& r : flight.residuals) adjoint[r.i] += r.a;  // r.i = 0 for those it does not close
    if (j + 1 < checkpoints.size()) {
      SeedAdjoints seed(later_adjoints, later_values, adjoint);
      visit_flight(seed, *seg_loop, *seg_controller, *seg_sums);
      if (!seed.used_all())
        throw std::logic_error("reverse-mode gradient: a replayed segment ended with fewer scalars than the next one starts from");
    }
    sweep(segment_tape, adjoint);
    later_adjoints.assign(adjoint.begin() + 1, adjoint.begin() + 1 + static_cast<std::ptrdiff_t>(inputs.values.size()));
    later_values = std::move(inputs.values);
  }

  // The prologue's objects are the state segment 0 started from.
  std::vector<double> prologue_adjoint(prologue_tape.size() + 1, 0.0);
  SeedAdjoints seed(later_adjoints, later_values, prologue_adjoint);
  visit_flight(seed, *loop, *controller, *sums);
  if (!seed.used_all()) throw std::logic_error("reverse-mode gradient: the prologue holds fewer scalars than segment 0");
  sweep(prologue_tape, prologue_adjoint);
  for (int j = 0; j < n; ++j) gradient[static_cast<std::size_t>(j)] = prologue_adjoint[theta_numbers[static_cast<std::size_t>(j)]];
  return out;
}

}  // namespace quadtune
