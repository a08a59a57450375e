#pragma once
// The runtime controller, exactly as deployed: a pure class with reset() and
//   step(measurement, reference) -> rotor speed commands
// no I/O, no allocation after construction (a test proves it), templated on the scalar so it runs
// in double, float and ceres::Jet, with T-typed gains. One class flies every controller type: the
// channel laws differ (nntsmc_law.hpp, baseline_laws.hpp), the outer loop and mixer are shared.
// The geometric se3 baseline (se3_law.hpp) is one law for the whole vehicle instead: position and
// attitude together, its thrust and torques allocated without tilt compensation.
//
// Per tick:
//   position mode: the outer loop turns the x, y errors into roll and pitch references, with
//   their derivatives from the reference's flat outputs or from a command filter
//   each inner channel (z, roll, pitch, yaw) computes its virtual input u_i
//   the mixer turns u into rotor commands, and each channel learns the u actually applied
// A non-finite measurement, reference or command holds the last command (and is flagged)
// instead of passing a NaN to the motors.
#include <array>
#include <memory>
#include <stdexcept>

#include "quadtune/runtime/baseline_laws.hpp"
#include "quadtune/runtime/measurement.hpp"
#include "quadtune/runtime/mixer.hpp"
#include "quadtune/runtime/nntsmc_law.hpp"
#include "quadtune/runtime/outer_loop.hpp"
#include "quadtune/runtime/reference_sample.hpp"
#include "quadtune/runtime/se3_law.hpp"

namespace quadtune {

template <typename T>
struct ControllerTelemetry {
  std::array<ChannelTelemetry<T>, 4> channel;  // z, roll, pitch, yaw
  Eigen::Matrix<T, 4, 1> inner_reference = Eigen::Matrix<T, 4, 1>::Zero();  // z_d, phi_d, theta_d, psi_d
  Eigen::Matrix<T, 2, 1> horizontal_error = Eigen::Matrix<T, 2, 1>::Zero(); // position mode: x - x_d, y - y_d
  Eigen::Matrix<T, 4, 1> virtual_input_cmd = Eigen::Matrix<T, 4, 1>::Zero();
  Eigen::Matrix<T, 4, 1> virtual_input_applied = Eigen::Matrix<T, 4, 1>::Zero();
  Eigen::Matrix<T, 4, 1> rotor_speed_cmd_radps = Eigen::Matrix<T, 4, 1>::Zero();
  int saturated_rotors = 0;
  bool tilt_floor_active = false;  // the mixer's tilt compensation hit tilt_cos_floor this tick
  bool input_fault = false;
};

template <typename T>
class QuadrotorController {
 public:
  // The gain set gives structure, nominal vehicle, rate and mode; `gains` may differ from the
  // set's own (the tuner passes T-typed candidates).
  QuadrotorController(const GainSet& set, const ControllerGains<T>& gains)
      : set_(set),
        gains_(gains),
        mixer_(set.nominal, set.structure.tilt_cos_floor),
        outer_(1.0 / set.control_rate_hz, set.nominal.gravity_mps2),
        se3_(set.nominal) {
    if (!flies_in_mode(set.type, set.mode))
      throw std::invalid_argument(std::string("controller ") + to_string(set.type) + " does not fly in " +
                                  to_string(set.mode) + " mode");
    const Eigen::Vector4d c = set.nominal.nominal_c();
    for (int i = 0; i < 4; ++i) {
      ChannelModel m;
      m.dt = 1.0 / set.control_rate_hz;
      m.c_nominal = c(i);
      m.f_nominal = i == 0 ? -set.nominal.gravity_mps2 : 0.0;
      laws_[static_cast<std::size_t>(i)] = make_law(set.type, set.structure, m);
    }
    reset();
  }
  explicit QuadrotorController(const GainSet& set) : QuadrotorController(set, set.gains.template cast<T>()) {}

