#pragma once
// A flight's state, one T-valued scalar at a time: every class that carries T values from one tick
// to the next (the controller and its laws, the plant's state, the sensors, the commands in flight,
// the cost's running sums) hands each of them to visit_state(StateVisitor<T>&), always in the same
// order. The reverse-mode gradient flies a flight once without recording and restarts each of its
// segments from a copy whose scalars it makes that segment's inputs (tune/adjoint_cost.cc,
// docs/cost.md §5.3): a member left out would carry no derivative across a segment's start.
#include <Eigen/Core>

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

}  // namespace quadtune
