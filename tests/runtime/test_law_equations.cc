// One step of every law computed by hand from its equations and compared with the runtime to 1e-12
// (relative where magnitudes are large). The expected values below are written from the equations of
// the paper and of docs/formats.md (controller notes) with std:: arithmetic only; none of the runtime's
// helpers (signed_power, switching, rbf_basis, clamp_value, project_norm, ...) is called here.
//   NN-TSMC: estimator eqs. 15-23 with x_ddot_f,k = (x_dot_f,k - x_dot_f,k-1)/dt; surfaces eq. 32 (tsm)
//            and its non-singular form (ntsm); control eqs. 36, 42, 50; switching gain eq. 43 (paper)
//            and its leakage form.
//   smc, annc, pid: the paper's section 5.3 baselines (baseline_laws.hpp header).
//   outer loop and mixer: paper eq. 10 and the position-mode outer loop.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "quadtune/runtime/baseline_laws.hpp"
#include "quadtune/runtime/mixer.hpp"
#include "quadtune/runtime/nntsmc_law.hpp"
#include "quadtune/runtime/outer_loop.hpp"

namespace quadtune {
namespace {

constexpr double kTol = 1e-12;

// |a - b| <= 1e-12 max(1, |b|).
#define EXPECT_CLOSE(actual, expected, what)                                                                      \
  do {                                                                                                          \
    const double expected_value_ = (expected);                                                                  \
    EXPECT_NEAR((actual), expected_value_, kTol * std::max(1.0, std::abs(expected_value_))) << (what);          \
  } while (0)

// ---- hand arithmetic (independent of smooth.hpp) ----------------------------------------------------

double sgn(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }
// sig(x)^p = sign(x) |x|^p, or with smoothing eps its smoothed form x (x^2 + eps^2)^((p - 1)/2).
double sig(double x, double p, double eps = 0.0) {
  if (eps > 0.0) return x * std::pow(x * x + eps * eps, 0.5 * (p - 1.0));
  return sgn(x) * std::pow(std::abs(x), p);
}
double S(SwitchingFunction f, double k, double eps) {
  if (f == SwitchingFunction::sign) return sgn(k);
  if (f == SwitchingFunction::tanh) return std::tanh(k / eps);
  return std::max(-1.0, std::min(1.0, k / eps));
}
double clip(double x, double lo, double hi) { return std::max(lo, std::min(hi, x)); }

struct Sig {
  double x, v, xd, vd, ad;
};

ChannelSignal<double> signal(const Sig& s, bool angle = false) { return {s.x, s.v, s.xd, s.vd, s.ad, angle}; }

// ---- NN-TSMC ------------------------------------------------------------------------------------------

struct NntsmcGains {
  double beta = 2.0, a = 0.7, Gamma = 40.0, sigma = 0.3, rho = 5.0, lambda = 0.03, eps = 0.5, L0 = 1.0,
         kappa = 0.8, Delta = 1.5, dz = 0.05, L_min = 0.1, L_max = 10.0, c_min = 0.5, c_max = 3.0, w_max = 100.0,
         floor = 1e-3, width = 0.8, sx = 2.0, sv = 3.0;
  ChannelGains<double> vector() const {
    using namespace nntsmc_gain;
    ChannelGains<double> g = ChannelGains<double>::Zero();
    g(nntsmc_gain::beta) = beta;
    g(exponent) = a;
    g(nntsmc_gain::Gamma) = Gamma;
    g(nntsmc_gain::sigma) = sigma;
    g(nntsmc_gain::rho) = rho;
    g(nntsmc_gain::lambda) = lambda;
    g(boundary_layer) = eps;
    g(nntsmc_gain::L0) = L0;
    g(nntsmc_gain::kappa) = kappa;
    g(nntsmc_gain::Delta) = Delta;
    g(dead_zone) = dz;
    g(nntsmc_gain::L_min) = L_min;
    g(nntsmc_gain::L_max) = L_max;
    g(nntsmc_gain::c_min) = c_min;
    g(nntsmc_gain::c_max) = c_max;
    g(nntsmc_gain::w_max) = w_max;
    g(error_floor) = floor;
    g(rbf_width) = width;
    g(rbf_scale_x) = sx;
    g(rbf_scale_v) = sv;
    return g;
  }
};

struct Expected {
  double e, e_dot, k, c_hat, w_norm, L_hat, u;
};

// The NN-TSMC of one channel with the constant neuron and a 2 x 1 grid of Gaussians, centres
// (-1, 0) and (1, 0) of the scaled inputs (x / sx, v / sv), written out from the equations.
struct HandNntsmc {
  NntsmcGains g;
  ControllerStructure s;
  double dt, c_nom, f_nom;
  double c, L, u_f = 0.0, xd_f = 0.0, u_applied = 0.0;
  std::array<double, 3> w{}, w_target{}, phi_f{};
  double c_target;
  bool first = true;

