// The reverse-mode gradient of a training flight (tune/adjoint_cost.hpp, docs/cost.md §5.3).
//
// A whole flight's tape (about 990 slots a tick, 0.24 GB for 10 s at 1 kHz) would live in main
// memory, and writing and reading it back would cost more than the arithmetic. So the flight is
// flown in segments of kSegmentTicks ticks:
//   prologue: theta -> gains -> controller, the plant's first state and the cost's sums, recorded
//     and kept;
//   forward: the flight flown once in double, as the plain cost flies it (flight_cost_impl.hpp:
//     the same operations, so the cost returned is that cost, bit for bit); at each segment's first
//     tick its state is kept, the scalars (StateVisitor<double>) and the rest (PlainStateVisitor,
//     core/state_visitor.hpp);
//   backward: from the last segment to the first, the prologue's objects are copied and given the
//     segment's kept state, the rest first, then the scalars, each made an input of the segment;
//     the segment is flown again in reverse::Var, its nodes recorded (they fit in the cache) and
//     swept. Its seeds: d(1/2 r^2)/dr = r of the residuals it closes, and the adjoints the later
//     segment found for its inputs, each handed to the same scalar of this segment's end state.
// Segment 0 hands its inputs' adjoints to the prologue's objects, and the prologue is swept last;
// the adjoints of the theta inputs are the gradient. A segment numbers its nodes after the
// prologue's: an operand numbered within the prologue is a scalar that visit_state does not give,
// which would start each segment from the prologue's value, and it throws.
#include "quadtune/tune/adjoint_cost.hpp"

#include <algorithm>
#include <cstring>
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

// About 32 000 slots (0.76 MB) a segment: they stay in the cache between recording and sweeping.
// 32 ticks measured 4 % faster than 16 and 8 % faster than 8; 64 the same as 32 (bench_tune, with
// 1 830 nodes a tick).
constexpr long kSegmentTicks = 32;

// adjoint, n zeros. As a memset: vector::assign, left out of line, filled them one by one here
// (a tenth of the backward pass's time).
void zero_adjoints(std::vector<double>& adjoint, std::size_t n) {
  adjoint.resize(n);
  std::memset(adjoint.data(), 0, n * sizeof(double));
}

// Whether segment `segment` of `segments` has its operands checked: the flight's first and last
// (a scalar that visit_state leaves out is mostly used there too: the state is what a tick reads of
// the ticks before), or every one.
bool check_operands(OperandCheck check, std::size_t segment, std::size_t segments) {
  return check == OperandCheck::every_segment || segment == 0 || segment + 1 == segments;
}

// The flight's state, one scalar at a time, always in this order, and the rest of it.
template <typename T>
void visit_flight(StateVisitor<T>& v, ClosedLoopState<T>& loop, QuadrotorController<T>& controller,
                  flight_cost_detail::WindowSums<T>& sums) {
  loop.visit_state(v);
  controller.visit_state(v);
  sums.visit_state(v);
}
template <typename T>
void visit_flight_plain(PlainStateVisitor& v, ClosedLoopState<T>& loop, QuadrotorController<T>& controller,
                        flight_cost_detail::WindowSums<T>& sums) {
  loop.visit_plain_state(v);
  controller.visit_plain_state(v);
  sums.visit_plain_state(v);
}

// The flight's state at a segment's first tick.
struct Checkpoint {
  long k;
  std::vector<double> scalars;
  std::vector<long> longs;     // the rest: its longs, and its doubles, in visit order
  std::vector<double> doubles;
};

class KeepScalars final : public StateVisitor<double> {
 public:
  explicit KeepScalars(std::vector<double>& out) : out_(out) {}
  void operator()(double& x) override { out_.push_back(x); }

 private:
  std::vector<double>& out_;
};

class KeepPlain final : public PlainStateVisitor {
 public:
  explicit KeepPlain(Checkpoint& c) : c_(c) {}
  void operator()(long& x) override { c_.longs.push_back(x); }
  void operator()(double& x) override { c_.doubles.push_back(x); }

 private:
  Checkpoint& c_;
};

class RestorePlain final : public PlainStateVisitor {
 public:
  explicit RestorePlain(const Checkpoint& c) : c_(c) {}
  void operator()(long& x) override {
    if (longs_ >= c_.longs.size()) throw std::logic_error("reverse-mode gradient: the flight's state does not fit its checkpoint");
    x = c_.longs[longs_++];
  }
  void operator()(double& x) override {
    if (doubles_ >= c_.doubles.size()) throw std::logic_error("reverse-mode gradient: the flight's state does not fit its checkpoint");
    x = c_.doubles[doubles_++];
  }
  bool used_all() const { return longs_ == c_.longs.size() && doubles_ == c_.doubles.size(); }