  void reset() {
    for (std::size_t i = 0; i < 4; ++i)
      if (laws_[i]) laws_[i]->reset(gains_.channel[i]);
    outer_.reset();
    se3_.reset();
    telemetry_ = ControllerTelemetry<T>();
    // Before the first tick: the rotors at hover.
    const double hover = set_.nominal.hover_rotor_speed_radps();
    last_command_.setConstant(T(hover));
  }

  const Eigen::Matrix<T, 4, 1>& step(const Measurement<T>& y, const ReferenceSample<T>& r) {
    if (!all_finite(y, r)) {
      telemetry_.input_fault = true;
      return last_command_;
    }
    telemetry_.input_fault = false;
    if (set_.type == ControllerType::se3) return step_se3(y, r);
    std::array<ChannelSignal<T>, 4> channel;
    if (set_.mode == FlightMode::attitude) {
      // References [z, roll, pitch, yaw] directly (the paper's case).
      channel[0] = {y.position_W_m(2), y.velocity_W_mps(2), r.value(0), r.rate(0), r.accel(0), false};
      for (int i = 1; i < 4; ++i)
        channel[static_cast<std::size_t>(i)] = {y.euler_rad(i - 1), y.euler_rate_radps(i - 1), r.value(i), r.rate(i),
                                                r.accel(i), i == 3};
    } else {
      // References [x, y, z, yaw]: the outer loop makes the roll and pitch references.
      const Eigen::Matrix<T, 2, 1> e(y.position_W_m(0) - r.value(0), y.position_W_m(1) - r.value(1));
      const Eigen::Matrix<T, 2, 1> e_dot(y.velocity_W_mps(0) - r.rate(0), y.velocity_W_mps(1) - r.rate(1));
      const Eigen::Matrix<T, 3, 1> vel_d(r.rate(0), r.rate(1), r.rate(2));
      const Eigen::Matrix<T, 3, 1> accel_d(r.accel(0), r.accel(1), r.accel(2));
      // A reference smooth to snap feeds the attitude channels from its flat outputs (§7.2);
      // any other goes through the command filter (§7.1).
      const AttitudeCommand<T> att =
          r.flat ? outer_.step_flat(gains_.outer, e, e_dot, vel_d, accel_d, r.jerk.template head<3>(),
                                    r.snap.template head<3>(), r.value(3), r.rate(3), r.accel(3))
                 : outer_.step(gains_.outer, e, e_dot, vel_d, accel_d, r.value(3));
      telemetry_.horizontal_error = e;
      channel[0] = {y.position_W_m(2), y.velocity_W_mps(2), r.value(2), r.rate(2), r.accel(2), false};
      for (int i = 0; i < 2; ++i)
        channel[static_cast<std::size_t>(i + 1)] = {y.euler_rad(i), y.euler_rate_radps(i), att.angle(i), att.rate(i),
                                                    att.accel(i), false};
      channel[3] = {y.euler_rad(2), y.euler_rate_radps(2), r.value(3), r.rate(3), r.accel(3), true};
    }
    Eigen::Matrix<T, 4, 1> u;
    for (std::size_t i = 0; i < 4; ++i) {
      u(static_cast<int>(i)) = laws_[i]->compute(gains_.channel[i], channel[i]);
      telemetry_.inner_reference(static_cast<int>(i)) = channel[i].ref;
    }
    const MixerOutput<T> mixed = mixer_.mix(u, y.euler_rad(0), y.euler_rad(1));
    if (!finite_vector(mixed.rotor_speed_cmd_radps)) {  // a NaN never reaches the motors
      telemetry_.input_fault = true;
      return last_command_;
    }
    for (std::size_t i = 0; i < 4; ++i) {
      laws_[i]->observe_applied(mixed.virtual_input_applied(static_cast<int>(i)));
      telemetry_.channel[i] = laws_[i]->telemetry();
    }
    telemetry_.virtual_input_cmd = u;
    telemetry_.virtual_input_applied = mixed.virtual_input_applied;
    telemetry_.rotor_speed_cmd_radps = mixed.rotor_speed_cmd_radps;
    telemetry_.saturated_rotors = mixed.saturated_rotors;
    telemetry_.tilt_floor_active = mixed.tilt_floor_active;
    last_command_ = mixed.rotor_speed_cmd_radps;
    return last_command_;
  }

