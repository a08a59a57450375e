// Flight figures: synthetic closed-loop traces (attitude mode with a sinusoidal reference, position
// mode on a circle, a baseline without adaptive columns) give the expected PNGs; bad input throws.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "quadtune/core/strict_json.hpp"
#include "quadtune/report/figures.hpp"

namespace quadtune {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kInner = {"z", "roll", "pitch", "yaw"};

struct TraceOptions {
  bool position_mode = false;
  // Prefixes of the adaptive columns written for every channel ("c_hat_", "w_norm_", "L_hat_", "s_").
  std::vector<std::string> adaptive = {"c_hat_", "w_norm_", "L_hat_", "s_"};
  std::vector<std::string> drop;                                 // columns left out
  std::map<std::string, std::function<double(double)>> replace;  // columns given other values
  int rows = 2001;
  double rate_hz = 200.0;
};

// By default a 10 s flight at 200 Hz: the error decays from a disturbed start, the adaptive
// estimates settle.
std::string synthetic_trace(const TraceOptions& o) {
  std::vector<std::string> names;
  std::vector<std::function<double(double)>> values;
  auto add = [&](const std::string& name, std::function<double(double)> f) {
    for (const auto& d : o.drop) {
      if (d == name) return;
    }
    names.push_back(name);
    const auto r = o.replace.find(name);
    values.push_back(r == o.replace.end() ? std::move(f) : r->second);
  };
  const auto decay = [](double t, double a, double w) { return a * std::exp(-1.5 * t) * std::cos(w * t); };
  // References: attitude mode, sinusoids; position mode, a circle of radius 1 m at 1.5 m height.
  const auto ref_x = [](double t) { return std::cos(0.6 * t); };
  const auto ref_y = [](double t) { return std::sin(0.6 * t); };
  const auto ref_z = [&](double t) { return o.position_mode ? 1.5 : 1.0 + 0.5 * std::sin(0.5 * t); };
  const auto ref_roll = [&](double t) { return o.position_mode ? 0.037 * std::sin(0.6 * t) : 0.1 * std::sin(t); };
  const auto ref_pitch = [&](double t) { return o.position_mode ? 0.037 * std::cos(0.6 * t) : 0.1 * std::cos(t); };
  const auto ref_yaw = [&](double t) { return o.position_mode ? 0.0 : 0.2 * std::sin(0.3 * t); };
  const auto err_x = [&](double t) { return decay(t, -1.0, 1.0); };
  const auto err_y = [&](double t) { return decay(t, 0.3, 2.0); };
  const auto err_z = [&](double t) { return decay(t, -0.2, 2.0) + 0.002 * std::sin(9 * t); };
  const auto err_roll = [&](double t) { return decay(t, 0.05, 3.0) + 0.001 * std::sin(11 * t); };
  const auto err_pitch = [&](double t) { return decay(t, -0.04, 3.5) + 0.001 * std::cos(13 * t); };
  const auto err_yaw = [&](double t) { return decay(t, 0.02, 2.5); };

  add("time_s", [](double t) { return t; });
  add("x_m", [&](double t) { return o.position_mode ? ref_x(t) + err_x(t) : 0.01 * t; });
  add("y_m", [&](double t) { return o.position_mode ? ref_y(t) + err_y(t) : -0.005 * t; });
  add("z_m", [&](double t) { return ref_z(t) + err_z(t); });
  for (const char* v : {"vx_mps", "vy_mps", "vz_mps"}) add(v, [](double) { return 0.0; });
  add("qw", [](double) { return 1.0; });
  for (const char* q : {"qx", "qy", "qz"}) add(q, [](double) { return 0.0; });
  add("roll_rad", [&](double t) { return ref_roll(t) + err_roll(t); });
  add("pitch_rad", [&](double t) { return ref_pitch(t) + err_pitch(t); });
  add("yaw_rad", [&](double t) { return ref_yaw(t) + err_yaw(t); });
  for (const char* w : {"p_radps", "q_radps", "r_radps"}) add(w, [](double) { return 0.0; });
  for (int i = 0; i < 4; ++i) {
    add("omega" + std::to_string(i + 1) + "_radps",
        [i](double t) { return 620.0 + 40.0 * std::exp(-t) * std::sin(4 * t + i) + 8.0 * std::sin(0.5 * t + i); });
  }
  const std::vector<std::function<double(double)>> refs = {ref_z, ref_roll, ref_pitch, ref_yaw};
  const std::vector<std::function<double(double)>> errs = {err_z, err_roll, err_pitch, err_yaw};
  for (std::size_t c = 0; c < kInner.size(); ++c) {
    add("ref_" + kInner[c], refs[c]);
    add("err_" + kInner[c], errs[c]);
  }
  if (o.position_mode) {
    add("ref_x", ref_x);
    add("ref_y", ref_y);
    add("err_x", err_x);
    add("err_y", err_y);
  }
  add("u_z_N", [](double t) { return 14.7 + 3.0 * std::exp(-2 * t) * std::cos(5 * t); });
  add("u_roll_Nm", [](double t) { return 0.08 * std::exp(-t) * std::sin(6 * t) + 0.01 * std::sin(t); });
  add("u_pitch_Nm", [](double t) { return -0.07 * std::exp(-t) * std::sin(5 * t) + 0.01 * std::cos(t); });
  add("u_yaw_Nm", [](double t) { return 0.01 * std::exp(-t) * std::cos(4 * t); });
  for (int i = 0; i < 4; ++i) {
    add("cmd" + std::to_string(i + 1) + "_radps", [i](double t) {
      return std::min(800.0, 620.0 + 250.0 * std::exp(-t) * std::sin(4 * t + i) + 8.0 * std::sin(0.5 * t + i));
    });
  }
  add("saturated", [](double t) { return t > 0.2 && t < 0.45 ? 1.0 : 0.0; });
  const std::vector<double> c_star = {1.2, 0.05, 0.06, 0.1};
  for (std::size_t c = 0; c < kInner.size(); ++c) {
    for (const auto& prefix : o.adaptive) {
      const double k = static_cast<double>(c + 1);
      std::function<double(double)> f;
      if (prefix == "c_hat_") f = [=](double t) { return c_star[c] * (0.7 + 0.3 * (1 - std::exp(-0.8 * t))); };
      if (prefix == "w_norm_") f = [=](double t) { return 0.5 * k * (1 - std::exp(-t)) + 0.02 * std::sin(3 * t); };
      if (prefix == "L_hat_") f = [=](double t) { return 0.1 * k + 0.4 * (1 - std::exp(-2 * t)); };
      if (prefix == "s_") f = [=](double t) { return std::exp(-2 * t) * std::cos(k * t); };
      add(prefix + kInner[c], f);
    }
  }

  std::ostringstream out;
  out.precision(10);
  for (std::size_t i = 0; i < names.size(); ++i) out << (i ? "," : "") << names[i];
  out << "\n";
  for (int k = 0; k < o.rows; ++k) {
    const double t = k / o.rate_hz;
    for (std::size_t i = 0; i < values.size(); ++i) out << (i ? "," : "") << values[i](t);
    out << "\n";
  }
  return out.str();
}

// Per process: two test runs at once (two checkouts on one machine) must not share a directory.
std::string fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(testing::TempDir()) / ("quadtune_figures_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

std::string write_trace(const std::string& dir, const TraceOptions& o) {
  const std::string path = dir + "/trace.csv";
  std::ofstream(path) << synthetic_trace(o);
  return path;
}

// The file exists, starts with the PNG signature and is more than a blank canvas.
void expect_png(const std::string& path) {
  SCOPED_TRACE(path);
  ASSERT_TRUE(fs::is_regular_file(path));
  std::ifstream in(path, std::ios::binary);
  char signature[8] = {};
  in.read(signature, 8);
  EXPECT_EQ(std::string(signature, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_GT(fs::file_size(path), 20000u);
}

std::vector<std::string> names_in(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::vector<std::string> paths(const std::string& dir, const std::vector<std::string>& names) {
  std::vector<std::string> out;
  for (const auto& n : names) out.push_back((fs::path(dir) / n).string());
  return out;
}

#define REQUIRE_GNUPLOT() \
  if (!gnuplot_on_path()) GTEST_SKIP() << "gnuplot is not on PATH (scripts/setup.sh installs gnuplot-nox)"

TEST(FlightFigures, AttitudeTraceGivesTrackingErrorInputsAndAdaptiveFigures) {
  REQUIRE_GNUPLOT();
  const std::string dir = fresh_dir("attitude");
  const std::string trace = write_trace(dir, {});
  const std::string out = dir + "/figures";  // created by the call
  const FigureSet set = write_flight_figures(trace, out, "synthetic problem, nntsmc");
  const std::vector<std::string> expected = {"tracking.png", "tracking_error.png", "control_inputs.png",
                                             "adaptive_parameters.png"};
  EXPECT_EQ(set.files, paths(out, expected));
  for (const auto& f : set.files) expect_png(f);
  // Only the PNGs remain: no temporaries, no scripts.
  EXPECT_EQ(names_in(out), (std::vector<std::string>{"adaptive_parameters.png", "control_inputs.png", "tracking.png",
                                                     "tracking_error.png"}));
}

TEST(FlightFigures, PositionTraceAddsThe3dPathAndTopView) {
  REQUIRE_GNUPLOT();
  const std::string dir = fresh_dir("position");
  TraceOptions o;
  o.position_mode = true;
  const FigureSet set = write_flight_figures(write_trace(dir, o), dir, "circle, nntsmc");
  const std::vector<std::string> expected = {"tracking.png",       "tracking_error.png",
                                             "control_inputs.png", "adaptive_parameters.png",
                                             "path_3d.png",        "path_top.png"};
  EXPECT_EQ(set.files, paths(dir, expected));
  for (const auto& f : set.files) expect_png(f);
}

TEST(FlightFigures, BaselineTraceWithoutAdaptiveColumnsHasNoAdaptiveFigure) {
  REQUIRE_GNUPLOT();
  const std::string dir = fresh_dir("baseline");
  TraceOptions o;
  o.adaptive = {};
  const FigureSet set = write_flight_figures(write_trace(dir, o), dir, "synthetic problem, pid");
  EXPECT_EQ(set.files, paths(dir, {"tracking.png", "tracking_error.png", "control_inputs.png"}));
  for (const auto& f : set.files) expect_png(f);
  EXPECT_FALSE(fs::exists(dir + "/adaptive_parameters.png"));
}

TEST(FlightFigures, SomeAdaptiveColumnsGiveAFigureWithThosePanelsOnly) {
  REQUIRE_GNUPLOT();
  const std::string dir = fresh_dir("partial");
  TraceOptions o;
  o.adaptive = {"L_hat_", "s_"};  // an adaptive-gain SMC: no neural network, no c estimate
  o.drop = {"L_hat_yaw", "saturated", "omega1_radps"};
  const FigureSet set = write_flight_figures(write_trace(dir, o), dir, "synthetic problem, smc");
  ASSERT_EQ(set.files.size(), 4u);
  expect_png(dir + "/adaptive_parameters.png");
}

TEST(FlightFigures, AnEstimateWithoutFiniteValuesIsDrawnAsAnEmptyFrame) {
  REQUIRE_GNUPLOT();
  const std::string dir = fresh_dir("nan");
  TraceOptions o;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  o.replace["c_hat_z"] = [nan](double) { return nan; };                       // diverged from the start
  o.replace["err_yaw"] = [nan](double t) { return t < 5 ? 0.01 * t : nan; };  // diverged half way
  o.replace["u_yaw_Nm"] = [](double) { return 0.0; };                         // constant
  const FigureSet set = write_flight_figures(write_trace(dir, o), dir, "diverged");
  ASSERT_EQ(set.files.size(), 4u);
  for (const auto& f : set.files) expect_png(f);
}

// 60 s at 1 kHz with a chattering torque: gnuplot draws the min/max envelope of each column.
TEST(FlightFigures, LongChatteringTraceIsDrawn) {
  REQUIRE_GNUPLOT();
  const std::string dir = fresh_dir("long");
  TraceOptions o;
  o.position_mode = true;
  o.rows = 60001;
  o.rate_hz = 1000.0;
  o.replace["u_roll_Nm"] = [](double t) {
    return 0.02 * std::sin(t) + (std::fmod(t * 1000.0, 2.0) < 1.0 ? 0.03 : -0.03);
  };
  const FigureSet set = write_flight_figures(write_trace(dir, o), dir, "long flight");
  ASSERT_EQ(set.files.size(), 6u);
  for (const auto& f : set.files) expect_png(f);
  EXPECT_EQ(names_in(dir).size(), 7u);  // the six PNGs and the trace: no temporaries
  fs::remove(dir + "/trace.csv");       // 35 MB
}

TEST(FlightFigures, ANonNumericCellIsAnErrorNamingLineAndColumn) {
  const std::string dir = fresh_dir("bad_cell");
  std::string text = synthetic_trace({});
  // Line 4 (the third data row): its fourth cell, z_m.
  std::size_t at = 0;
  for (int line = 1; line < 4; ++line) at = text.find('\n', at) + 1;
  for (int cell = 0; cell < 3; ++cell) at = text.find(',', at) + 1;
  text.replace(at, text.find(',', at) - at, "1.2.3");
  const std::string path = dir + "/trace.csv";
  std::ofstream(path) << text;
  try {
    write_flight_figures(path, dir + "/out", "t");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("trace.csv: line 4: column z_m: \"1.2.3\" is not a number"), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

TEST(FlightFigures, MissingTraceThrowsNamingTheFile) {
  const std::string dir = fresh_dir("missing");
  try {
    write_flight_figures(dir + "/no_such_trace.csv", dir + "/out", "t");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_trace.csv: cannot open"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

TEST(FlightFigures, MissingRequiredColumnsAreNamed) {
  const std::string dir = fresh_dir("columns");
  TraceOptions o;
  o.drop = {"err_roll", "u_yaw_Nm"};
  try {
    write_flight_figures(write_trace(dir, o), dir + "/out", "t");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("missing column(s) "), std::string::npos) << message;
    EXPECT_NE(message.find("err_roll"), std::string::npos) << message;
    EXPECT_NE(message.find("u_yaw_Nm"), std::string::npos) << message;
  }
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

TEST(FlightFigures, HalfThePositionColumnsIsAnError) {
  const std::string dir = fresh_dir("half_position");
  TraceOptions o;
  o.position_mode = true;
  o.drop = {"err_y"};
  EXPECT_THROW(write_flight_figures(write_trace(dir, o), dir + "/out", "t"), InputError);
}

TEST(FlightFigures, HeaderOnlyTraceIsAnError) {
  const std::string dir = fresh_dir("header_only");
  const std::string path = dir + "/trace.csv";
  std::ofstream(path) << "time_s,z_m\n";
  EXPECT_THROW(write_flight_figures(path, dir + "/out", "t"), InputError);
}

TEST(RunGnuplot, AFailingScriptThrowsWithGnuplotsMessageAndKeepsTheScript) {
  REQUIRE_GNUPLOT();
  const std::string dir = fresh_dir("gnuplot_error");
  const std::string script = dir + "/bad.gp";
  try {
    run_gnuplot("set terminal dumb\nplot sin(x) lw undefined_width\n", script);
    FAIL() << "expected a runtime_error";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("undefined_width"), std::string::npos) << message;
    EXPECT_NE(message.find(script), std::string::npos) << message;
  }
  EXPECT_TRUE(fs::exists(script));
}

TEST(RunGnuplot, RenderPngWritesOnlyTheImage) {
  REQUIRE_GNUPLOT();
  const std::string dir = fresh_dir("render");
  render_png(dir + "/curve.png", "set title 'it''s a sine: a_b'\nplot sin(x) title 'sin'\n", 640, 480);
  expect_png(dir + "/curve.png");
  EXPECT_EQ(names_in(dir), std::vector<std::string>{"curve.png"});
}

TEST(RunGnuplot, NoGnuplotOnPathIsAnErrorNamingThePackage) {
  const char* saved = std::getenv("PATH");
  const std::string path = saved == nullptr ? "" : saved;
  ::setenv("PATH", "/nonexistent", 1);
  std::string message;
  try {
    run_gnuplot("print 1\n", fresh_dir("no_gnuplot") + "/s.gp");
  } catch (const std::runtime_error& e) {
    message = e.what();
  }
  ::setenv("PATH", path.c_str(), 1);
  EXPECT_NE(message.find("gnuplot is not on PATH"), std::string::npos) << message;
  EXPECT_NE(message.find("gnuplot-nox"), std::string::npos) << message;
}

TEST(GnuplotQuote, DoublesSingleQuotesAndDropsNewlines) {
  EXPECT_EQ(gnuplot_quote("it's"), "'it''s'");
  EXPECT_EQ(gnuplot_quote("a\\b\nc"), "'a\\bc'");
}

}  // namespace
}  // namespace quadtune
