#pragma once
// Reverse-mode (adjoint) automatic differentiation for the training flight (docs/cost.md §5.3).
// A reverse::Var is a value and the number of the tape node that made it. Every operation on an
// active Var appends one node to the thread's tape: its value's partial derivatives with respect
// to its operands, two a slot (a node of more takes continuation slots before its own, below). A
// backward sweep over the nodes then gives the derivative of one scalar
// (the cost J) with respect to every input at once, however many gains there are
// (tune/adjoint_cost.cc flies and sweeps a flight in segments). Number 0 stands for every
// constant: operations on constants only are not recorded, and x + c or x - c (c a constant) is
// x's own node, as the tape holds partial derivatives, not values.
//
// Kernels of the flight are recorded whole (at the end of this file), in fewer nodes: the tick of
// the default problem takes 835 slots instead of 1 834 (docs/cost.md §5.3).
//
// Each operation computes its value as double does (a/b is a/b, not a * (1/b) as in ceres::Jet);
// derivatives follow Jet's rules, but isfinite looks at the value only (a Jet also checks its
// derivative part, which a forward pass does not know yet).
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "quadtune/core/passive_scalar.hpp"
#include "quadtune/core/smooth.hpp"
#include "quadtune/plant/quadrotor_dynamics.hpp"
#include "quadtune/plant/quadrotor_state.hpp"
#include "quadtune/runtime/channel_law.hpp"

namespace quadtune::reverse {

struct Node {
  double d0, d1;        // partials with respect to the operands
  std::uint32_t i0, i1;  // the operands' nodes; i1's top bit marks a continuation (below)
};

// A node of more than two operands is recorded as its continuations, then itself, in consecutive
// slots: a continuation holds two more of the operands, and i1's top bit marks it. The sweep gives a
// continuation the adjoint of the node after it; nothing refers to a continuation's own number.
inline constexpr std::uint32_t kContinuation = std::uint32_t{1} << 31;

class Tape;

// Where this thread records (set by ActiveTape): the next free node, the end of the storage, the
// next node's number. A node beyond the storage goes to `spill` and is lost, but numbered: the
// tape then knows it is incomplete, and its recording is flown again on larger storage
// (tune/adjoint_cost.cc). So recording never calls out of the operation, which would make the
// compiler keep every value in memory around each one. Operations on active Vars need an active
// tape.
struct Recorder {
  Node* next = nullptr;
  Node* end = nullptr;
  std::uint32_t count = 0;
  Node spill{};
};
inline constinit thread_local Recorder recorder{};

// The nodes numbered first_number() .. first_number() + size() - 1, in order (0 stands for the
// constants).
class Tape {
 public:
  std::size_t size() const { return size_; }
  std::uint32_t first_number() const { return first_; }
  const Node& operator[](std::size_t local) const { return nodes_[local]; }  // number local + first_number()
  const Node* nodes() const { return nodes_.data(); }
  // Whether every node recorded was kept: if not, the next recording on the tape gets storage
  // for them all, and the same recording flown again completes it.
  bool complete() const { return size_ <= kept_; }

 private:
  friend class ActiveTape;
  static constexpr std::size_t kMaxNodes = kContinuation - 2;  // numbers below the continuation bit
  std::vector<Node> nodes_;  // the storage: its size is the capacity
  std::size_t size_ = 0, kept_ = 0;
  std::uint32_t first_ = 1;
};

// Records on `tape` while in scope, numbering its nodes from `first_number` (1 unless numbers
// below are to mean something else: tune/adjoint_cost.cc numbers a segment after the prologue).
class ActiveTape {
 public:
  explicit ActiveTape(Tape& tape, std::uint32_t first_number = 1) : tape_(tape), previous_(recorder) {
    // Room for the last recording and half as much again: a segment a little longer than the
    // longest so far does not have to be flown twice.
    if (tape.nodes_.size() < std::max<std::size_t>(tape.size_, std::size_t{1} << 16))
      tape.nodes_.resize(std::max<std::size_t>(tape.size_ + tape.size_ / 2, std::size_t{1} << 16));
    Node* const storage = tape.nodes_.data();
    tape.first_ = first_number;
    recorder = Recorder{storage, storage + tape.nodes_.size(), first_number, Node{}};
  }
  ~ActiveTape() {
    tape_.size_ = recorder.count - tape_.first_;
    tape_.kept_ = static_cast<std::size_t>(recorder.next - tape_.nodes_.data());
    recorder = previous_;
  }
  ActiveTape(const ActiveTape&) = delete;
  ActiveTape& operator=(const ActiveTape&) = delete;
  // The numbers given so far (those below the tape's first number included).
  static std::size_t recorded() { return recorder.count - 1; }
  // Throws when the numbers are about to run out (2e9 nodes); called between ticks.
  static void check_numbers() {
    if (recorded() > Tape::kMaxNodes - (std::size_t{1} << 24))
      throw std::length_error("reverse-mode gradient: a segment of the flight takes more than 2e9 operations");
  }

 private:
  Tape& tape_;
  Recorder previous_;
};

// Appends a node, or with `flag` kContinuation a continuation. An operand that is a constant (or
// absent) points that slot at the slot itself: the sweep adds to an adjoint it has already used
// (or, in a continuation, one nothing reads), and no two nodes' updates wait on one slot.
[[gnu::always_inline]] inline std::uint32_t record(std::uint32_t i0, double d0, std::uint32_t i1, double d1,
                                                   std::uint32_t flag = 0) {
  Recorder& r = recorder;
  const std::uint32_t self = r.count++;
  Node* slot = r.next;
  if (slot != r.end) r.next = slot + 1;
  else slot = &r.spill;
  *slot = Node{d0, d1, i0 != 0 ? i0 : self, (i1 != 0 ? i1 : self) | flag};
  return self;
}

// An operand of a node: its number and the node's partial derivative with respect to it.
struct Operand {
  std::uint32_t i;
  double d;
};

// A node of the m >= 1 operands operand(0) .. operand(m - 1): (m - 1) / 2 continuations, then the
// node itself, whose number it returns.
template <typename OperandAt>
[[gnu::always_inline]] inline std::uint32_t record_operands(int m, const OperandAt& operand) {
  int k = 0;
  for (; m - k > 2; k += 2) {
    const Operand a = operand(k), b = operand(k + 1);
    record(a.i, a.d, b.i, b.d, kContinuation);
  }
  const Operand a = operand(k);
  if (m - k == 1) return record(a.i, a.d, 0, 0.0);
  const Operand b = operand(k + 1);
  return record(a.i, a.d, b.i, b.d);
}

// The operands of a node, at most N, the constants among them left out: a constant takes a place in
// a slot and adds nothing to the sweep.
template <int N>
class ActiveOperands {
 public:
  [[gnu::always_inline]] void add(std::uint32_t i, double d) {
    if (i != 0) operands_[static_cast<std::size_t>(count_++)] = Operand{i, d};
  }
  // The node of the operands added, or 0 (a constant) if none was active.
  [[gnu::always_inline]] std::uint32_t record_node() const {
    if (count_ == 0) return 0;
    return record_operands(count_, [&](int k) { return operands_[static_cast<std::size_t>(k)]; });
  }

