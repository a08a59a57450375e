// Each exported header compiles alone: no include path but the headers' directory, nothing but the
// standard library, warnings as errors (tests/CMakeLists.txt), and its values are constants.
#include "paper_double.hpp"
#include "paper_float.hpp"
#include "crazyflie2_circle_double.hpp"
#include "crazyflie2_circle_se3_double.hpp"

static_assert(paper_double::kConfig.control_rate_hz == 1000.0, "a constexpr aggregate");
static_assert(sizeof(paper_float::Scalar) == 4, "the float header holds floats");
static_assert(crazyflie2_circle_double::kConfig.outer_loop.kp > 0.0, "position mode carries its outer loop");
