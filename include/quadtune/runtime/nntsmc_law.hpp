#pragma once
// The NN-TSMC channel law (docs/controller.md §3-5; paper eqs. 12-23, 31-50).
//
// Non-singular neural estimator: c* and c* f are estimated directly, never 1/g_hat.
//   filters G = 1/(lambda s + 1), exact discretisation alpha = exp(-dt/lambda):
//     x_dot_f <- alpha x_dot_f + (1 - alpha) x_dot        (eq. 15)
//     u_f     <- alpha u_f + (1 - alpha) u_applied        (eq. 16, the control applied last tick)
//     phi_f   <- alpha phi_f + (1 - alpha) phi            (eq. 17, phi_f(0) = 0)
//     x_ddot_f,k = (x_dot_f,k - x_dot_f,k-1) / dt          (the discrete derivative of the filtered rate,
//                = (1 - alpha) / (alpha dt) (x_dot_k - x_dot_f,k); the continuous form (x_dot - x_dot_f) / lambda
//                of eq. 15 is biased once discretised: c_hat would converge to c* (1 - alpha) lambda / (alpha dt))
//   regressor Phi = [x_ddot_f; phi_f], W_hat = [c_hat, -w_hat^T], u_hat = W_hat Phi (eqs. 19-20)
//   e_u = u_f - u_hat (eq. 21)
//   W_hat_dot = Gamma (Phi e_u / m_n - sigma (W_hat - W_target)), m_n = Delta + Phi^T Phi (eq. 23)
//     W_target = the nominal initial weights (`nominal`, default) or 0 (`zero`, the paper's literal
//     sigma W_hat); explicit Euler per tick, stable for Gamma dt < 2; c_hat projected onto
//     [c_min, c_max], ||w_hat|| <= w_max.
// Terminal sliding mode:
//   ntsm (default): k = e + (1/beta) sig(e_dot)^(1/a);
//     u = c_hat (x_d_ddot - beta a sig(e_dot)^(2 - 1/a)) - w_hat^T phi - L_hat S(k)
//   tsm (the paper's eq. 32, 42): k = e_dot + beta sig(e)^a;
//     u = c_hat (x_d_ddot - beta a max(|e|, error_floor)^(a - 1) e_dot) - w_hat^T phi - L_hat S(k)
// Adaptive switching gain (eq. 43), projected onto [L_min, L_max]:
//   paper:   L_hat_dot = rho (k + |k|)
//   leakage: L_hat_dot = rho (|k|_dz - kappa (L_hat - L0)), |k|_dz = 0 inside the dead zone
#include "quadtune/runtime/channel_law.hpp"

namespace quadtune {

// The ntsm sliding variable k = e + (1/beta) sig(e_dot)^(1/a) (eq. 32's ntsm form, docs/controller.md
// §4), inv_a = 1/a.
template <typename T>
T ntsm_surface(const T& e, const T& e_dot, const T& inv_a, const T& beta, double smoothing) {
  return e + signed_power(e_dot, inv_a, smoothing) / beta;
}

// The ntsm equivalent control c_hat (x_d_ddot - beta a sig(e_dot)^(2 - 1/a)), beta_a = beta a and
// rate_exponent = 2 - 1/a.
template <typename T>
T ntsm_equivalent_control(const T& c_hat, const T& ref_accel, const T& beta_a, const T& e_dot, const T& rate_exponent,
                          double smoothing) {
  return c_hat * (ref_accel - beta_a * signed_power(e_dot, rate_exponent, smoothing));
}

// The control u = u_eq - L_hat S(k) with the switching function S (core/smooth.hpp).
template <typename T>
T switched_input(const T& u_eq, const T& L_hat, SwitchingFunction kind, const T& k, const T& boundary_layer) {
  return u_eq - L_hat * switching(kind, k, boundary_layer);
}

template <typename T>
class NntsmcLaw final : public ChannelLaw<T> {
  using G = ChannelGains<T>;

 public:
  NntsmcLaw(const ControllerStructure& structure, const ChannelModel& model)
      : s_(structure), m_(model), n_(neuron_count(structure)) {
    phi_.resize(n_);
    phi_f_.resize(n_);
    w_hat_.resize(n_);
    w_target_.resize(n_);
  }

  void reset(const G& g) override {
    using namespace nntsmc_gain;
    using std::exp;
    c_hat_ = clamp_value(T(m_.c_nominal), g(c_min), g(c_max));
    w_target_.setZero();
    // c* f contains -m g in z: the constant neuron starts there, so hover needs no learning.
    if (s_.constant_neuron) w_target_(0) = T(m_.c_nominal * m_.f_nominal);
    w_hat_ = w_target_;
    c_target_ = s_.leakage_target == LeakageTarget::nominal ? c_hat_ : T(0.0);
    if (s_.leakage_target == LeakageTarget::zero) w_target_.setZero();
    L_hat_ = clamp_value(g(L0), g(L_min), g(L_max));
    phi_f_.setZero();
    u_f_ = T(0.0);
    x_dot_f_ = T(0.0);
    u_applied_ = T(0.0);
    alpha_ = exp(-T(m_.dt) / g(lambda));  // the filters' pole: fixed with the gains
    beta_f_ = T(1.0) - alpha_;
    step_ = T(m_.dt) * g(Gamma);
    inv_two_b2_ = rbf_inverse_two_width_squared(g(rbf_width));
    inv_exponent_ = T(1.0) / g(exponent);
    rate_exponent_ = T(2.0) - inv_exponent_;
    beta_exponent_ = g(beta) * g(exponent);
    first_ = true;
  }