 private:
  std::array<Operand, N> operands_;
  int count_ = 0;
};

// Sweeps `tape` backward: each node, from the last, adds its adjoint times its partials to its
// operands' adjoints (adjoint[number], numbers below the tape's first included, seeded before).
// With FindLowest, returns the lowest operand's number (tune/adjoint_cost.cc checks with it that a
// segment uses no node from before its tape); finding it costs about 6 % of a gradient.
template <bool FindLowest = false>
std::uint32_t sweep(const Tape& tape, double* adjoint) {
  const Node* const nodes = tape.nodes();  // through locals: through `tape` the compiler would reload
  const std::size_t first = tape.first_number();  // them after every store
  std::uint32_t lowest = std::numeric_limits<std::uint32_t>::max();
  double w = 0.0;
  for (std::size_t n = tape.size(); n-- > 0;) {
    const Node& node = nodes[n];
    if ((node.i1 & kContinuation) == 0) w = adjoint[first + n];  // a continuation keeps its node's
    const std::uint32_t i1 = node.i1 & ~kContinuation;
    adjoint[node.i0] += node.d0 * w;
    adjoint[i1] += node.d1 * w;
    if constexpr (FindLowest) lowest = std::min(lowest, std::min(node.i0, i1));
  }
  return lowest;
}

class Var {
 public:
  double a = 0.0;        // the value (named as ceres::Jet's)
  std::uint32_t i = 0;   // its node; 0 for a constant

  Var() = default;
  explicit Var(double value) : a(value) {}
  // A new independent input on the current tape.
  static Var input(double value) {
    Var v(value);
    v.i = record(0, 0.0, 0, 0.0);
    return v;
  }
  [[gnu::always_inline]] static Var unary(double value, const Var& x, double dx) {
    Var v(value);
    if (x.i != 0) v.i = record(x.i, dx, 0, 0.0);
    return v;
  }
  // x + c (or c + x) differs from x by a constant: it is x's node, as the tape keeps partials, not
  // values. dy is +1 for a sum, -1 for a difference.
  [[gnu::always_inline]] static Var sum(double value, const Var& x, const Var& y, double dy) {
    Var v(value);
    if (y.i == 0) v.i = x.i;
    else if (x.i == 0 && dy == 1.0) v.i = y.i;
    else v.i = record(x.i, 1.0, y.i, dy);
    return v;
  }
  [[gnu::always_inline]] static Var binary(double value, const Var& x, double dx, const Var& y, double dy) {
    Var v(value);
    if ((x.i | y.i) != 0) v.i = record(x.i, dx, y.i, dy);
    return v;
  }

  [[gnu::always_inline]] Var& operator+=(const Var& y) { return *this = *this + y; }
  [[gnu::always_inline]] Var& operator-=(const Var& y) { return *this = *this - y; }
  [[gnu::always_inline]] Var& operator*=(const Var& y) { return *this = *this * y; }
  [[gnu::always_inline]] Var& operator/=(const Var& y) { return *this = *this / y; }
  [[gnu::always_inline]] Var& operator+=(double y) { return *this = *this + y; }
  [[gnu::always_inline]] Var& operator-=(double y) { return *this = *this - y; }
  [[gnu::always_inline]] Var& operator*=(double y) { return *this = *this * y; }
  [[gnu::always_inline]] Var& operator/=(double y) { return *this = *this / y; }

  [[gnu::always_inline]] friend Var operator+(const Var& x) { return x; }
  [[gnu::always_inline]] friend Var operator-(const Var& x) { return unary(-x.a, x, -1.0); }
  [[gnu::always_inline]] friend Var operator+(const Var& x, const Var& y) { return sum(x.a + y.a, x, y, 1.0); }
  [[gnu::always_inline]] friend Var operator-(const Var& x, const Var& y) { return sum(x.a - y.a, x, y, -1.0); }
  [[gnu::always_inline]] friend Var operator*(const Var& x, const Var& y) { return binary(x.a * y.a, x, y.a, y, x.a); }
  [[gnu::always_inline]] friend Var operator/(const Var& x, const Var& y) {
    const double q = x.a / y.a, inv = 1.0 / y.a;
    return binary(q, x, inv, y, -q * inv);
  }
  [[gnu::always_inline]] friend Var operator+(const Var& x, double y) { return sum(x.a + y, x, Var(), 1.0); }
  [[gnu::always_inline]] friend Var operator+(double x, const Var& y) { return sum(x + y.a, Var(), y, 1.0); }
  [[gnu::always_inline]] friend Var operator-(const Var& x, double y) { return sum(x.a - y, x, Var(), -1.0); }
  [[gnu::always_inline]] friend Var operator-(double x, const Var& y) { return unary(x - y.a, y, -1.0); }
  [[gnu::always_inline]] friend Var operator*(const Var& x, double y) { return unary(x.a * y, x, y); }
  [[gnu::always_inline]] friend Var operator*(double x, const Var& y) { return unary(x * y.a, y, x); }
  [[gnu::always_inline]] friend Var operator/(const Var& x, double y) { return unary(x.a / y, x, 1.0 / y); }
  [[gnu::always_inline]] friend Var operator/(double x, const Var& y) {
    const double q = x / y.a;
    return unary(q, y, -q / y.a);
  }