 private:
  const Checkpoint& c_;
  std::size_t longs_ = 0, doubles_ = 0;
};

// Every scalar a new input of the current tape, with the checkpoint's value: consecutive numbers.
class MakeInputs final : public StateVisitor<Var> {
 public:
  explicit MakeInputs(const std::vector<double>& values) : values_(values) {}
  void operator()(Var& x) override {
    if (k_ >= values_.size()) throw std::logic_error("reverse-mode gradient: the flight's state does not fit its checkpoint");
    x = Var::input(values_[k_++]);
  }
  bool used_all() const { return k_ == values_.size(); }

 private:
  const std::vector<double>& values_;
  std::size_t k_ = 0;
};

// Adds seeds[k] to adjoint[number] of the k-th scalar's node, a node of the tape numbered from
// `first` (or a constant).
class SeedAdjoints final : public StateVisitor<Var> {
 public:
  SeedAdjoints(const std::vector<double>& seeds, std::vector<double>& adjoint, std::uint32_t first)
      : seeds_(seeds), adjoint_(adjoint), first_(first) {}
  void operator()(Var& x) override {
    if (k_ >= seeds_.size())
      throw std::logic_error("reverse-mode gradient: a replayed segment ended with more scalars than the next one starts from");
    if (x.i >= adjoint_.size() || (x.i != 0 && x.i < first_))
      throw std::logic_error("reverse-mode gradient: a state scalar's node lies outside its segment");
    if (x.i != 0) adjoint_[x.i] += seeds_[k_];
    ++k_;
  }
  bool used_all() const { return k_ == seeds_.size(); }

 private:
  const std::vector<double>& seeds_;
  std::vector<double>& adjoint_;
  std::uint32_t first_;
  std::size_t k_ = 0;
};

}  // namespace