  HandNntsmc(const NntsmcGains& gains, const ControllerStructure& st, double dt_, double c_nom_, double f_nom_)
      : g(gains), s(st), dt(dt_), c_nom(c_nom_), f_nom(f_nom_) {
    c = clip(c_nom, g.c_min, g.c_max);
    w = {c_nom * f_nom, 0.0, 0.0};  // w_hat_0 = -m g on the constant neuron (z)
    w_target = s.leakage_target == LeakageTarget::zero ? std::array<double, 3>{0.0, 0.0, 0.0} : w;
    c_target = s.leakage_target == LeakageTarget::zero ? 0.0 : c;
    L = clip(g.L0, g.L_min, g.L_max);
  }

  std::array<double, 3> basis(double x, double v) const {
    const double zx = x / g.sx, zv = v / g.sv, two_b2 = 2.0 * g.width * g.width;
    return {1.0, std::exp(-((zx + 1.0) * (zx + 1.0) + zv * zv) / two_b2),
            std::exp(-((zx - 1.0) * (zx - 1.0) + zv * zv) / two_b2)};
  }
  static double dot(const std::array<double, 3>& p, const std::array<double, 3>& q) {
    return p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
  }

  Expected step(const Sig& y) {
    const std::array<double, 3> phi = basis(y.x, y.v);
    if (first) {  // x_dot_f(0) = x_dot(0), and the nominal law flew before: u_applied = -w_hat^T phi
      xd_f = y.v;
      u_applied = -dot(w, phi);
      first = false;
    }
    // Estimator (eqs. 15-23).
    const double alpha = std::exp(-dt / g.lambda);
    xd_f = alpha * xd_f + (1.0 - alpha) * y.v;
    const double xdd_f = (1.0 - alpha) / (alpha * dt) * (y.v - xd_f);  // = (x_dot_f,k - x_dot_f,k-1) / dt
    u_f = alpha * u_f + (1.0 - alpha) * u_applied;
    for (int j = 0; j < 3; ++j) phi_f[j] = alpha * phi_f[j] + (1.0 - alpha) * phi[j];
    // W_hat = [c, -w], Phi = [x_ddot_f; phi_f]
    const double u_hat = c * xdd_f - dot(w, phi_f);
    const double e_u = u_f - u_hat;
    const double m_n = g.Delta + xdd_f * xdd_f + dot(phi_f, phi_f);
    c = clip(c + dt * g.Gamma * (xdd_f * e_u / m_n - g.sigma * (c - c_target)), g.c_min, g.c_max);
    // -w follows W_hat's law: d(-w)/dt = Gamma (phi_f e_u / m_n - sigma (-w + w_target))
    for (int j = 0; j < 3; ++j) w[j] = w[j] + dt * g.Gamma * (-phi_f[j] * e_u / m_n - g.sigma * (w[j] - w_target[j]));
    const double wn = std::sqrt(dot(w, w));
    if (wn > g.w_max)
      for (double& wj : w) wj *= g.w_max / wn;

    // Surface and control.
    const double e = y.x - y.xd, e_dot = y.v - y.vd;
    double k, u_eq;
    const double eps_p = s.power_smoothing;
    if (s.surface == SurfaceForm::ntsm) {
      k = e + sig(e_dot, 1.0 / g.a, eps_p) / g.beta;
      u_eq = c * (y.ad - g.beta * g.a * sig(e_dot, 2.0 - 1.0 / g.a, eps_p));
    } else {
      k = e_dot + g.beta * sig(e, g.a, eps_p);
      u_eq = c * (y.ad - g.beta * g.a * std::pow(std::max(std::abs(e), g.floor), g.a - 1.0) * e_dot);
    }
    const double u = u_eq - dot(w, phi) - L * S(s.switching, k, g.eps);
    // Switching gain (eq. 43).
    const double rate = s.adaptation == SwitchingAdaptation::paper
                            ? g.rho * (k + std::abs(k))
                            : g.rho * ((std::abs(k) < g.dz ? 0.0 : std::abs(k)) - g.kappa * (L - g.L0));
    L = clip(L + dt * rate, g.L_min, g.L_max);
    return {e, e_dot, k, c, std::sqrt(dot(w, w)), L, u};
  }
};

struct NntsmcCase {
  const char* name;
  SurfaceForm surface;
  SwitchingAdaptation adaptation;
  SwitchingFunction switching;
  LeakageTarget target;
  double power_smoothing;
  NntsmcGains gains;
  std::vector<Sig> ticks;
  std::vector<double> applied_offset;  // the mixer applied u + offset (clipping)
};

void expect_nntsmc_case(const NntsmcCase& cs) {
  SCOPED_TRACE(cs.name);
  ControllerStructure s;
  s.surface = cs.surface;
  s.adaptation = cs.adaptation;
  s.switching = cs.switching;
  s.leakage_target = cs.target;
  s.power_smoothing = cs.power_smoothing;
  s.rbf_grid_x = 2;
  s.rbf_grid_v = 1;
  s.constant_neuron = true;
  ChannelModel m;
  m.dt = 0.01;
  m.c_nominal = 1.3;
  m.f_nominal = -9.8;
  NntsmcLaw<double> law(s, m);
  const ChannelGains<double> g = cs.gains.vector();
  law.reset(g);
  HandNntsmc hand(cs.gains, s, m.dt, m.c_nominal, m.f_nominal);
  for (std::size_t t = 0; t < cs.ticks.size(); ++t) {
    SCOPED_TRACE("tick " + std::to_string(t + 1));
    const double u = law.compute(g, signal(cs.ticks[t]));
    const Expected x = hand.step(cs.ticks[t]);
    const ChannelTelemetry<double>& tm = law.telemetry();
    EXPECT_CLOSE(u, x.u, "u");
    EXPECT_CLOSE(tm.u, x.u, "telemetry u");
    EXPECT_CLOSE(tm.error, x.e, "e");
    EXPECT_CLOSE(tm.error_rate, x.e_dot, "e_dot");
    EXPECT_CLOSE(tm.sliding, x.k, "k");
    EXPECT_CLOSE(tm.c_hat, x.c_hat, "c_hat");
    EXPECT_CLOSE(tm.w_norm, x.w_norm, "||w_hat||");
    EXPECT_CLOSE(tm.L_hat, x.L_hat, "L_hat");  // after this tick's update
    const double applied = u + cs.applied_offset[t];
    law.observe_applied(applied);
    hand.u_applied = applied;
  }
}

// Four ticks: two with sizeable errors (k of either sign), one with |k| inside the dead zone, one more
// so that the weights learnt on tick 3 act through w_hat^T phi.
std::vector<Sig> standard_ticks() {
  return {{0.30, -0.40, 0.10, 0.20, -0.50},
          {0.35, -0.05, 0.12, 0.25, -0.40},
          {0.121, 0.251, 0.12, 0.25, -0.30},
          {-0.60, 0.90, -0.20, 0.10, 0.70}};
}
std::vector<double> standard_offsets() { return {-0.7, 0.4, -0.25, 0.0}; }

NntsmcCase make_case(const char* name, SurfaceForm surface, SwitchingAdaptation adaptation, SwitchingFunction sw,
                     double eps = 0.5) {
  NntsmcCase c{name, surface, adaptation, sw, LeakageTarget::nominal, 0.0, {}, standard_ticks(), standard_offsets()};
  c.gains.eps = eps;
  return c;
}

TEST(LawEquations, NntsmcNtsmSurfaceLeakageLawSat) {
  // eps = 0.5: k stays inside the boundary layer on ticks 1-3 (sat is linear there).
  expect_nntsmc_case(make_case("ntsm leakage sat", SurfaceForm::ntsm, SwitchingAdaptation::leakage, SwitchingFunction::sat));
}

TEST(LawEquations, NntsmcNtsmSurfaceLeakageLawSatOutsideTheBoundaryLayer) {
  expect_nntsmc_case(make_case("ntsm leakage sat eps 0.02", SurfaceForm::ntsm, SwitchingAdaptation::leakage,
                               SwitchingFunction::sat, 0.02));
}

TEST(LawEquations, NntsmcNtsmSurfacePaperLawTanh) {
  expect_nntsmc_case(make_case("ntsm paper tanh", SurfaceForm::ntsm, SwitchingAdaptation::paper, SwitchingFunction::tanh, 0.1));
}

TEST(LawEquations, NntsmcTsmSurfaceLeakageLawSign) {
  expect_nntsmc_case(make_case("tsm leakage sign", SurfaceForm::tsm, SwitchingAdaptation::leakage, SwitchingFunction::sign));
}

TEST(LawEquations, NntsmcTsmSurfacePaperLawSat) {
  expect_nntsmc_case(make_case("tsm paper sat", SurfaceForm::tsm, SwitchingAdaptation::paper, SwitchingFunction::sat, 0.3));
}

TEST(LawEquations, NntsmcTsmSurfaceBelowTheErrorFloor) {
  // |e| = 1e-4 < error_floor = 1e-3 on tick 2: the singular term uses the floor.
  NntsmcCase c = make_case("tsm floor", SurfaceForm::tsm, SwitchingAdaptation::leakage, SwitchingFunction::sat);
  c.ticks[1] = {0.1201, -0.3, 0.12, 0.25, -0.40};
  c.ticks[2] = {-0.0005, 0.2, 0.0, 0.1, 0.2};
  expect_nntsmc_case(c);
}

TEST(LawEquations, NntsmcLeakageToZeroAndSmoothedPowers) {
  NntsmcCase c = make_case("ntsm zero target smoothed", SurfaceForm::ntsm, SwitchingAdaptation::leakage,
                           SwitchingFunction::tanh, 0.2);
  c.target = LeakageTarget::zero;
  c.power_smoothing = 0.05;
  c.gains.sigma = 2.0;
  expect_nntsmc_case(c);
  NntsmcCase t = make_case("tsm zero target smoothed", SurfaceForm::tsm, SwitchingAdaptation::paper,
                           SwitchingFunction::sign);
  t.target = LeakageTarget::zero;
  t.power_smoothing = 0.05;
  expect_nntsmc_case(t);
}

TEST(LawEquations, NntsmcProjectionsClipTheEstimatesAndTheSwitchingGain) {
  // A tight ball for w_hat, a c_hat window above the nominal value and an L_hat cap just above L0.
  NntsmcCase c = make_case("projections", SurfaceForm::ntsm, SwitchingAdaptation::paper, SwitchingFunction::sat);
  c.gains.w_max = 12.0;    // ||w_0|| = 12.74
  c.gains.c_min = 1.4;     // c_nominal 1.3 starts on the floor
  c.gains.L_max = 1.002;
  expect_nntsmc_case(c);
}

TEST(LawEquations, NntsmcEstimatorLearnsFromTheAppliedInputOverManyTicks) {
  // Twenty ticks of a changing rate with a large applied-minus-commanded offset: the estimator update
  // (eq. 23) with its discrete x_ddot_f, the filtered applied u and m_n, over a longer history.
  NntsmcCase c = make_case("estimator", SurfaceForm::ntsm, SwitchingAdaptation::leakage, SwitchingFunction::sat);
  c.gains.sigma = 0.05;
  c.gains.Gamma = 150.0;  // Gamma dt = 1.5
  c.ticks.clear();
  c.applied_offset.clear();
  for (int t = 0; t < 20; ++t) {
    const double tt = 0.01 * t;
    c.ticks.push_back({0.2 * std::sin(7.0 * tt), 1.4 * std::cos(7.0 * tt) + 0.3 * t * (t % 3 == 0 ? 1.0 : -0.5),
                       0.1 * std::sin(3.0 * tt), 0.3 * std::cos(3.0 * tt), -0.9 * std::sin(3.0 * tt)});
    c.applied_offset.push_back(0.5 * std::cos(1.3 * t) - 0.2);
  }
  expect_nntsmc_case(c);
}

// ---- smc --------------------------------------------------------------------------------------------

TEST(LawEquations, SmcOneStep) {
  // s = e_dot + c e, u = c_nom (x_d_ddot - c e_dot - f_nom) - K S(s)
  for (SwitchingFunction sw : {SwitchingFunction::sat, SwitchingFunction::sign, SwitchingFunction::tanh}) {
    ControllerStructure st;
    st.switching = sw;
    ChannelModel m;
    m.dt = 0.01;
    m.c_nominal = 1.3;
    m.f_nominal = -9.8;
    SmcLaw<double> law(st, m);
    ChannelGains<double> g = ChannelGains<double>::Zero();
    const double c = 3.0, K = 2.5, eps = 0.4;
    g(smc_gain::c) = c;
    g(smc_gain::K) = K;
    g(smc_gain::boundary_layer) = eps;
    law.reset(g);
    for (const Sig& y : {Sig{0.3, -0.4, 0.1, 0.2, -0.5}, Sig{0.1, 0.5, 0.2, 0.2, 0.3}, Sig{0.3, 0.1, 0.1, 0.2, 0.0}}) {
      const double e = y.x - y.xd, e_dot = y.v - y.vd, s = e_dot + c * e;
      const double u = 1.3 * (y.ad - c * e_dot + 9.8) - K * S(sw, s, eps);
      EXPECT_CLOSE(law.compute(g, signal(y)), u, "smc u");
      EXPECT_CLOSE(law.telemetry().sliding, s, "smc s");
      EXPECT_CLOSE(law.telemetry().error, e, "smc e");
      EXPECT_CLOSE(law.telemetry().error_rate, e_dot, "smc e_dot");
      law.observe_applied(u + 1.0);  // ignored by smc
    }
  }
}

TEST(LawEquations, AngleChannelsWrapTheError) {
  ControllerStructure st;
  st.switching = SwitchingFunction::sat;
  ChannelModel m;
  m.c_nominal = 0.013;
  SmcLaw<double> law(st, m);
  ChannelGains<double> g = ChannelGains<double>::Zero();
  g(smc_gain::c) = 2.0;
  g(smc_gain::K) = 0.1;
  g(smc_gain::boundary_layer) = 10.0;
  law.reset(g);
  law.compute(g, signal({3.1, 0.0, -3.1, 0.0, 0.0}, true));
  EXPECT_CLOSE(law.telemetry().error, 6.2 - 2.0 * M_PI, "wrapped yaw error");
}

// ---- annc -------------------------------------------------------------------------------------------

TEST(LawEquations, AnncThreeSteps) {
  // s = e_dot + c e, u = c_nom (x_d_ddot - c e_dot) - w^T phi - K s, w += dt Gamma (phi s - sigma (w - w_0))
  ControllerStructure st;
  st.rbf_grid_x = 2;
  st.rbf_grid_v = 1;
  ChannelModel m;
  m.dt = 0.01;
  m.c_nominal = 1.3;
  m.f_nominal = -9.8;
  AnncLaw<double> law(st, m);
  const double c = 3.0, K = 2.5, Gamma = 30.0, sigma = 0.4, w_max = 100.0, b = 0.8, sx = 2.0, sv = 3.0;
  ChannelGains<double> g = ChannelGains<double>::Zero();
  g(annc_gain::c) = c;
  g(annc_gain::K) = K;
  g(annc_gain::Gamma) = Gamma;
  g(annc_gain::sigma) = sigma;
  g(annc_gain::w_max) = w_max;
  g(annc_gain::rbf_width) = b;
  g(annc_gain::rbf_scale_x) = sx;
  g(annc_gain::rbf_scale_v) = sv;
  law.reset(g);
  const std::array<double, 3> w0{1.3 * -9.8, 0.0, 0.0};
  std::array<double, 3> w = w0;
  for (const Sig& y : standard_ticks()) {
    const double zx = y.x / sx, zv = y.v / sv;
    const std::array<double, 3> phi{1.0, std::exp(-((zx + 1) * (zx + 1) + zv * zv) / (2 * b * b)),
                                    std::exp(-((zx - 1) * (zx - 1) + zv * zv) / (2 * b * b))};
    const double e = y.x - y.xd, e_dot = y.v - y.vd, s = e_dot + c * e;
    const double u = 1.3 * (y.ad - c * e_dot) - (w[0] * phi[0] + w[1] * phi[1] + w[2] * phi[2]) - K * s;
    for (int j = 0; j < 3; ++j) w[j] += 0.01 * Gamma * (phi[j] * s - sigma * (w[j] - w0[j]));
    EXPECT_CLOSE(law.compute(g, signal(y)), u, "annc u");
    EXPECT_CLOSE(law.telemetry().sliding, s, "annc s");
    EXPECT_CLOSE(law.telemetry().w_norm, std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]), "annc ||w||");
  }
}