  friend bool operator<(const Var& x, const Var& y) { return x.a < y.a; }
  friend bool operator>(const Var& x, const Var& y) { return x.a > y.a; }
  friend bool operator<=(const Var& x, const Var& y) { return x.a <= y.a; }
  friend bool operator>=(const Var& x, const Var& y) { return x.a >= y.a; }
  friend bool operator==(const Var& x, const Var& y) { return x.a == y.a; }
  friend bool operator!=(const Var& x, const Var& y) { return x.a != y.a; }
  friend bool operator<(const Var& x, double y) { return x.a < y; }
  friend bool operator>(const Var& x, double y) { return x.a > y; }
  friend bool operator<=(const Var& x, double y) { return x.a <= y; }
  friend bool operator>=(const Var& x, double y) { return x.a >= y; }
  friend bool operator<(double x, const Var& y) { return x < y.a; }
  friend bool operator>(double x, const Var& y) { return x > y.a; }
};

// The elementary functions the flight uses, with ceres::Jet's derivatives.
[[gnu::always_inline]] inline Var sqrt(const Var& x) {
  const double s = std::sqrt(x.a);
  return Var::unary(s, x, 0.5 / s);
}
[[gnu::always_inline]] inline Var exp(const Var& x) {
  const double e = std::exp(x.a);
  return Var::unary(e, x, e);
}
[[gnu::always_inline]] inline Var log(const Var& x) { return Var::unary(std::log(x.a), x, 1.0 / x.a); }
[[gnu::always_inline]] inline Var sin(const Var& x) { return Var::unary(std::sin(x.a), x, std::cos(x.a)); }
[[gnu::always_inline]] inline Var cos(const Var& x) { return Var::unary(std::cos(x.a), x, -std::sin(x.a)); }
[[gnu::always_inline]] inline Var tan(const Var& x) {
  const double t = std::tan(x.a);
  return Var::unary(t, x, 1.0 + t * t);
}
[[gnu::always_inline]] inline Var asin(const Var& x) { return Var::unary(std::asin(x.a), x, 1.0 / std::sqrt(1.0 - x.a * x.a)); }
[[gnu::always_inline]] inline Var tanh(const Var& x) {
  const double t = std::tanh(x.a);
  return Var::unary(t, x, 1.0 - t * t);
}
[[gnu::always_inline]] inline Var atan2(const Var& y, const Var& x) {
  const double r2 = x.a * x.a + y.a * y.a;
  return Var::binary(std::atan2(y.a, x.a), y, x.a / r2, x, -y.a / r2);
}
[[gnu::always_inline]] inline Var abs(const Var& x) { return x.a < 0.0 ? -x : x; }
[[gnu::always_inline]] inline Var floor(const Var& x) { return Var(std::floor(x.a)); }
[[gnu::always_inline]] inline Var ceil(const Var& x) { return Var(std::ceil(x.a)); }
inline bool isfinite(const Var& x) { return std::isfinite(x.a); }
inline bool isnan(const Var& x) { return std::isnan(x.a); }

}  // namespace quadtune::reverse

namespace quadtune {
template <>
struct PassiveScalar<reverse::Var> {  // constants stay double (core/passive_scalar.hpp)
  using type = double;
};
}  // namespace quadtune

namespace Eigen {
template <>
struct NumTraits<quadtune::reverse::Var> : NumTraits<double> {
  using Real = quadtune::reverse::Var;
  using NonInteger = quadtune::reverse::Var;
  using Nested = quadtune::reverse::Var;
  using Literal = quadtune::reverse::Var;
  static Real dummy_precision() { return Real(1e-12); }
  static Real epsilon() { return Real(std::numeric_limits<double>::epsilon()); }
  static Real highest() { return Real(std::numeric_limits<double>::max()); }
  static Real lowest() { return Real(-std::numeric_limits<double>::max()); }
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    ReadCost = 1,
    AddCost = 1,
    MulCost = 3,
    HasFloatingPoint = 1,
    RequireInitialization = 1
  };
};
template <typename BinaryOp>
struct ScalarBinaryOpTraits<quadtune::reverse::Var, double, BinaryOp> {
  using ReturnType = quadtune::reverse::Var;
};
template <typename BinaryOp>
struct ScalarBinaryOpTraits<double, quadtune::reverse::Var, BinaryOp> {
  using ReturnType = quadtune::reverse::Var;
};
}  // namespace Eigen

