#pragma once
// A gain set fully defines one controller (docs/controller.md; docs/formats.md §1): its type, its structure, the gains
// of each of the four inner channels, the outer loop of position mode, the nominal vehicle it
// was tuned for, and the control rate. Gains are declared once, in a table per controller type,
// with unit, range and search scale (the PX4 params.yaml idea); the file format, the validation
// and the tuner's search space are all driven by these tables.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <span>
#include <string>

#include "quadtune/runtime/flight_mode.hpp"
#include "quadtune/core/rotor_layout.hpp"
#include "quadtune/core/smooth.hpp"
#include "quadtune/core/strict_json.hpp"
#include "quadtune/core/vehicle.hpp"

namespace quadtune {

enum class ControllerType { nntsmc, smc, annc, pid, se3 };
enum class SurfaceForm { ntsm, tsm };           // docs/controller.md §4, paper eq. 32
enum class SwitchingAdaptation { leakage, paper };  // docs/controller.md §5, paper eq. 43
enum class LeakageTarget { nominal, zero };     // where sigma pulls W_hat (zero: the paper's eq. 23)

const char* to_string(ControllerType t);

struct GainInfo {
  const char* name;
  const char* unit;
  double min;
  double max;
  bool min_inclusive;
  bool max_inclusive;
  bool log_scale;  // positive gains that span decades are searched on a log scale
  const char* description;
};

inline constexpr int kMaxChannelGains = 24;

// Indices into a channel's gain vector, per controller type.
namespace nntsmc_gain {
enum : int {
  beta, exponent, Gamma, sigma, rho, lambda, boundary_layer, L0, kappa, Delta, dead_zone, L_min, L_max,
  c_min, c_max, w_max, error_floor, rbf_width, rbf_scale_x, rbf_scale_v, count
};
}
namespace smc_gain {
enum : int { c, K, boundary_layer, count };
}
namespace annc_gain {
enum : int { c, K, Gamma, sigma, w_max, rbf_width, rbf_scale_x, rbf_scale_v, count };
}
namespace pid_gain {
enum : int { kp, kp_rate, ki_rate, kd_rate, integral_limit, derivative_filter_s, count };
}
namespace outer_gain {
enum : int { kp, kd, tilt_max, filter_omega, filter_zeta, drag_ff, count };
}
// se3 (docs/controller.md §8.1): in channel z and in the outer loop, the position pair k_x, k_v
// (vertical, horizontal); in channels roll, pitch, yaw, the attitude pair k_R, k_Omega per body axis.
namespace se3_gain {
enum : int { proportional, derivative, count };
}

// The gains of one inner channel (0..3: z, roll, pitch, yaw) of a controller type: the same table
// for every channel except se3's (position gains in z, attitude gains in the angles).
std::span<const GainInfo> channel_gain_table(ControllerType type, std::size_t channel);
// The gains of position mode's outer loop: kp, kd, tilt_max, the command filter and the drag
// feedforward; se3's horizontal k_x, k_v.
std::span<const GainInfo> outer_loop_gain_table(ControllerType type);
// Whether a controller type flies in this mode (se3: position only).
bool flies_in_mode(ControllerType type, FlightMode mode);

template <typename T>
using ChannelGains = Eigen::Matrix<T, kMaxChannelGains, 1>;
template <typename T>
using OuterLoopGains = Eigen::Matrix<T, outer_gain::count, 1>;

struct ControllerStructure {
  SurfaceForm surface = SurfaceForm::ntsm;
  SwitchingFunction switching = SwitchingFunction::sat;
  SwitchingAdaptation adaptation = SwitchingAdaptation::leakage;
  LeakageTarget leakage_target = LeakageTarget::nominal;
  int rbf_grid_x = 3;        // Gaussian centres on a grid_x by grid_v grid over [-1, 1]^2 of the scaled inputs
  int rbf_grid_v = 3;
  bool constant_neuron = true;  // phi_0 = 1 (docs/controller.md §2)
  double power_smoothing = 0.0;  // eps of the smoothed sig(x)^p; 0 = exact (smooth.hpp)
  double tilt_cos_floor = 0.5;   // floor of cos(phi) cos(theta) in U1 = u_z / (cos phi cos theta)
};

inline constexpr int kMaxNeurons = 26;  // at most 5 x 5 Gaussians plus the constant neuron

struct Provenance {
  std::string tool;           // "quadtune 0.1.0"
  std::string problem;        // problem name, or "hand-chosen"
  std::string problem_sha256;
  std::string note;
  std::string tuning_json;  // the tuning record (serialised JSON object), empty for hand-chosen gains
  std::string export_json;  // quadtune export's record (serialised JSON object), empty if never exported
};

template <typename T>
struct ControllerGains {
  std::array<ChannelGains<T>, 4> channel;  // z, roll, pitch, yaw
  OuterLoopGains<T> outer;                 // position mode only

  template <typename U>
  ControllerGains<U> cast() const {
    ControllerGains<U> g;
    for (std::size_t i = 0; i < 4; ++i) g.channel[i] = channel[i].template cast<U>();
    g.outer = outer.template cast<U>();
    return g;
  }
};

// The control rates a gain set can be made for, and a flight flown at [Hz].
inline const Range kControlRateRangeHz = Range::closed(10.0, 1e5);

struct GainSet {
  ControllerType type = ControllerType::nntsmc;
  FlightMode mode = FlightMode::attitude;
  double control_rate_hz = 1000.0;
  ControllerStructure structure;
  ControllerGains<double> gains;  // se3 uses 2 of the outer loop's 5 entries (k_x, k_v)
  VehicleParameters nominal;  // the vehicle the gains were made for (`nominal_vehicle` in the file)
  Provenance provenance;
};

}  // namespace quadtune