// ---- pid --------------------------------------------------------------------------------------------

TEST(LawEquations, PidFourSteps) {
  // r_sp = x_d_dot - kp e, r_err = r_sp - x_dot, I = clamp(I + dt r_err), D low-passed with
  // alpha = exp(-dt / tau) from d/dt r_err (0 on the first tick), u = c_nom (x_d_ddot - f_nom + kp_r r_err + ki I + kd D)
  for (double limit : {10.0, 0.004}) {  // the second clamps the integral
    ChannelModel m;
    m.dt = 0.01;
    m.c_nominal = 1.3;
    m.f_nominal = -9.8;
    PidLaw<double> law(ControllerStructure{}, m);
    const double kp = 4.0, kpr = 12.0, ki = 30.0, kd = 0.2, tau = 0.02;
    ChannelGains<double> g = ChannelGains<double>::Zero();
    g(pid_gain::kp) = kp;
    g(pid_gain::kp_rate) = kpr;
    g(pid_gain::ki_rate) = ki;
    g(pid_gain::kd_rate) = kd;
    g(pid_gain::integral_limit) = limit;
    g(pid_gain::derivative_filter_s) = tau;
    law.reset(g);
    double I = 0.0, D = 0.0, last = 0.0;
    bool first = true;
    const double alpha = std::exp(-0.01 / tau);
    for (const Sig& y : standard_ticks()) {
      const double e = y.x - y.xd;
      const double r_err = y.vd - kp * e - y.v;
      if (first) last = r_err;
      first = false;
      I = clip(I + 0.01 * r_err, -limit, limit);
      D = alpha * D + (1.0 - alpha) * (r_err - last) / 0.01;
      last = r_err;
      const double u = 1.3 * (y.ad + 9.8 + kpr * r_err + ki * I + kd * D);
      EXPECT_CLOSE(law.compute(g, signal(y)), u, "pid u, limit " + std::to_string(limit));
      EXPECT_CLOSE(law.telemetry().sliding, r_err, "pid rate error");
    }
  }
}

