#pragma once
// One inner channel (z, roll, pitch or yaw) of the controller: the design model
//   x_ddot = f(x) + g(x) u + d,  g > 0,  c* = 1/g   (paper eq. 11, docs/controller.md §1)
// A channel law turns the channel's measurement and reference into its virtual input u, and
// afterwards learns what the mixer actually applied (saturation may have clipped it).
#include <Eigen/Core>

#include "quadtune/runtime/gains.hpp"

namespace quadtune {

template <typename T>
struct ChannelSignal {
  T value;       // x
  T rate;        // x_dot
  T ref;         // x_d
  T ref_rate;    // x_d_dot
  T ref_accel;   // x_d_ddot
  bool angle;    // errors wrap to (-pi, pi] (yaw)
};

template <typename T>
struct ChannelTelemetry {
  T error = T(0.0);       // e = x - x_d (eq. 31)
  T error_rate = T(0.0);  // e_dot
  T sliding = T(0.0);     // k (eq. 32 or its ntsm form), or s of the baselines
  T c_hat = T(0.0);       // estimate of c* = 1/g
  T w_norm = T(0.0);      // ||w_hat||
  T L_hat = T(0.0);       // switching gain
  T u = T(0.0);           // virtual input commanded
};

// What each law knows of its channel's nominal model at construction.
struct ChannelModel {
  double dt = 0.001;            // control period
  double c_nominal = 1.0;       // m or I_axis
  double f_nominal = 0.0;       // -g in z, 0 for the angles
  bool has_telemetry_estimates = false;
};

// reset(gains) starts a flight; compute(gains, y) is then called once per tick with those same
// gains (the controller holds them), so a law may keep what depends on the gains alone.
template <typename T>
class ChannelLaw {
 public:
  virtual ~ChannelLaw() = default;
  virtual void reset(const ChannelGains<T>& gains) = 0;
  virtual T compute(const ChannelGains<T>& gains, const ChannelSignal<T>& y) = 0;
  virtual void observe_applied(const T& u_applied) = 0;
  const ChannelTelemetry<T>& telemetry() const { return telemetry_; }