  T compute(const G& g, const ChannelSignal<T>& y) override {
    using namespace nntsmc_gain;
    using std::exp;
    rbf_basis(s_, y.value, y.rate, inv_two_b2_, g(rbf_scale_x), g(rbf_scale_v), phi_);
    if (first_) {
      x_dot_f_ = y.rate;                 // starts as if x_dot had been constant: x_ddot_f(0) = 0
      u_applied_ = -neuron_dot(w_hat_, phi_);  // and as if the nominal law had been flying
      first_ = false;
    }
    update_estimator(g, y);

    const T e = channel_error(y);
    const T e_dot = y.rate - y.ref_rate;
    const T a = g(exponent);
    T k, u_eq;
    if (s_.surface == SurfaceForm::ntsm) {  // powers 1/a and 2 - 1/a, beta a: set by reset()
      k = ntsm_surface(e, e_dot, inv_exponent_, g(beta), s_.power_smoothing);
      u_eq = ntsm_equivalent_control(c_hat_, y.ref_accel, beta_exponent_, e_dot, rate_exponent_, s_.power_smoothing);
    } else {
      k = e_dot + g(beta) * signed_power(e, a, s_.power_smoothing);
      u_eq = c_hat_ * (y.ref_accel - beta_exponent_ * floored_power(e, a - T(1.0), g(error_floor)) * e_dot);
    }
    u_eq -= neuron_dot(w_hat_, phi_);
    const T u = switched_input(u_eq, L_hat_, s_.switching, k, g(boundary_layer));
    update_switching_gain(g, k);

    return this->report(e, e_dot, k, c_hat_, weight_norm(w_hat_), L_hat_, u);
  }

  void observe_applied(const T& u_applied) override { u_applied_ = u_applied; }

 private:
  void update_estimator(const G& g, const ChannelSignal<T>& y) {
    using namespace nntsmc_gain;
    using std::isfinite;
    const T x_dot_f_last = x_dot_f_;
    x_dot_f_ = low_pass(x_dot_f_, alpha_, beta_f_, y.rate);
    u_f_ = low_pass(u_f_, alpha_, beta_f_, u_applied_);
    low_pass(phi_f_, alpha_, beta_f_, phi_);
    const T x_ddot_f = difference_quotient(x_dot_f_, x_dot_f_last, m_.dt);

    const T u_hat = c_hat_ * x_ddot_f - neuron_dot(w_hat_, phi_f_);
    const T e_u = u_f_ - u_hat;
    const T m_n = regressor_norm(g(Delta), x_ddot_f, phi_f_);
    const T c_next = estimate_step(c_hat_, step_, x_ddot_f, e_u, m_n, g(sigma), c_target_);
    if (!isfinite(c_next)) return;  // keep the last estimate rather than pass a NaN on
    c_hat_ = clamp_value(c_next, g(c_min), g(c_max));
    // -w_hat follows the same law as the other entries of W_hat.
    weight_step(w_hat_, step_, phi_f_, e_u / m_n, g(sigma), w_target_);
    project_norm(w_hat_, g(w_max));
  }

  void update_switching_gain(const G& g, const T& k) {
    using namespace nntsmc_gain;
    const T abs_k = abs_value(k);
    T L_next;
    if (s_.adaptation == SwitchingAdaptation::paper) {
      L_next = L_hat_ + T(m_.dt) * (g(rho) * (k + abs_k));
    } else {
      const T k_dz = abs_k < g(dead_zone) ? T(0.0) : abs_k;
      L_next = leaky_gain_step(L_hat_, m_.dt, g(rho), k_dz, g(kappa), g(L0));
    }
    L_hat_ = clamp_value(L_next, g(L_min), g(L_max));
  }

  ControllerStructure s_;
  ChannelModel m_;
  int n_;
  NeuronVector<T> phi_, phi_f_, w_hat_, w_target_;
  T c_hat_ = T(0.0), c_target_ = T(0.0), L_hat_ = T(0.0);
  T u_f_ = T(0.0), x_dot_f_ = T(0.0), u_applied_ = T(0.0);
  // What depends on the gains alone (channel_law.hpp: compute() is called with reset()'s gains),
  // set by reset(): the filters' pole alpha = exp(-dt / lambda) and 1 - alpha, the adaptation step
  // dt Gamma, the RBF basis's 1 / (2 b^2), and the ntsm surface's powers 1/a, 2 - 1/a and beta a.
  T alpha_ = T(0.0), beta_f_ = T(0.0), step_ = T(0.0), inv_two_b2_ = T(0.0);
  T inv_exponent_ = T(0.0), rate_exponent_ = T(0.0), beta_exponent_ = T(0.0);
  bool first_ = true;
};

}  // namespace quadtune