// ---- outer loop -------------------------------------------------------------------------------------

TEST(LawEquations, OuterLoopThrustDirectionAndCommandFilter) {
  const double dt = 0.01, grav = 9.8;
  CommandFilteredOuterLoop<double> loop(dt, grav);
  OuterLoopGains<double> k;
  const double kp = 2.0, kd = 1.5, tilt_max = 0.6, w = 8.0, z = 0.7, d = 0.25;
  k << kp, kd, tilt_max, w, z, d;
  loop.reset();
  struct In {
    double ex, ey, vx, vy, vxd, vyd, vzd, axd, ayd, azd, yaw;
  };
  const In inputs[] = {{0.3, -0.2, 0.1, 0.4, 1.5, -0.5, 0.2, 0.5, -0.3, 0.2, 0.4},
                       {0.2, -0.1, 0.0, 0.3, 1.4, -0.6, 0.0, 0.4, -0.2, -0.5, 0.5},
                       {-0.5, 0.6, -0.2, 0.1, -0.8, 2.0, -0.3, -0.1, 0.2, 0.1, -2.0},
                       {-9.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},      // beyond tilt_max
                       {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -2.0, 1.0, 0.0, -12.0, 0.3}};   // a_z floored at 0.1 g
  double angle[2] = {0, 0}, rate[2] = {0, 0};
  bool first = true;
  for (const In& in : inputs) {
    const double ax = in.axd + d * in.vxd - kp * in.ex - kd * in.vx, ay = in.ayd + d * in.vyd - kp * in.ey - kd * in.vy;
    const double az = std::max(in.azd + grav + d * in.vzd, 0.1 * grav);
    const double n = std::sqrt(ax * ax + ay * ay + az * az);
    const double c = std::cos(in.yaw), s = std::sin(in.yaw);
    double cmd[2] = {std::asin((ax * s - ay * c) / n), std::atan2(ax * c + ay * s, az)};
    // Unclipped, R(psi, theta, phi) e3 = [c s_th c_ph + s s_ph, s s_th c_ph - c s_ph, c_th c_ph] is a / |a|.
    if (std::abs(cmd[0]) < tilt_max && std::abs(cmd[1]) < tilt_max) {
      const double cph = std::cos(cmd[0]), sph = std::sin(cmd[0]), cth = std::cos(cmd[1]), sth = std::sin(cmd[1]);
      EXPECT_NEAR(c * sth * cph + s * sph, ax / n, 1e-12);
      EXPECT_NEAR(s * sth * cph - c * sph, ay / n, 1e-12);
      EXPECT_NEAR(cth * cph, az / n, 1e-12);
    }
    double acc[2] = {0, 0};
    for (int i = 0; i < 2; ++i) {
      cmd[i] = clip(cmd[i], -tilt_max, tilt_max);
      if (first) {
        angle[i] = cmd[i];
        rate[i] = 0.0;
      } else {
        acc[i] = w * w * (cmd[i] - angle[i]) - 2.0 * z * w * rate[i];
        rate[i] += dt * acc[i];
        angle[i] += dt * rate[i];
      }
    }
    first = false;
    const AttitudeCommand<double> out = loop.step(k, Eigen::Vector2d(in.ex, in.ey), Eigen::Vector2d(in.vx, in.vy),
                                                  Eigen::Vector3d(in.vxd, in.vyd, in.vzd),
                                                  Eigen::Vector3d(in.axd, in.ayd, in.azd), in.yaw);
    for (int i = 0; i < 2; ++i) {
      EXPECT_CLOSE(out.angle(i), angle[i], "angle " + std::to_string(i));
      EXPECT_CLOSE(out.rate(i), rate[i], "rate " + std::to_string(i));
      EXPECT_CLOSE(out.accel(i), acc[i], "accel " + std::to_string(i));
    }
  }
}