 protected:
  // Records this tick's values and returns u.
  T report(const T& e, const T& e_dot, const T& sliding, const T& c_hat, const T& w_norm, const T& L_hat, const T& u) {
    telemetry_ = {e, e_dot, sliding, c_hat, w_norm, L_hat, u};
    return u;
  }
  ChannelTelemetry<T> telemetry_;
};

// Gaussian RBF basis exp(-||zeta - c_j||^2 / (2 b^2)) on a grid_x by grid_v grid of centres over
// [-1, 1]^2, zeta = (x / scale_x, x_dot / scale_v), plus the constant neuron phi_0 = 1 (first).
template <typename T>
using NeuronVector = Eigen::Matrix<T, Eigen::Dynamic, 1, 0, kMaxNeurons, 1>;

inline int neuron_count(const ControllerStructure& s) { return s.rbf_grid_x * s.rbf_grid_v + (s.constant_neuron ? 1 : 0); }

// Centre `index` of a grid of `count` over [-1, 1] (0 for a grid of one).
inline double rbf_centre(int count, int index) { return count == 1 ? 0.0 : -1.0 + 2.0 * index / (count - 1); }

// One Gaussian neuron exp(-(dx^2 + dv^2) s), dx = zx - cx, dv = zv - cv, of the scaled inputs at the
// centre (cx, cv), s = 1 / (2 b^2).
template <typename T>
T gaussian_neuron(const T& zx, const T& zv, double cx, double cv, const T& inv_two_b2) {
  using std::exp;
  const T dx = zx - T(cx), dv = zv - T(cv);
  return exp(-(dx * dx + dv * dv) * inv_two_b2);
}

// 1 / (2 b^2) of the RBF width b: the Gaussians' factor of the squared distance.
template <typename T>
T rbf_inverse_two_width_squared(const T& width) {
  return T(1.0) / (T(2.0) * width * width);
}

template <typename T>
void rbf_basis(const ControllerStructure& s, const T& x, const T& v, const T& inv_two_b2, const T& scale_x,
               const T& scale_v, NeuronVector<T>& phi) {
  int j = 0;
  if (s.constant_neuron) phi(j++) = T(1.0);
  const T zx = x / scale_x, zv = v / scale_v;
  for (int ix = 0; ix < s.rbf_grid_x; ++ix)
    for (int iv = 0; iv < s.rbf_grid_v; ++iv)
      phi(j++) = gaussian_neuron(zx, zv, rbf_centre(s.rbf_grid_x, ix), rbf_centre(s.rbf_grid_v, iv), inv_two_b2);
}

// ||v||^2.
template <typename T>
T squared_norm(const NeuronVector<T>& v) {
  return v.squaredNorm();
}

// a^T b.
template <typename T>
T neuron_dot(const NeuronVector<T>& a, const NeuronVector<T>& b) {
  return a.dot(b);
}

// One step of the low-pass filters (eqs. 15-17), y <- alpha y + beta x, beta = 1 - alpha, of a
// scalar and of the regressor.
template <typename T>
T low_pass(const T& y, const T& alpha, const T& beta, const T& x) {
  return alpha * y + beta * x;
}
template <typename T>
void low_pass(NeuronVector<T>& y, const T& alpha, const T& beta, const NeuronVector<T>& x) {
  y = alpha * y + beta * x;
}

// One explicit Euler step of the weights' law (eq. 23), w <- w + step (-phi_f e - sigma (w - w_target)),
// e = e_u / m_n.
template <typename T>
void weight_step(NeuronVector<T>& w, const T& step, const NeuronVector<T>& phi_f, const T& e, const T& sigma,
                 const NeuronVector<T>& w_target) {
  w += step * (-phi_f * e - sigma * (w - w_target));
}

// The discrete derivative (now - last) / dt of a filtered signal.
template <typename T>
T difference_quotient(const T& now, const T& last, double dt) {
  return (now - last) / T(dt);
}

// The normaliser m_n = Delta + x_ddot_f^2 + ||phi_f||^2 of eq. 23, the squared norm of the
// regressor Phi = [x_ddot_f; phi_f] plus Delta.
template <typename T>
T regressor_norm(const T& delta, const T& x_ddot_f, const NeuronVector<T>& phi_f) {
  return delta + x_ddot_f * x_ddot_f + squared_norm(phi_f);
}

// One explicit Euler step of c_hat's law (eq. 23, the first entry of W_hat):
// c <- c + step (x_ddot_f e_u / m_n - sigma (c - c_target)).
template <typename T>
T estimate_step(const T& c, const T& step, const T& x_ddot_f, const T& e_u, const T& m_n, const T& sigma,
                const T& c_target) {
  return c + step * (x_ddot_f * e_u / m_n - sigma * (c - c_target));
}

// One explicit Euler step of the switching gain's leakage law (eq. 43, docs/controller.md §5):
// L <- L + dt rho (k - kappa (L - L0)), k the dead-zoned |k|.
template <typename T>
T leaky_gain_step(const T& L, double dt, const T& rho, const T& k, const T& kappa, const T& L0) {
  return L + T(dt) * (rho * (k - kappa * (L - L0)));
}

// Projects w onto the ball ||w|| <= w_max.
template <typename T>
void project_norm(NeuronVector<T>& w, const T& w_max) {
  using std::sqrt;
  const T n2 = squared_norm(w);
  if (n2 > w_max * w_max) w *= w_max / sqrt(n2);
}

// ||w||, for the telemetry.
template <typename T>
T weight_norm(const NeuronVector<T>& w) {
  using std::sqrt;
  return sqrt(squared_norm(w) + T(1e-300));  // guarded: the Jet of sqrt(0) is NaN (docs/controller.md §2)
}

template <typename T>
T channel_error(const ChannelSignal<T>& y) {
  return y.angle ? wrap_angle(y.value - y.ref) : y.value - y.ref;
}

}  // namespace quadtune