FlightCost<double> flight_cost_with_gradient(const CostContext& ctx, const Scenario& scenario, const SearchSpace& space,
                                             const double* theta, std::vector<double>& gradient, OperandCheck check) {
  using namespace flight_cost_detail;
  static thread_local reverse::Tape prologue_tape, segment_tape;  // kept between flights: no reallocation
  const Problem& problem = *ctx.problem;
  const PlantModel plant = scenario.true_plant(PlantModel::from_airframe(problem.airframe));
  const ClosedLoopSetup setup{&plant, &scenario, problem.reference.get(), ctx.base->mode, problem.timing,
                              problem.limits, problem.start};
  const int substeps = problem.integrator.rk4_substeps;
  const ResidualCoefficients coefficients = residual_coefficients(ctx);
  const auto advance = [&]<typename T>(PlantState<T>& x, const PlantInput<T>& u, double, double h,
                                       const PlantModel& tick_plant) { rk4_advance(tick_plant, x, u, h, substeps); };
  const int n = space.size();

  // Forward, in double: a checkpoint at each segment's start.
  FlightCost<double> out;
  out.residuals.assign(static_cast<std::size_t>(ctx.residual_count()), 0.0);
  std::vector<Checkpoint> checkpoints;
  checkpoints.reserve(static_cast<std::size_t>(problem.timing.ticks() / kSegmentTicks + 2));
  FlightOutcome outcome;
  {
    QuadrotorController<double> controller(*ctx.base, space.gains<double>(ctx.base->gains, theta));
    ClosedLoopState<double> loop(setup, initial_state(setup));
    WindowSums<double> sums(ctx, coefficients, out.residuals);
    const auto observe = [&](const Tick<double>& tick) { sums.add(tick, tracking_errors(setup.mode, tick.telemetry)); };
    bool flying = true;
    for (long k = 0; flying; ++k) {
      if (k % kSegmentTicks == 0) {
        Checkpoint& c = checkpoints.emplace_back();
        c.k = k;
        KeepScalars scalars(c.scalars);
        visit_flight(scalars, loop, controller, sums);
        KeepPlain plain(c);
        visit_flight_plain(plain, loop, controller, sums);
      }
      flying = closed_loop_tick(setup, k, controller, loop, advance, observe, outcome);
    }
    if (sums.windows_closed() < ctx.windows()) sums.close();  // the last, partial window (or the crash)
    add_window_terms(coefficients, ctx.windows(), out);
    add_saturation_and_crash(ctx, coefficients, sums.saturated_ticks(), outcome, out);
  }
  gradient.assign(static_cast<std::size_t>(n), 0.0);
  if (outcome.crashed) return out;  // a crashed flight gives no gradient (TuningCost::scenario_residuals)

  // The prologue, kept.
  std::vector<std::uint32_t> theta_numbers(static_cast<std::size_t>(n));
  std::vector<Var> residuals(out.residuals.size(), Var(0.0));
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
    sums.emplace(ctx, coefficients, residuals);
  } while (!prologue_tape.complete());
  // The segments number their nodes after the prologue's.
  const std::uint32_t segment_first = static_cast<std::uint32_t>(prologue_tape.size() + 1);

  // Backward, segment by segment.
  WindowSums<Var>* observed = nullptr;  // the sums the flying flight adds to
  const auto observe = [&](const Tick<Var>& tick) { observed->add(tick, tracking_errors(setup.mode, tick.telemetry)); };
  std::vector<double> later_adjoints;  // of the later segment's inputs, in visit order
  std::vector<double> adjoint;  // of the segment's nodes, by number
  std::optional<ClosedLoopState<Var>> seg_loop;
  std::optional<QuadrotorController<Var>> seg_controller;
  std::optional<WindowSums<Var>> seg_sums;
  for (std::size_t j = checkpoints.size(); j-- > 0;) {
    const Checkpoint& c = checkpoints[j];
    do {  // again if the tape's storage was too small: it has grown
      seg_loop.emplace(*loop);
      seg_controller.emplace(*controller);
      seg_sums.emplace(*sums);
      observed = &*seg_sums;
      for (Var& r : residuals) r.i = 0;  // a residual this segment closes takes its node
      RestorePlain plain(c);
      visit_flight_plain(plain, *seg_loop, *seg_controller, *seg_sums);
      const reverse::ActiveTape recording(segment_tape, segment_first);
      MakeInputs inputs(c.scalars);
      visit_flight(inputs, *seg_loop, *seg_controller, *seg_sums);
      if (!plain.used_all() || !inputs.used_all())
        throw std::logic_error("reverse-mode gradient: the flight's state does not fit its checkpoint");
      const long stop = j + 1 < checkpoints.size() ? checkpoints[j + 1].k : std::numeric_limits<long>::max();
      FlightOutcome replay;
      for (long k = c.k; k < stop; ++k) {
        reverse::ActiveTape::check_numbers();
        if (!closed_loop_tick(setup, k, *seg_controller, *seg_loop, advance, observe, replay)) break;
      }
      if (j + 1 == checkpoints.size() && seg_sums->windows_closed() < ctx.windows()) seg_sums->close();
    } while (!segment_tape.complete());
    zero_adjoints(adjoint, segment_first + segment_tape.size());
    for (const Var& r : residuals)  // r.i = 0 for those it does not close: no chain of updates of adjoint[0]
      if (r.i != 0) adjoint[r.i] += r.a;
    if (j + 1 < checkpoints.size()) {
      SeedAdjoints seed(later_adjoints, adjoint, segment_first);
      visit_flight(seed, *seg_loop, *seg_controller, *seg_sums);
      if (!seed.used_all())
        throw std::logic_error("reverse-mode gradient: a replayed segment ended with fewer scalars than the next one starts from");
    }
    if (!check_operands(check, j, checkpoints.size())) reverse::sweep(segment_tape, adjoint.data());
    else if (reverse::sweep<true>(segment_tape, adjoint.data()) < segment_first)
      throw std::logic_error("reverse-mode gradient: a scalar of the flight's state is missing from its visit_state");
    later_adjoints.assign(adjoint.begin() + segment_first,
                          adjoint.begin() + segment_first + static_cast<std::ptrdiff_t>(c.scalars.size()));
  }

  // The prologue's objects are the state segment 0 started from.
  std::vector<double> prologue_adjoint(prologue_tape.size() + 1, 0.0);
  SeedAdjoints seed(later_adjoints, prologue_adjoint, 1);
  visit_flight(seed, *loop, *controller, *sums);
  if (!seed.used_all()) throw std::logic_error("reverse-mode gradient: the prologue holds fewer scalars than segment 0");
  reverse::sweep(prologue_tape, prologue_adjoint.data());
  for (int j = 0; j < n; ++j) gradient[static_cast<std::size_t>(j)] = prologue_adjoint[theta_numbers[static_cast<std::size_t>(j)]];
  return out;
}

}  // namespace quadtune