  const ControllerTelemetry<T>& telemetry() const { return telemetry_; }
  const GainSet& gain_set() const { return set_; }

 private:
  // The se3 law (§8.1): its wrench to the mixer as it is; the telemetry reports the errors in the
  // inner channels' terms (z; roll, pitch, yaw against R_d's Z-Y-X angles).
  const Eigen::Matrix<T, 4, 1>& step_se3(const Measurement<T>& y, const ReferenceSample<T>& r) {
    const Se3Output<T> o = se3_.compute(gains_, y, r);
    const MixerOutput<T> mixed = mixer_.allocate(o.wrench);
    if (!finite_vector(mixed.rotor_speed_cmd_radps)) {
      telemetry_.input_fault = true;
      return last_command_;
    }
    se3_.observe_applied(mixed.virtual_input_applied(0));
    const Eigen::Vector4d c = set_.nominal.nominal_c();
    telemetry_.horizontal_error = o.e_x.template head<2>();
    telemetry_.inner_reference << r.value(2), o.euler_d(0), o.euler_d(1), r.value(3);
    telemetry_.channel[0] = {o.e_x(2), o.e_v(2), T(0.0), T(c(0)), T(0.0), T(0.0), o.wrench(0)};
    for (int i = 1; i < 4; ++i) {
      const T e = i == 3 ? wrap_angle(y.euler_rad(2) - o.euler_d(2)) : y.euler_rad(i - 1) - o.euler_d(i - 1);
      telemetry_.channel[static_cast<std::size_t>(i)] = {
          e, y.euler_rate_radps(i - 1) - o.euler_rate_d(i - 1), o.e_R(i - 1), T(c(i)), T(0.0), T(0.0), o.wrench(i)};
    }
    telemetry_.virtual_input_cmd = o.wrench;
    telemetry_.virtual_input_applied = mixed.virtual_input_applied;
    telemetry_.rotor_speed_cmd_radps = mixed.rotor_speed_cmd_radps;
    telemetry_.saturated_rotors = mixed.saturated_rotors;
    telemetry_.tilt_floor_active = false;
    last_command_ = mixed.rotor_speed_cmd_radps;
    return last_command_;
  }

  static std::unique_ptr<ChannelLaw<T>> make_law(ControllerType type, const ControllerStructure& s, const ChannelModel& m) {
    switch (type) {
      case ControllerType::nntsmc: return std::make_unique<NntsmcLaw<T>>(s, m);
      case ControllerType::smc: return std::make_unique<SmcLaw<T>>(s, m);
      case ControllerType::annc: return std::make_unique<AnncLaw<T>>(s, m);
      case ControllerType::pid: return std::make_unique<PidLaw<T>>(s, m);
      case ControllerType::se3: return nullptr;  // one law for the whole vehicle (se3_)
    }
    throw std::invalid_argument("unknown controller type");
  }

  template <typename V>
  static bool finite_vector(const V& v) {
    using std::isfinite;
    for (int i = 0; i < v.size(); ++i)
      if (!isfinite(v(i))) return false;
    return true;
  }
  static bool all_finite(const Measurement<T>& y, const ReferenceSample<T>& r) {
    return finite_vector(y.position_W_m) && finite_vector(y.velocity_W_mps) && finite_vector(y.euler_rad) &&
           finite_vector(y.euler_rate_radps) && finite_vector(r.value) && finite_vector(r.rate) &&
           finite_vector(r.accel) && finite_vector(r.jerk) && finite_vector(r.snap);
  }

  GainSet set_;
  ControllerGains<T> gains_;
  Mixer mixer_;
  CommandFilteredOuterLoop<T> outer_;
  Se3Law<T> se3_;
  std::array<std::unique_ptr<ChannelLaw<T>>, 4> laws_;  // null for se3
  ControllerTelemetry<T> telemetry_;
  Eigen::Matrix<T, 4, 1> last_command_;
};

}  // namespace quadtune