namespace quadtune::reverse {

// Kernels of the flight, the same values as the generic code computes, in the same order (but
// rk4_slope: the double plant's), recorded in fewer nodes (docs/cost.md §5.3). Those of the RBF estimator (runtime/channel_law.hpp)
// and of the RK4 step (plant/rk4.hpp) are found there by argument-dependent lookup; the rotation is
// a specialisation of plant/quadrotor_state.hpp's template.

// The Var of `value` whose node has the active ones among `operands` (a constant if none is).
template <std::size_t N>
[[gnu::always_inline]] inline Var node_of(double value, const std::array<Operand, N>& operands) {
  ActiveOperands<static_cast<int>(N)> active;
  for (const Operand& o : operands) active.add(o.i, o.d);
  Var out(value);
  out.i = active.record_node();
  return out;
}

// The value of ||v||^2 summed in index order, as Eigen sums the squares of a vector of Vars.
inline double squared_norm_value(const NeuronVector<Var>& v) {
  const Eigen::Index n = v.size();
  if (n == 0) return 0.0;
  double sum = v(0).a * v(0).a;
  for (Eigen::Index k = 1; k < n; ++k) sum = sum + v(k).a * v(k).a;
  return sum;
}

// ||v||^2: one node of the n neurons (partials 2 v_k), instead of a product and a sum a neuron.
inline Var squared_norm(const NeuronVector<Var>& v) {
  const int n = static_cast<int>(v.size());
  if (n == 0) return Var(0.0);
  Var sum(squared_norm_value(v));
  std::uint32_t active = 0;
  for (int k = 0; k < n; ++k) active |= v(k).i;
  if (active != 0) sum.i = record_operands(n, [&](int k) { return Operand{v(k).i, 2.0 * v(k).a}; });
  return sum;
}

// a^T b summed in index order, as Eigen sums a dot product of Vars: one node of the 2n entries
// (partials b_k and a_k), instead of a product and a sum a neuron.
inline Var neuron_dot(const NeuronVector<Var>& a, const NeuronVector<Var>& b) {
  const int n = static_cast<int>(a.size());
  if (n == 0) return Var(0.0);
  Var sum(a(0).a * b(0).a);
  std::uint32_t active = a(0).i | b(0).i;
  for (int k = 1; k < n; ++k) {
    sum.a = sum.a + a(k).a * b(k).a;
    active |= a(k).i | b(k).i;
  }
  if (active != 0)
    sum.i = record_operands(2 * n, [&](int k) {
      return k % 2 == 0 ? Operand{a(k / 2).i, b(k / 2).a} : Operand{b(k / 2).i, a(k / 2).a};
    });
  return sum;
}

// y <- alpha y + beta x: one node of the four (two slots) instead of three.
inline Var low_pass(const Var& y, const Var& alpha, const Var& beta, const Var& x) {
  Var out(alpha.a * y.a + beta.a * x.a);
  if ((y.i | alpha.i | beta.i | x.i) == 0) return out;
  record(y.i, alpha.a, alpha.i, y.a, kContinuation);
  out.i = record(x.i, beta.a, beta.i, x.a);
  return out;
}
inline void low_pass(NeuronVector<Var>& y, const Var& alpha, const Var& beta, const NeuronVector<Var>& x) {
  for (Eigen::Index k = 0; k < y.size(); ++k) y(k) = low_pass(y(k), alpha, beta, x(k));
}

// w <- w + step (-phi_f e - sigma (w - w_target)), entry by entry in the generic code's order of
// operations. Each weight is w_k - phi_k (step e) - (step sigma) (w_k - t_k): one node of w_k, phi_k,
// the two products (a node each, shared by all weights) and t_k if active, two slots a weight
// (three with an active target) instead of seven.
inline void weight_step(NeuronVector<Var>& w, const Var& step, const NeuronVector<Var>& phi_f, const Var& e,
                        const Var& sigma, const NeuronVector<Var>& w_target) {
  const double step_e = step.a * e.a, step_sigma = step.a * sigma.a;
  const std::uint32_t step_e_node = (step.i | e.i) != 0 ? record(step.i, e.a, e.i, step.a) : 0;
  const std::uint32_t step_sigma_node = (step.i | sigma.i) != 0 ? record(step.i, sigma.a, sigma.i, step.a) : 0;
  for (Eigen::Index k = 0; k < w.size(); ++k) {
    const Var &wk = w(k), &p = phi_f(k), &t = w_target(k);
    const double pe = -p.a * e.a, offset = wk.a - t.a, rate = pe - sigma.a * offset;
    Var out(wk.a + step.a * rate);
    ActiveOperands<5> operands;
    operands.add(wk.i, 1.0 - step_sigma);
    operands.add(p.i, -step_e);
    operands.add(step_e_node, -p.a);
    operands.add(step_sigma_node, -offset);
    operands.add(t.i, step_sigma);
    out.i = operands.record_node();
    w(k) = out;
  }
}

// (now - last) / dt: one node of now and last instead of two nodes.
inline Var difference_quotient(const Var& now, const Var& last, double dt) {
  Var out((now.a - last.a) / dt);
  const double inv_dt = 1.0 / dt;
  if ((now.i | last.i) != 0) out.i = record(now.i, inv_dt, last.i, -inv_dt);
  return out;
}

// delta + x^2 + ||phi||^2 in the generic code's order: one node of the n + 2 (partials 1, 2 x, 2 phi_k).
inline Var regressor_norm(const Var& delta, const Var& x_ddot_f, const NeuronVector<Var>& phi_f) {
  Var out(delta.a + x_ddot_f.a * x_ddot_f.a + squared_norm_value(phi_f));
  ActiveOperands<kMaxNeurons + 2> operands;
  operands.add(delta.i, 1.0);
  operands.add(x_ddot_f.i, 2.0 * x_ddot_f.a);
  for (Eigen::Index k = 0; k < phi_f.size(); ++k) operands.add(phi_f(k).i, 2.0 * phi_f(k).a);
  out.i = operands.record_node();
  return out;
}

// c + step (x e / m - sigma (c - c_target)) in the generic code's order: one node of the seven
// operands instead of six nodes.
inline Var estimate_step(const Var& c, const Var& step, const Var& x_ddot_f, const Var& e_u, const Var& m_n,
                         const Var& sigma, const Var& c_target) {
  const double q = x_ddot_f.a * e_u.a / m_n.a, offset = c.a - c_target.a, rate = q - sigma.a * offset;
  Var out(c.a + step.a * rate);
  const double step_sigma = step.a * sigma.a, step_over_m = step.a / m_n.a;
  ActiveOperands<7> operands;
  operands.add(c.i, 1.0 - step_sigma);
  operands.add(step.i, rate);
  operands.add(x_ddot_f.i, step_over_m * e_u.a);
  operands.add(e_u.i, step_over_m * x_ddot_f.a);
  operands.add(m_n.i, -step_over_m * q);
  operands.add(sigma.i, -step.a * offset);
  operands.add(c_target.i, step_sigma);
  out.i = operands.record_node();
  return out;
}

// L + dt rho (k - kappa (L - L0)) in the generic code's order: one node of the five operands
// instead of six nodes.
inline Var leaky_gain_step(const Var& L, double dt, const Var& rho, const Var& k, const Var& kappa, const Var& L0) {
  const double offset = L.a - L0.a, drive = k.a - kappa.a * offset;
  Var out(L.a + dt * (rho.a * drive));
  const double dt_rho = dt * rho.a;
  ActiveOperands<5> operands;
  operands.add(L.i, 1.0 - dt_rho * kappa.a);
  operands.add(rho.i, dt * drive);
  operands.add(k.i, dt_rho);
  operands.add(kappa.i, -dt_rho * offset);
  operands.add(L0.i, dt_rho * kappa.a);
  out.i = operands.record_node();
  return out;
}

// The projection onto ||w|| <= w_max: the generic code when it projects; otherwise w is unchanged
// and the squared norm, which only the comparison reads, is not recorded.
inline void project_norm(NeuronVector<Var>& w, const Var& w_max) {
  if (squared_norm_value(w) > w_max.a * w_max.a) quadtune::project_norm<Var>(w, w_max);
}

// sqrt(||w||^2 + 1e-300): one node of the n (partials w_k / ||w||) instead of two.
inline Var weight_norm(const NeuronVector<Var>& w) {
  const double norm = std::sqrt(squared_norm_value(w) + 1e-300);
  Var out(norm);
  ActiveOperands<kMaxNeurons> operands;
  for (Eigen::Index k = 0; k < w.size(); ++k) operands.add(w(k).i, w(k).a / norm);
  out.i = operands.record_node();
  return out;
}

// sig(x)^p (core/smooth.hpp), exact or smoothed, in its generic code's operations, and its partials in x and p.
struct PowerPartials {
  double value, dx, dp;
};
inline PowerPartials signed_power_partials(double x, double p, double smoothing) {
  if (smoothing > 0.0) {  // x exp(h log r2), h = (p - 1) / 2, r2 = x^2 + eps^2
    const double r2 = x * x + smoothing * smoothing, log_r2 = std::log(r2), h = 0.5 * (p - 1.0);
    const double e = std::exp(h * log_r2), value = x * e;
    return {value, e + value * h * (2.0 * x / r2), value * 0.5 * log_r2};
  }
  if (x > 0.0) {  // exp(p log x)
    const double log_x = std::log(x), value = std::exp(p * log_x);
    return {value, value * (p / x), value * log_x};
  }
  if (x < 0.0) {  // -exp(p log(-x))
    const double log_x = std::log(-x), value = -std::exp(p * log_x);
    return {value, value * (p / x), value * log_x};
  }
  return {0.0 * x, 0.0, 0.0};
}

// sig(x)^p: one node of x and p instead of three to six.
inline Var signed_power(const Var& x, const Var& p, double smoothing) {
  const PowerPartials power = signed_power_partials(x.a, p.a, smoothing);
  Var out(power.value);
  if ((x.i | p.i) != 0) out.i = record(x.i, power.dx, p.i, power.dp);
  return out;
}

// e + sig(e_dot)^(1/a) / beta (runtime/nntsmc_law.hpp) in the generic code's order: one node of the
// four operands instead of three nodes.
inline Var ntsm_surface(const Var& e, const Var& e_dot, const Var& inv_a, const Var& beta, double smoothing) {
  const PowerPartials power = signed_power_partials(e_dot.a, inv_a.a, smoothing);
  const double q = power.value / beta.a;
  Var out(e.a + q);
  ActiveOperands<4> operands;
  operands.add(e.i, 1.0);
  operands.add(e_dot.i, power.dx / beta.a);
  operands.add(inv_a.i, power.dp / beta.a);
  operands.add(beta.i, -q / beta.a);
  out.i = operands.record_node();
  return out;
}

// c_hat (x_d_ddot - beta a sig(e_dot)^(2 - 1/a)) (runtime/nntsmc_law.hpp) in the generic code's
// order: one node of the five operands instead of four nodes.
inline Var ntsm_equivalent_control(const Var& c_hat, const Var& ref_accel, const Var& beta_a, const Var& e_dot,
                                   const Var& rate_exponent, double smoothing) {
  const PowerPartials power = signed_power_partials(e_dot.a, rate_exponent.a, smoothing);
  const double drive = ref_accel.a - beta_a.a * power.value, c_beta_a = c_hat.a * beta_a.a;
  Var out(c_hat.a * drive);
  ActiveOperands<5> operands;
  operands.add(c_hat.i, drive);
  operands.add(ref_accel.i, c_hat.a);
  operands.add(beta_a.i, -c_hat.a * power.value);
  operands.add(e_dot.i, -c_beta_a * power.dx);
  operands.add(rate_exponent.i, -c_beta_a * power.dp);
  out.i = operands.record_node();
  return out;
}

// u_eq - L S(k) (runtime/nntsmc_law.hpp), S the switching function (core/smooth.hpp): one node of
// u_eq and L, and of k and the boundary layer where S has a derivative (tanh, sat inside its
// layer), instead of two to four nodes.
inline Var switched_input(const Var& u_eq, const Var& L, SwitchingFunction kind, const Var& k, const Var& boundary_layer) {
  const double S = quadtune::switching<double>(kind, k.a, boundary_layer.a);
  const double r = k.a / boundary_layer.a;
  // sign, and sat beyond its layer, are constants
  const bool flows = kind == SwitchingFunction::tanh || (kind == SwitchingFunction::sat && r >= -1.0 && r <= 1.0);
  const double dS_dr = kind == SwitchingFunction::tanh ? 1.0 - S * S : 1.0;
  const double dS_dk = dS_dr / boundary_layer.a, dS_dlayer = -dS_dr * r / boundary_layer.a;
  Var out(u_eq.a - L.a * S);
  ActiveOperands<4> operands;
  operands.add(u_eq.i, 1.0);
  operands.add(L.i, -S);
  if (flows) {
    operands.add(k.i, -L.a * dS_dk);
    operands.add(boundary_layer.i, -L.a * dS_dlayer);
  }
  out.i = operands.record_node();
  return out;
}

// The RBF basis: zeta = (x / scale_x, v / scale_v) as the generic code computes it, and each
// Gaussian exp(-(dx^2 + dv^2) s), dx = zx - cx, dv = zv - cv, with gaussian_neuron's value. A
// Gaussian's exponent is a_i + b_j, a_i = -dx_i^2 s of its column of centres and b_j = -dv_j^2 s of
// its row: one node for each a_i (of zx and s) and b_j (of zv and s), then one a Gaussian (of its
// a_i and b_j, partials e): grid_x + grid_v + grid_x grid_v slots instead of six a Gaussian.
inline void rbf_basis(const ControllerStructure& s, const Var& x, const Var& v, const Var& inv_two_b2,
                      const Var& scale_x, const Var& scale_v, NeuronVector<Var>& phi) {
  int j = 0;
  if (s.constant_neuron) phi(j++) = Var(1.0);
  const Var zx = x / scale_x, zv = v / scale_v;
  const double width = inv_two_b2.a;
  std::array<double, kMaxNeurons> dx{}, dv{};           // the scaled inputs' offsets from each column and row
  std::array<std::uint32_t, kMaxNeurons> column{}, row{};  // the nodes of a_i and b_j
  for (int ix = 0; ix < s.rbf_grid_x; ++ix) {
    const double d = dx[static_cast<std::size_t>(ix)] = zx.a - rbf_centre(s.rbf_grid_x, ix);
    if ((zx.i | inv_two_b2.i) != 0) column[static_cast<std::size_t>(ix)] = record(zx.i, -2.0 * d * width, inv_two_b2.i, -d * d);
  }
  for (int iv = 0; iv < s.rbf_grid_v; ++iv) {
    const double d = dv[static_cast<std::size_t>(iv)] = zv.a - rbf_centre(s.rbf_grid_v, iv);
    if ((zv.i | inv_two_b2.i) != 0) row[static_cast<std::size_t>(iv)] = record(zv.i, -2.0 * d * width, inv_two_b2.i, -d * d);
  }
  for (std::size_t ix = 0; ix < static_cast<std::size_t>(s.rbf_grid_x); ++ix)
    for (std::size_t iv = 0; iv < static_cast<std::size_t>(s.rbf_grid_v); ++iv) {
      Var e(std::exp(-(dx[ix] * dx[ix] + dv[iv] * dv[iv]) * width));
      if ((column[ix] | row[iv]) != 0) e.i = record(column[ix], e.a, row[iv], e.a);
      phi(j++) = e;
    }
}

// x + h k, entry by entry: one node an entry instead of two (an entry of k constant is x's).
inline PlantState<Var> rk4_stage(const PlantState<Var>& x, const PlantState<Var>& k, double h) {
  PlantState<Var> out;
  for (int j = 0; j < kStateSize; ++j) {
    out(j) = Var(x(j).a + k(j).a * h);
    out(j).i = k(j).i == 0 ? x(j).i : record(x(j).i, 1.0, k(j).i, h);
  }
  return out;
}

// x <- x + (k1 + 2 (k2 + k3) + k4) h / 6 in the generic code's order: one node of five operands
// (three slots) an entry, instead of six (an entry whose k are constant is x's).
inline void rk4_combine(PlantState<Var>& x, const PlantState<Var>& k1, const PlantState<Var>& k2,
                        const PlantState<Var>& k3, const PlantState<Var>& k4, double h) {
  const double c = h / 6.0;
  for (int j = 0; j < kStateSize; ++j) {
    Var out(x(j).a + (k1(j).a + (k2(j).a + k3(j).a) * 2.0 + k4(j).a) * c);
    if ((k1(j).i | k2(j).i | k3(j).i | k4(j).i) == 0) out.i = x(j).i;
    else {
      record(x(j).i, 1.0, k1(j).i, c, kContinuation);
      record(k2(j).i, 2.0 * c, k3(j).i, 2.0 * c, kContinuation);
      out.i = record(k4(j).i, c, 0, 0.0);
    }
    x(j) = out;
  }
}

// dR/dq_k, k = w, x, y, z, of rotation_WB's entries (plant/quadrotor_state.hpp).
inline std::array<Eigen::Matrix3d, 4> rotation_partials(const Eigen::Vector4d& q) {
  const double qw = q(0), qx = q(1), qy = q(2), qz = q(3);
  std::array<Eigen::Matrix3d, 4> dR;
  dR[0] << 0.0, -2.0 * qz, 2.0 * qy, 2.0 * qz, 0.0, -2.0 * qx, -2.0 * qy, 2.0 * qx, 0.0;
  dR[1] << 0.0, 2.0 * qy, 2.0 * qz, 2.0 * qy, -4.0 * qx, -2.0 * qw, 2.0 * qz, 2.0 * qw, -4.0 * qx;
  dR[2] << -4.0 * qy, 2.0 * qx, 2.0 * qw, 2.0 * qx, 0.0, 2.0 * qz, -2.0 * qw, 2.0 * qz, -4.0 * qy;
  dR[3] << -4.0 * qz, -2.0 * qw, 2.0 * qx, 2.0 * qw, -4.0 * qz, 2.0 * qy, 2.0 * qx, 2.0 * qy, 0.0;
  return dR;
}

// The Euler angles of q and their rates of w (plant/quadrotor_state.hpp), their values computed as
// the generic code computes them (the rotation's specialisation below has the double rotation's
// bits), with partials taken by hand: each angle one node of q (roll = atan2(R21, R22),
// pitch = asin(-R20) unless clamped, yaw = atan2(R10, R00)), each rate one node of w and the
// angles: 13 slots instead of 42.
inline void euler_attitude(const Vec4<Var>& q, const Vec3<Var>& w, Vec3<Var>& euler, Vec3<Var>& euler_rate) {
  const Eigen::Vector4d qd(q(0).a, q(1).a, q(2).a, q(3).a);
  const Eigen::Matrix3d R = rotation_WB<double>(qd);
  const Eigen::Vector3d angle = euler_zyx<double>(R);
  const double sphi = std::sin(angle(0)), cphi = std::cos(angle(0));
  const double ctheta = std::cos(angle(1)), ttheta = std::tan(angle(1));
  const double w0 = w(0).a, w1 = w(1).a, w2 = w(2).a;
  const Eigen::Vector3d rate(w0 + sphi * ttheta * w1 + cphi * ttheta * w2, cphi * w1 - sphi * w2,
                             (sphi * w1 + cphi * w2) / ctheta);
  const std::array<Eigen::Matrix3d, 4> dR = rotation_partials(qd);
  // atan2(y, x) of entries (yi, yj) and (xi, xj): partials x / r2 and -y / r2
  const auto atan2_node = [&](double value, int yi, int yj, int xi, int xj) {
    const double y = R(yi, yj), x = R(xi, xj), r2 = x * x + y * y;
    ActiveOperands<4> operands;
    for (int k = 0; k < 4; ++k) operands.add(q(k).i, (x * dR[static_cast<std::size_t>(k)](yi, yj) - y * dR[static_cast<std::size_t>(k)](xi, xj)) / r2);
    Var out(value);
    out.i = operands.record_node();
    return out;
  };
  euler(0) = atan2_node(angle(0), 2, 1, 2, 2);
  euler(1) = Var(angle(1));
  const double s = -R(2, 0);
  if (!(s > 1.0) && !(s < -1.0)) {  // euler_zyx's clamp: a clamped sine is a constant
    const double d_asin = 1.0 / std::sqrt(1.0 - s * s);
    ActiveOperands<4> operands;
    for (int k = 0; k < 4; ++k) operands.add(q(k).i, -d_asin * dR[static_cast<std::size_t>(k)](2, 0));
    euler(1).i = operands.record_node();
  }
  euler(2) = atan2_node(angle(2), 1, 0, 0, 0);

  const double lateral = sphi * w1 + cphi * w2, turn = cphi * w1 - sphi * w2;
  const std::uint32_t phi = euler(0).i, theta = euler(1).i;
  euler_rate(0) = node_of(rate(0), std::array<Operand, 5>{{{w(0).i, 1.0}, {w(1).i, sphi * ttheta},
                                                            {w(2).i, cphi * ttheta}, {phi, turn * ttheta},
                                                            {theta, lateral * (1.0 + ttheta * ttheta)}}});
  euler_rate(1) = node_of(rate(1), std::array<Operand, 3>{{{w(1).i, cphi}, {w(2).i, -sphi}, {phi, -lateral}}});
  euler_rate(2) = node_of(rate(2), std::array<Operand, 4>{{{w(1).i, sphi / ctheta}, {w(2).i, cphi / ctheta},
                                                            {phi, turn / ctheta}, {theta, rate(2) * ttheta}}});
}

// M x, each entry in the generic code's order: one node of the four (partials M_ij) instead of seven.
inline Vec4<Var> constant_product(const Eigen::Matrix4d& M, const Vec4<Var>& x) {
  Vec4<Var> y;
  for (int i = 0; i < 4; ++i) {
    double sum = 0.0;
    ActiveOperands<4> operands;
    for (int j = 0; j < 4; ++j) {
      sum = sum + x(j).a * M(i, j);
      operands.add(x(j).i, M(i, j));
    }
    y(i) = Var(sum);
    y(i).i = operands.record_node();
  }
  return y;
}

// x_dot = f(x, u) (plant/quadrotor_dynamics.hpp, docs/plant.md §2), its values
// plant_derivative<double>'s, each entry one node of the entries it depends on, with partials taken
// by hand:
//   v_dot = (R f_B + F_ext) / m - g e3, f_B = -D R^T (v - v_wind) + sum(T_i) e3: of q, v and Omega;
//   q_dot = 1/2 q (x) (0, w): of q and w;
//   w_dot = I^-1 (M(Omega) + M_ext - w x I w): of w and Omega;
//   Omega_dot_i = (clip(Omega_cmd_i) - Omega_i) / tau_i: of the command (unless clipped) and Omega_i.
// 43 slots a slope instead of 141 (ReverseModeKernels.*). With the rotor aerodynamics on, or an
// external force, torque or wind that is not a constant, the generic code's nodes.
inline PlantState<Var> rk4_slope(const PlantModel& model, const PlantState<Var>& x, const PlantInput<Var>& u) {
  namespace si = state_index;
  const auto active = [](const auto& v) {
    std::uint32_t any = 0;
    for (Eigen::Index k = 0; k < v.size(); ++k) any |= v(k).i;
    return any;
  };
  if (model.aerodynamics.active() || (active(u.force_ext_W_N) | active(u.torque_ext_B_Nm) | active(u.wind_W_mps)) != 0)
    return plant_derivative<Var>(model, x, u);
  const auto values = [](const auto& v) {
    Eigen::Matrix<double, std::decay_t<decltype(v)>::RowsAtCompileTime, 1> d;
    for (Eigen::Index k = 0; k < v.size(); ++k) d(k) = v(k).a;
    return d;
  };
  const PlantState<double> xd = values(x);
  PlantInput<double> ud;
  ud.rotor_speed_cmd_radps = values(u.rotor_speed_cmd_radps);
  ud.force_ext_W_N = values(u.force_ext_W_N);
  ud.torque_ext_B_Nm = values(u.torque_ext_B_Nm);
  ud.wind_W_mps = values(u.wind_W_mps);
  const PlantState<double> f = plant_derivative<double>(model, xd, ud);

  const double qw = xd(si::q), qx = xd(si::q + 1), qy = xd(si::q + 2), qz = xd(si::q + 3);
  const Eigen::Matrix3d R = rotation_WB<double>(Eigen::Vector4d(qw, qx, qy, qz));
  const std::array<Eigen::Matrix3d, 4> dR = rotation_partials(Eigen::Vector4d(qw, qx, qy, qz));
  const Eigen::Vector3d v_rel = xd.segment<3>(si::v) - ud.wind_W_mps;
  const Eigen::Vector3d& drag = model.drag_coefficient_B_Nspm;
  const Eigen::Vector4d Omega = xd.segment<4>(si::rotor);
  Eigen::Vector4d thrust_gain, yaw_gain;  // T_i = thrust_gain_i Omega_i^2, Q_i = yaw_gain_i Omega_i^2
  double thrust = 0.0;
  for (int i = 0; i < 4; ++i) {
    thrust_gain(i) = model.motor_efficiency(i) * model.thrust_coefficient;
    yaw_gain(i) = model.rotor_yaw_sign[static_cast<std::size_t>(i)] * model.motor_efficiency(i) * model.torque_coefficient;
    thrust += Omega(i) * Omega(i) * thrust_gain(i);
  }
  const Eigen::Vector3d f_B = -drag.cwiseProduct(R.transpose() * v_rel) + Eigen::Vector3d(0.0, 0.0, thrust);
  const double inv_m = 1.0 / model.mass_kg;
  Eigen::Matrix<double, 3, 4> da_dq;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Matrix3d& dR_k = dR[static_cast<std::size_t>(k)];
    da_dq.col(k) = (dR_k * f_B - R * drag.cwiseProduct(dR_k.transpose() * v_rel)) * inv_m;
  }
  const Eigen::Matrix3d da_dv = -(R * drag.asDiagonal() * R.transpose()) * inv_m;

