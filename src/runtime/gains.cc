#include "quadtune/runtime/gains.hpp"

namespace quadtune {
namespace {


// name, unit, min, max, min inclusive, max inclusive, log scale, description
constexpr GainInfo kNntsmcGains[] = {
    {"beta", "unit^(1/a-1) s^(-1/a) (ntsm), unit^(1-a) s^-1 (tsm)", 0.0, 1e4, false, true, true, "terminal surface gain beta (eq. 32)"},
    {"exponent", "1", 0.5, 1.0, false, false, false, "exponent a = h/n, h < n < 2h odd (eq. 32)"},
    {"Gamma", "1/s", 0.0, 1e6, false, true, true, "estimator adaptation rate Gamma (eq. 23); Gamma dt (1 + sigma) < 2"},
    {"sigma", "1", 0.0, 1e3, true, true, true, "estimator leakage sigma (eq. 23)"},
    {"rho", "u / (channel unit s)", 0.0, 1e4, true, true, true, "switching-gain adaptation rate rho (eq. 43)"},
    {"lambda", "s", 0.0, 10.0, false, true, true, "low-pass filter time constant lambda (eqs. 15-17)"},
    {"boundary_layer", "channel units", 0.0, 100.0, false, true, true, "boundary layer eps of sat / tanh"},
    {"L0", "u", 0.0, 1e5, true, true, false, "initial switching gain, and the leakage law's rest value"},
    {"kappa", "channel unit / u", 0.0, 1e4, true, true, false, "leakage of the switching gain (leakage law)"},
    {"Delta", "1", 0.0, 1e6, false, true, true, "normalisation m_n = Delta + Phi^T Phi (eq. 23)"},
    {"dead_zone", "channel units", 0.0, 100.0, true, true, false, "dead zone of |k| in the leakage law"},
    {"L_min", "u", 0.0, 1e5, true, true, false, "lower projection bound of L_hat"},
    {"L_max", "u", 0.0, 1e5, false, true, false, "upper projection bound of L_hat"},
    {"c_min", "u / (channel unit/s^2)", 0.0, 1e4, false, true, false, "lower projection bound of c_hat (> 0)"},
    {"c_max", "u / (channel unit/s^2)", 0.0, 1e4, false, true, false, "upper projection bound of c_hat"},
    {"w_max", "u", 0.0, 1e6, false, true, false, "bound of the RBF weight norm ||w_hat||"},
    {"error_floor", "channel units", 0.0, 1.0, false, true, true, "floor of |e| in the tsm term |e|^(a-1)"},
    {"rbf_width", "1", 0.0, 10.0, false, true, true, "Gaussian width b over the scaled inputs"},
    {"rbf_scale_x", "channel units", 0.0, 1e3, false, true, true, "input scale of the channel's value"},
    {"rbf_scale_v", "channel units/s", 0.0, 1e3, false, true, true, "input scale of the channel's rate"},
};
static_assert(std::size(kNntsmcGains) == nntsmc_gain::count);

constexpr GainInfo kSmcGains[] = {
    {"c", "1/s", 0.0, 1e4, false, true, true, "sliding surface slope, s = e_dot + c e"},
    {"K", "u", 0.0, 1e5, true, true, true, "switching gain"},
    {"boundary_layer", "channel units/s", 0.0, 100.0, false, true, true, "boundary layer eps of sat / tanh"},
};
static_assert(std::size(kSmcGains) == smc_gain::count);

constexpr GainInfo kAnncGains[] = {
    {"c", "1/s", 0.0, 1e4, false, true, true, "sliding surface slope, s = e_dot + c e"},
    {"K", "u s / channel unit", 0.0, 1e5, true, true, true, "linear feedback gain on s"},
    {"Gamma", "1/s", 0.0, 1e6, false, true, true, "RBF weight adaptation rate"},
    {"sigma", "1", 0.0, 1e3, true, true, true, "weight leakage (sigma modification)"},
    {"w_max", "u", 0.0, 1e6, false, true, false, "bound of the RBF weight norm"},
    {"rbf_width", "1", 0.0, 10.0, false, true, true, "Gaussian width over the scaled inputs"},
    {"rbf_scale_x", "channel units", 0.0, 1e3, false, true, true, "input scale of the channel's value"},
    {"rbf_scale_v", "channel units/s", 0.0, 1e3, false, true, true, "input scale of the channel's rate"},
};
static_assert(std::size(kAnncGains) == annc_gain::count);

constexpr GainInfo kPidGains[] = {
    {"kp", "1/s", 0.0, 1e3, false, true, true, "outer P: rate setpoint per unit of error"},
    {"kp_rate", "1/s", 0.0, 1e4, true, true, true, "rate P (acceleration per unit of rate error)"},
    {"ki_rate", "1/s^2", 0.0, 1e5, true, true, true, "rate I"},
    {"kd_rate", "1", 0.0, 1e2, true, true, true, "rate D"},
    {"integral_limit", "channel units", 0.0, 1e3, true, true, false, "clamp of the rate integral"},
    {"derivative_filter_s", "s", 0.0, 1.0, false, true, true, "time constant of the D-term low-pass"},
};
static_assert(std::size(kPidGains) == pid_gain::count);

constexpr GainInfo kOuterGains[] = {
    {"kp", "1/s^2", 0.0, 1e3, false, true, true, "position error to desired acceleration"},
    {"kd", "1/s", 0.0, 1e3, false, true, true, "velocity error to desired acceleration"},
    {"tilt_max", "rad", 0.0, 1.2, false, true, false, "limit of the commanded roll and pitch"},
    {"filter_omega", "rad/s", 0.0, 1e3, false, true, true, "natural frequency of the attitude command filter"},
    {"filter_zeta", "1", 0.0, 5.0, false, true, false, "damping of the attitude command filter"},
    {"drag_ff", "1/s", 0.0, 100.0, true, true, false,
     "linear drag over mass k_h/m: the drag of the reference velocity fed forward into the thrust direction"},
};
static_assert(std::size(kOuterGains) == outer_gain::count);

// Lee, Leok & McClamroch 2010 (docs/controller.md §8.1), in force and moment units.
constexpr GainInfo kSe3PositionGains[] = {
    {"k_x", "N/m", 0.0, 1e5, false, true, true, "position error gain k_x (F_d = -k_x e_x - k_v e_v + m g e3 + m p_d_ddot)"},
    {"k_v", "N s/m", 0.0, 1e5, false, true, true, "velocity error gain k_v"},
};
static_assert(std::size(kSe3PositionGains) == se3_gain::count);

constexpr GainInfo kSe3AttitudeGains[] = {
    {"k_R", "N m/rad", 0.0, 1e4, false, true, true, "attitude error gain k_R about this body axis (e_R on SO(3))"},
    {"k_Omega", "N m s/rad", 0.0, 1e4, false, true, true, "angular-rate error gain k_Omega about this body axis"},
};
static_assert(std::size(kSe3AttitudeGains) == se3_gain::count);

}  // namespace

const char* to_string(ControllerType t) {
  switch (t) {
    case ControllerType::nntsmc: return "nntsmc";
    case ControllerType::smc: return "smc";
    case ControllerType::annc: return "annc";
    case ControllerType::pid: return "pid";
    case ControllerType::se3: return "se3";
  }
  return "?";
}

std::span<const GainInfo> channel_gain_table(ControllerType type, std::size_t channel) {
  switch (type) {
    case ControllerType::nntsmc: return kNntsmcGains;
    case ControllerType::smc: return kSmcGains;
    case ControllerType::annc: return kAnncGains;
    case ControllerType::pid: return kPidGains;
    case ControllerType::se3:
      if (channel == 0) return kSe3PositionGains;
      return kSe3AttitudeGains;
  }
  return {};
}

std::span<const GainInfo> outer_loop_gain_table(ControllerType type) {
  if (type == ControllerType::se3) return kSe3PositionGains;
  return kOuterGains;
}

bool flies_in_mode(ControllerType type, FlightMode mode) {
  return type != ControllerType::se3 || mode == FlightMode::position;
}

}  // namespace quadtune
