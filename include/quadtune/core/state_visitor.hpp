#pragma once
// A flight's state, one T-valued scalar at a time: every class that carries T values from one tick
// to the next (the controller and its laws, the plant's state, the sensors, the commands in flight,
// the cost's running sums) hands each of them to visit_state(StateVisitor<T>&), always in the same
// order. What else a flight carries from tick to tick (flags, counters, the length of a history,
// values that do not depend on T) goes to visit_plain_state(PlainStateVisitor&). The reverse-mode
// gradient flies a flight once in double, keeping both at each segment's start, and restarts each
// segment from them in reverse::Var, the scalars made that segment's inputs (tune/adjoint_cost.cc,
// docs/cost.md §5.3): a member left out would start the segment wrong.
#include <Eigen/Core>
#include <cstddef>

namespace quadtune {

template <typename T>
class StateVisitor {
 public:
  virtual void operator()(T& x) = 0;
  template <int Rows, int Cols, int Options, int MaxRows, int MaxCols>
  void operator()(Eigen::Matrix<T, Rows, Cols, Options, MaxRows, MaxCols>& m) {
    for (Eigen::Index i = 0; i < m.size(); ++i) (*this)(m(i));
  }
  // Each element of a container (std::array, std::vector, std::deque) of scalars or matrices.
  template <typename Container>
  void each(Container& c) {
    for (auto& x : c) (*this)(x);
  }

 protected:
  ~StateVisitor() = default;
};

// The rest of a flight's state, one value at a time as a long or a double, in the same order for
// every T: it reads an object's values, or writes them into another object of the same structure.
class PlainStateVisitor {
 public:
  virtual void operator()(long& x) = 0;
  virtual void operator()(double& x) = 0;
  void operator()(bool& b) {
    long v = b ? 1 : 0;
    (*this)(v);
    b = v != 0;
  }
  void operator()(int& i) {
    long v = i;
    (*this)(v);
    i = static_cast<int>(v);
  }
  template <int Rows, int Cols, int Options, int MaxRows, int MaxCols>
  void operator()(Eigen::Matrix<double, Rows, Cols, Options, MaxRows, MaxCols>& m) {
    for (Eigen::Index i = 0; i < m.size(); ++i) (*this)(m(i));
  }
  template <typename Container>
  void each(Container& c) {
    for (auto& x : c) (*this)(x);
  }
  // The length of a container whose elements go to a StateVisitor: written first, so that the
  // object written into holds as many (its new elements are then written by the StateVisitor).
  template <typename Container>
  void length(Container& c) {
    long n = static_cast<long>(c.size());
    (*this)(n);
    c.resize(static_cast<std::size_t>(n));
  }

 protected:
  ~PlainStateVisitor() = default;
};

}  // namespace quadtune
