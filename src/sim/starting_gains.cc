#include "quadtune/sim/starting_gains.hpp"

namespace quadtune {

VehicleParameters nominal_vehicle(const Airframe& a) { return a; }

namespace {

// Per channel: z is slower than the angles. omega: the closed-loop bandwidth aimed at [rad/s];
// beta: the surface gain; the rest follows from c* (m or I) and the design disturbance of
// 0.5 (m/s^2 or rad/s^2), the paper's delta.
struct Shape {
  double omega, beta, scale_x, scale_v;
};
constexpr Shape kShape[4] = {{4.0, 3.0, 2.0, 2.0}, {10.0, 8.0, 0.5, 3.0}, {10.0, 8.0, 0.5, 3.0}, {6.0, 5.0, 1.0, 3.0}};

ChannelGains<double> nntsmc_channel(double c, double g, int channel, double dt) {
  using namespace nntsmc_gain;
  const Shape& s = kShape[channel];
  ChannelGains<double> k = ChannelGains<double>::Zero();
  const double L = 2.0 * 0.5 * c;  // twice the design disturbance, in force / torque units
  k(beta) = s.beta;
  k(exponent) = 5.0 / 7.0;          // h/n with h = 5, n = 7
  k(Gamma) = std::min(50.0, 0.5 / dt);
  k(sigma) = 0.01;
  k(rho) = 5.0 * c;
  k(lambda) = 0.01;                 // the paper's filter constant
  k(boundary_layer) = L / (c * s.omega * s.omega);  // L / (c eps) = omega^2 inside the layer
  k(L0) = L;
  k(kappa) = 2.0;
  k(Delta) = 1.0;
  k(dead_zone) = 0.2 * k(boundary_layer);
  k(L_min) = 0.1 * L;
  k(L_max) = 20.0 * L;
  k(c_min) = 0.3 * c;
  k(c_max) = 3.0 * c;
  k(w_max) = channel == 0 ? 5.0 * c * g : 100.0 * c;
  k(error_floor) = 1e-3;
  k(rbf_width) = 0.5;
  k(rbf_scale_x) = s.scale_x;
  k(rbf_scale_v) = s.scale_v;
  return k;
}

ChannelGains<double> smc_channel(double c, int channel) {
  using namespace smc_gain;
  const Shape& s = kShape[channel];
  ChannelGains<double> k = ChannelGains<double>::Zero();
  k(smc_gain::c) = s.omega;
  k(K) = 2.0 * 0.5 * c;
  k(boundary_layer) = k(K) / (c * s.omega);  // K / (c eps) = omega
  return k;
}

ChannelGains<double> annc_channel(double c, double g, int channel, double dt) {
  using namespace annc_gain;
  const Shape& s = kShape[channel];
  ChannelGains<double> k = ChannelGains<double>::Zero();
  k(annc_gain::c) = s.omega;
  k(K) = c * s.omega;
  k(Gamma) = std::min(20.0 * c, 0.5 / dt);  // w_hat_dot = Gamma phi s: Gamma in u per (channel unit/s) per s
  k(sigma) = 0.01;
  k(w_max) = channel == 0 ? 5.0 * c * g : 100.0 * c;
  k(rbf_width) = 0.5;
  k(rbf_scale_x) = s.scale_x;
  k(rbf_scale_v) = s.scale_v;
  return k;
}

ChannelGains<double> pid_channel(int channel) {
  using namespace pid_gain;
  const Shape& s = kShape[channel];
  ChannelGains<double> k = ChannelGains<double>::Zero();
  k(kp) = 0.5 * s.omega;
  k(kp_rate) = 2.0 * s.omega;
  k(ki_rate) = 0.5 * s.omega;
  k(kd_rate) = 0.0;
  k(integral_limit) = 1.0;
  k(derivative_filter_s) = 0.01;
  return k;
}

// Lee, Leok & McClamroch 2010, section V: m = 4.34 kg, J = diag(0.0820, 0.0845, 0.1377) kg m^2,
// k_x = 16 m, k_v = 5.6 m, k_R = 8.81, k_Omega = 2.54. Scaled to the airframe by its mass and, per
// axis, its inertia, so that every airframe gets the paper's closed-loop shape (k_x / m = 16 s^-2,
// k_R / J = 106 s^-2 in roll and pitch, 64 s^-2 in yaw, and so on): the textbook gains of
// docs/controller.md §8.1. Roll and pitch both use the paper's mean roll-pitch inertia 0.08325 (its
// vehicle is symmetric to 3 %), so that a symmetric airframe gets equal roll and pitch gains.
constexpr double kLeeInertia[3] = {0.08325, 0.08325, 0.1377};
constexpr double kLeeKx = 16.0, kLeeKv = 5.6, kLeeKR = 8.81, kLeeKOmega = 2.54;

ChannelGains<double> se3_channel(const VehicleParameters& v, int channel) {
  ChannelGains<double> k = ChannelGains<double>::Zero();
  if (channel == 0) {
    k(se3_gain::proportional) = kLeeKx * v.mass_kg;
    k(se3_gain::derivative) = kLeeKv * v.mass_kg;
  } else {
    const double scale = v.inertia_kgm2(channel - 1) / kLeeInertia[channel - 1];
    k(se3_gain::proportional) = kLeeKR * scale;
    k(se3_gain::derivative) = kLeeKOmega * scale;
  }
  return k;
}

}  // namespace

GainSet starting_gain_set(const Airframe& airframe, ControllerType type, FlightMode mode, double control_rate_hz) {
  if (!flies_in_mode(type, mode))
    throw InputError(std::string("controller ") + to_string(type) + " flies position mode only, not " + to_string(mode));
  GainSet set;
  set.type = type;
  set.mode = mode;
  set.control_rate_hz = control_rate_hz;
  set.nominal = nominal_vehicle(airframe);
  set.structure = ControllerStructure{};
  const Eigen::Vector4d c = set.nominal.nominal_c();
  const double dt = 1.0 / control_rate_hz;
  for (int i = 0; i < 4; ++i) {
    ChannelGains<double>& k = set.gains.channel[static_cast<std::size_t>(i)];
    switch (type) {
      case ControllerType::nntsmc: k = nntsmc_channel(c(i), airframe.gravity_mps2, i, dt); break;
      case ControllerType::smc: k = smc_channel(c(i), i); break;
      case ControllerType::annc: k = annc_channel(c(i), airframe.gravity_mps2, i, dt); break;
      case ControllerType::pid: k = pid_channel(i); break;
      case ControllerType::se3: k = se3_channel(set.nominal, i); break;
    }
  }
  set.gains.outer.setZero();
  if (type == ControllerType::se3) {
    set.gains.outer(se3_gain::proportional) = kLeeKx * set.nominal.mass_kg;
    set.gains.outer(se3_gain::derivative) = kLeeKv * set.nominal.mass_kg;
  } else if (mode == FlightMode::position) {
    using namespace outer_gain;
    set.gains.outer(kp) = 2.0;
    set.gains.outer(kd) = 2.5;
    set.gains.outer(tilt_max) = 0.5;
    set.gains.outer(filter_omega) = 30.0;
    set.gains.outer(filter_zeta) = 0.9;
    // The airframe's horizontal linear drag over its mass (docs/controller.md §7).
    set.gains.outer(drag_ff) =
        0.5 * (airframe.drag_coefficient_B_Nspm(0) + airframe.drag_coefficient_B_Nspm(1)) / airframe.mass_kg;
  }
  set.provenance.tool = "quadtune " QUADTUNE_VERSION;
  set.provenance.problem = "hand-chosen";
  set.provenance.note = type == ControllerType::se3
                            ? "textbook gains of Lee, Leok & McClamroch 2010 (section V), scaled to the mass and "
                              "inertia of " + airframe.name + " (src/sim/starting_gains.cc)"
                            : "starting gains from the rule of thumb in src/sim/starting_gains.cc, scaled to " + airframe.name;
  return set;
}

}  // namespace quadtune