  const auto node = [](double value, const auto& operands) { return node_of(value, operands); };
  const auto q = [&](int k) { return x(si::q + k).i; };
  const auto w = [&](int k) { return x(si::w + k).i; };
  const auto rotor = [&](int k) { return x(si::rotor + k).i; };
  PlantState<Var> dx;
  for (int j = 0; j < 3; ++j) dx(si::p + j) = x(si::v + j);  // p_dot = v, v's own node
  for (int j = 0; j < 3; ++j) {
    const double dT = R(j, 2) * 2.0 * inv_m;  // times thrust_gain_i Omega_i: d a_j / d Omega_i
    dx(si::v + j) = node(f(si::v + j), std::array<Operand, 11>{
        Operand{q(0), da_dq(j, 0)}, Operand{q(1), da_dq(j, 1)}, Operand{q(2), da_dq(j, 2)}, Operand{q(3), da_dq(j, 3)},
        Operand{x(si::v).i, da_dv(j, 0)}, Operand{x(si::v + 1).i, da_dv(j, 1)}, Operand{x(si::v + 2).i, da_dv(j, 2)},
        Operand{rotor(0), dT * thrust_gain(0) * Omega(0)}, Operand{rotor(1), dT * thrust_gain(1) * Omega(1)},
        Operand{rotor(2), dT * thrust_gain(2) * Omega(2)}, Operand{rotor(3), dT * thrust_gain(3) * Omega(3)}});
  }
  const double w0 = xd(si::w), w1 = xd(si::w + 1), w2 = xd(si::w + 2);
  dx(si::q) = node(f(si::q), std::array<Operand, 6>{Operand{q(1), -0.5 * w0}, Operand{q(2), -0.5 * w1},
                                                     Operand{q(3), -0.5 * w2}, Operand{w(0), -0.5 * qx},
                                                     Operand{w(1), -0.5 * qy}, Operand{w(2), -0.5 * qz}});
  dx(si::q + 1) = node(f(si::q + 1), std::array<Operand, 6>{Operand{q(0), 0.5 * w0}, Operand{q(2), 0.5 * w2},
                                                             Operand{q(3), -0.5 * w1}, Operand{w(0), 0.5 * qw},
                                                             Operand{w(1), -0.5 * qz}, Operand{w(2), 0.5 * qy}});
  dx(si::q + 2) = node(f(si::q + 2), std::array<Operand, 6>{Operand{q(0), 0.5 * w1}, Operand{q(3), 0.5 * w0},
                                                             Operand{q(1), -0.5 * w2}, Operand{w(1), 0.5 * qw},
                                                             Operand{w(0), 0.5 * qz}, Operand{w(2), -0.5 * qx}});
  dx(si::q + 3) = node(f(si::q + 3), std::array<Operand, 6>{Operand{q(0), 0.5 * w2}, Operand{q(1), 0.5 * w1},
                                                             Operand{q(2), -0.5 * w0}, Operand{w(2), 0.5 * qw},
                                                             Operand{w(1), 0.5 * qx}, Operand{w(0), -0.5 * qy}});
  const Eigen::Vector3d& I = model.inertia_kgm2;
  const double Iw0 = w0 * I(0), Iw1 = w1 * I(1), Iw2 = w2 * I(2);
  const auto moment = [&](int axis, int i) {  // d M_axis / d Omega_i
    const double T_i = 2.0 * thrust_gain(i) * Omega(i);
    return axis == 0 ? T_i * model.rotor_positions_B_m(1, i)
           : axis == 1 ? -T_i * model.rotor_positions_B_m(0, i)
                       : 2.0 * yaw_gain(i) * Omega(i);
  };
  // d (w x I w)_axis / d w_a and / d w_b, (a, b) the other two axes in cyclic order
  const double gyro[3][2] = {{Iw2 - w2 * I(1), w1 * I(2) - Iw1}, {Iw0 - w0 * I(2), w2 * I(0) - Iw2},
                             {Iw1 - w1 * I(0), w0 * I(1) - Iw0}};
  for (int axis = 0; axis < 3; ++axis) {
    const double inv_I = 1.0 / I(axis);
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    dx(si::w + axis) = node(f(si::w + axis), std::array<Operand, 6>{
        Operand{w(a), -gyro[axis][0] * inv_I}, Operand{w(b), -gyro[axis][1] * inv_I},
        Operand{rotor(0), moment(axis, 0) * inv_I}, Operand{rotor(1), moment(axis, 1) * inv_I},
        Operand{rotor(2), moment(axis, 2) * inv_I}, Operand{rotor(3), moment(axis, 3) * inv_I}});
  }
  for (int i = 0; i < 4; ++i) {
    if (model.ideal_motors()) {
      dx(si::rotor + i) = Var(0.0);
      continue;
    }
    const Var& cmd = u.rotor_speed_cmd_radps(i);
    const bool clipped = cmd.a < model.rotor_speed_min_radps || cmd.a > model.rotor_speed_max_radps;
    const double inv_tau = 1.0 / model.motor_time_constants_s(i);
    dx(si::rotor + i) = node(f(si::rotor + i), std::array<Operand, 2>{Operand{clipped ? 0u : cmd.i, inv_tau},
                                                                       Operand{rotor(i), -inv_tau}});
  }
  return dx;
}

}  // namespace quadtune::reverse

