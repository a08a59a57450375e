#pragma once
// The paper's comparison controllers (paper section 5.3, docs/controller.md §8), behind the same channel interface.
//   smc:  s = e_dot + c e,  u = c_nom (x_d_ddot - c e_dot - f_nom) - K S(s)
//   annc: s = e_dot + c e,  u = c_nom (x_d_ddot - c e_dot) - w_hat^T phi - K s,
//         w_hat_dot = Gamma (phi s - sigma (w_hat - w_0)), ||w_hat|| <= w_max (w_0: -m g on the constant neuron in z)
//   pid:  cascaded as PX4 / ArduPilot fly it: rate setpoint r_sp = x_d_dot + kp (x_d - x), then
//         u = c_nom (x_d_ddot - f_nom + kp_rate r_err + ki_rate int(r_err) + kd_rate d/dt r_err),
//         r_err = r_sp - x_dot, the integral clamped, the derivative low-passed.
#include "quadtune/runtime/channel_law.hpp"

namespace quadtune {

template <typename T>
class SmcLaw final : public ChannelLaw<T> {
 public:
  SmcLaw(const ControllerStructure& s, const ChannelModel& m) : s_(s), m_(m) {}
  void reset(const ChannelGains<T>&) override {}
  T compute(const ChannelGains<T>& g, const ChannelSignal<T>& y) override {
    using namespace smc_gain;
    const T e = channel_error(y), e_dot = y.rate - y.ref_rate;
    const T sv = e_dot + g(c) * e;
    const T u = T(m_.c_nominal) * (y.ref_accel - g(c) * e_dot - T(m_.f_nominal)) -
                g(K) * switching(s_.switching, sv, g(boundary_layer));
    return this->report(e, e_dot, sv, T(m_.c_nominal), T(0.0), g(K), u);
  }
  void observe_applied(const T&) override {}

 private:
  ControllerStructure s_;
  ChannelModel m_;
};

template <typename T>
class AnncLaw final : public ChannelLaw<T> {
 public:
  AnncLaw(const ControllerStructure& s, const ChannelModel& m) : s_(s), m_(m), n_(neuron_count(s)) {
    phi_.resize(n_);
    w_hat_.resize(n_);
    w0_.resize(n_);
  }
  void reset(const ChannelGains<T>&) override {
    w0_.setZero();
    if (s_.constant_neuron) w0_(0) = T(m_.c_nominal * m_.f_nominal);
    w_hat_ = w0_;
  }
  T compute(const ChannelGains<T>& g, const ChannelSignal<T>& y) override {
    using namespace annc_gain;
    rbf_basis(s_, y.value, y.rate, rbf_inverse_two_width_squared(g(rbf_width)), g(rbf_scale_x), g(rbf_scale_v), phi_);
    const T e = channel_error(y), e_dot = y.rate - y.ref_rate;
    const T sv = e_dot + g(c) * e;
    const T u = T(m_.c_nominal) * (y.ref_accel - g(c) * e_dot) - neuron_dot(w_hat_, phi_) - g(K) * sv;
    w_hat_ += T(m_.dt) * g(Gamma) * (phi_ * sv - g(sigma) * (w_hat_ - w0_));
    project_norm(w_hat_, g(w_max));
    return this->report(e, e_dot, sv, T(m_.c_nominal), weight_norm(w_hat_), g(K), u);
  }
  void observe_applied(const T&) override {}

 private:
  ControllerStructure s_;
  ChannelModel m_;
  int n_;
  NeuronVector<T> phi_, w_hat_, w0_;
};

template <typename T>
class PidLaw final : public ChannelLaw<T> {
 public:
  PidLaw(const ControllerStructure&, const ChannelModel& m) : m_(m) {}
  void reset(const ChannelGains<T>&) override {
    integral_ = T(0.0);
    d_filtered_ = T(0.0);
    last_rate_error_ = T(0.0);
    first_ = true;
  }
  T compute(const ChannelGains<T>& g, const ChannelSignal<T>& y) override {
    using namespace pid_gain;
    using std::exp;
    const T e = channel_error(y), e_dot = y.rate - y.ref_rate;
    const T rate_sp = y.ref_rate - g(kp) * e;
    const T rate_error = rate_sp - y.rate;
    if (first_) {
      last_rate_error_ = rate_error;
      first_ = false;
    }
    integral_ = clamp_value(integral_ + T(m_.dt) * rate_error, -g(integral_limit), g(integral_limit));
    const T alpha = exp(-T(m_.dt) / g(derivative_filter_s));
    d_filtered_ = alpha * d_filtered_ + (T(1.0) - alpha) * (rate_error - last_rate_error_) / T(m_.dt);
    last_rate_error_ = rate_error;
    const T accel = y.ref_accel - T(m_.f_nominal) + g(kp_rate) * rate_error + g(ki_rate) * integral_ +
                    g(kd_rate) * d_filtered_;
    const T u = T(m_.c_nominal) * accel;
    return this->report(e, e_dot, rate_error, T(m_.c_nominal), T(0.0), T(0.0), u);
  }
  void observe_applied(const T&) override {}

 private:
  ChannelModel m_;
  T integral_ = T(0.0), d_filtered_ = T(0.0), last_rate_error_ = T(0.0);
  bool first_ = true;
};

}  // namespace quadtune