// ---- mixer ------------------------------------------------------------------------------------------

VehicleParameters vehicle(RotorLayout layout, std::array<RotorSpin, 4> spin, double d, double b, double kq,
                          double w_min, double w_max) {
  VehicleParameters v;
  v.rotors.layout = layout;
  v.rotors.arm_m = d;
  v.rotors.spin = spin;
  v.thrust_coefficient = b;
  v.torque_coefficient = kq;
  v.rotor_speed_min_radps = w_min;
  v.rotor_speed_max_radps = w_max;
  return v;
}

TEST(LawEquations, MixerPlusFrameInvertsThePapersEq10) {
  // U1 = b sum s_i, U2 = d b (s4 - s2), U3 = d b (s3 - s1), U4 = k (s1 - s2 + s3 - s4), s_i = Omega_i^2.
  const double d = 0.23, b = 0.1, kq = 0.02, floor = 0.5;
  const VehicleParameters v =
      vehicle(RotorLayout::plus, {RotorSpin::cw, RotorSpin::ccw, RotorSpin::cw, RotorSpin::ccw}, d, b, kq, 1.0, 20.0);
  const Mixer mixer(v, floor);
  const double uz = 9.0, u2 = 0.12, u3 = -0.2, u4 = 0.05, roll = 0.3, pitch = -0.2;
  const double U1 = uz / (std::cos(roll) * std::cos(pitch));
  const double A = 0.5 * (U1 / b + u4 / kq), B = 0.5 * (U1 / b - u4 / kq);  // s1 + s3, s2 + s4
  const double s[4] = {0.5 * (A - u3 / (d * b)), 0.5 * (B - u2 / (d * b)), 0.5 * (A + u3 / (d * b)),
                       0.5 * (B + u2 / (d * b))};
  const MixerOutput<double> out = mixer.mix(Eigen::Vector4d(uz, u2, u3, u4), roll, pitch);
  EXPECT_EQ(out.saturated_rotors, 0);
  for (int i = 0; i < 4; ++i) EXPECT_CLOSE(out.rotor_speed_cmd_radps(i), std::sqrt(s[i]), "rotor " + std::to_string(i));
  EXPECT_CLOSE(out.virtual_input_applied(0), uz, "u_z applied");
  EXPECT_CLOSE(out.virtual_input_applied(1), u2, "u_roll applied");
  EXPECT_CLOSE(out.virtual_input_applied(2), u3, "u_pitch applied");
  EXPECT_CLOSE(out.virtual_input_applied(3), u4, "u_yaw applied");

  // Beyond the tilt floor, U1 = u_z / floor; rotor 3 clips at Omega_max and rotor 1 at Omega_min:
  // the applied inputs are eq. 10 of the clipped speeds, u_z times the (floored) tilt.
  const double uz2 = 60.0, u3b = 16.1, roll2 = 1.2;  // s1 + s3 = 1200, s3 - s1 = 700
  const double U1b = uz2 / floor;
  const double Ab = 0.5 * (U1b / b), Bb = 0.5 * (U1b / b);
  double sb[4] = {0.5 * (Ab - u3b / (d * b)), 0.5 * Bb, 0.5 * (Ab + u3b / (d * b)), 0.5 * Bb};
  ASSERT_LT(sb[0], 1.0);
  ASSERT_GT(sb[2], 400.0);
  sb[0] = 1.0;
  sb[2] = 400.0;
  const MixerOutput<double> clipped = mixer.mix(Eigen::Vector4d(uz2, 0.0, u3b, 0.0), roll2, 0.0);
  EXPECT_EQ(clipped.saturated_rotors, 2);
  for (int i = 0; i < 4; ++i) EXPECT_CLOSE(clipped.rotor_speed_cmd_radps(i), std::sqrt(sb[i]), "clipped rotor " + std::to_string(i));
  EXPECT_CLOSE(clipped.virtual_input_applied(0), b * (sb[0] + sb[1] + sb[2] + sb[3]) * floor, "clipped u_z");
  EXPECT_CLOSE(clipped.virtual_input_applied(1), d * b * (sb[3] - sb[1]), "clipped u_roll");
  EXPECT_CLOSE(clipped.virtual_input_applied(2), d * b * (sb[2] - sb[0]), "clipped u_pitch");
  EXPECT_CLOSE(clipped.virtual_input_applied(3), kq * (sb[0] - sb[1] + sb[2] - sb[3]), "clipped u_yaw");
}