namespace quadtune {

// R_WB of the quaternion (w, x, y, z), each entry one node chain of its quaternion operands: a
// diagonal entry 1 - 2 (a^2 + b^2) one node, an off-diagonal 2 (a b -+ c d) three, instead of five
// and four operations.
template <>
inline Mat3<reverse::Var> rotation_WB<reverse::Var>(const Vec4<reverse::Var>& q) {
  using reverse::Var;
  const Var &w = q(0), &x = q(1), &y = q(2), &z = q(3);
  const auto diagonal = [](const Var& a, const Var& b) {
    return Var::binary(1.0 - 2.0 * (a.a * a.a + b.a * b.a), a, -4.0 * a.a, b, -4.0 * b.a);
  };
  // 2 (a b + sign c d)
  const auto off_diagonal = [](const Var& a, const Var& b, double sign, const Var& c, const Var& d) {
    const double value = sign > 0 ? 2.0 * (a.a * b.a + c.a * d.a) : 2.0 * (a.a * b.a - c.a * d.a);
    Var out(value);
    if ((a.i | b.i | c.i | d.i) == 0) return out;
    const std::uint32_t ab = reverse::record(a.i, 2.0 * b.a, b.i, 2.0 * a.a);
    const std::uint32_t abc = reverse::record(ab, 1.0, c.i, 2.0 * sign * d.a);
    out.i = reverse::record(abc, 1.0, d.i, 2.0 * sign * c.a);
    return out;
  };
  Mat3<Var> R;
  R << diagonal(y, z), off_diagonal(x, y, -1.0, w, z), off_diagonal(x, z, 1.0, w, y),
       off_diagonal(x, y, 1.0, w, z), diagonal(x, z), off_diagonal(y, z, -1.0, w, x),
       off_diagonal(x, z, -1.0, w, y), off_diagonal(y, z, 1.0, w, x), diagonal(x, y);
  return R;
}

}  // namespace quadtune
