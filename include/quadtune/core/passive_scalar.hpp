#pragma once
// The plain number type under a scalar: double for double and for ceres::Jet<double, N>, float for
// float. Multiplying a T by a passive constant costs N flops for a Jet, against 2N for a Jet made
// from the constant (and no derivative can flow from a model constant anyway). Ceres is not
// included: any template of the form J<S, N> (as ceres::Jet is) maps to S.
namespace quadtune {

template <typename T>
struct PassiveScalar {
  using type = T;
};
template <template <typename, int> class J, typename S, int N>
struct PassiveScalar<J<S, N>> {
  using type = S;
};
template <typename T>
using Passive = typename PassiveScalar<T>::type;

}  // namespace quadtune