TEST(LawEquations, MixerXFrame) {
  // X frame (rotor_layout.hpp): hubs at (+-a, +-a), a = d / sqrt 2, rotors 1 (a, -a), 2 (-a, a), 3 (a, a),
  // 4 (-a, -a); spins ccw, ccw, cw, cw give yaw signs -1, -1, +1, +1. With P = U1/b, Q = U2/(b a),
  // R = U3/(b a), S = U4/k the allocation rows are orthogonal and s = (P h0 + Q h1 + R h2 + S h3) / 4.
  const double d = 0.25, b = 8.5e-6, kq = 1.4e-7;
  const VehicleParameters v =
      vehicle(RotorLayout::x, {RotorSpin::ccw, RotorSpin::ccw, RotorSpin::cw, RotorSpin::cw}, d, b, kq, 100.0, 1100.0);
  const Mixer mixer(v, 0.5);
  const double a = d / std::sqrt(2.0);
  const double uz = 18.0, u2 = 0.3, u3 = -0.25, u4 = 0.04, roll = -0.1, pitch = 0.15;
  const double P = uz / (std::cos(roll) * std::cos(pitch)) / b, Q = u2 / (b * a), R = u3 / (b * a), S4 = u4 / kq;
  const double s[4] = {(P - Q - R - S4) / 4, (P + Q + R - S4) / 4, (P + Q - R + S4) / 4, (P - Q + R + S4) / 4};
  const MixerOutput<double> out = mixer.mix(Eigen::Vector4d(uz, u2, u3, u4), roll, pitch);
  EXPECT_EQ(out.saturated_rotors, 0);
  for (int i = 0; i < 4; ++i) EXPECT_CLOSE(out.rotor_speed_cmd_radps(i), std::sqrt(s[i]), "x rotor " + std::to_string(i));
  EXPECT_CLOSE(out.virtual_input_applied(0), uz, "x u_z");
  EXPECT_NEAR(out.virtual_input_applied(1), u2, 1e-12);
  EXPECT_NEAR(out.virtual_input_applied(2), u3, 1e-12);
  EXPECT_NEAR(out.virtual_input_applied(3), u4, 1e-12);
}

}  // namespace
}  // namespace quadtune
