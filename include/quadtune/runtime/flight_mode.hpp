#pragma once
// The two ways the controller is flown (docs/controller.md §7):
//   attitude  the paper's case: references z_d, phi_d, theta_d, psi_d given directly;
//   position  what users fly: references x_d, y_d, z_d, psi_d; an outer loop on x, y produces
//             phi_d, theta_d through a command filter.
// A reference sample's four channels are [z, roll, pitch, yaw] in attitude mode and
// [x, y, z, yaw] in position mode.
#include <array>
#include <string>

namespace quadtune {

enum class FlightMode { attitude, position };

inline const char* to_string(FlightMode mode) { return mode == FlightMode::attitude ? "attitude" : "position"; }

// Channel names of a reference sample, as used in files and CSV columns.
inline std::array<std::string, 4> reference_channel_names(FlightMode mode) {
  if (mode == FlightMode::attitude) return {"z", "roll", "pitch", "yaw"};
  return {"x", "y", "z", "yaw"};
}

// The controller's four inner channels (the paper's x = [z, phi, theta, psi], eq. 11).
inline std::array<std::string, 4> inner_channel_names() { return {"z", "roll", "pitch", "yaw"}; }

}  // namespace quadtune
