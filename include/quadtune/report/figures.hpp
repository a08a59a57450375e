#pragma once
// Figures of a closed-loop flight, drawn by gnuplot (pngcairo terminal) from the trace CSV, after
// the paper's Figs. 3-6: tracking of each channel, tracking error, control inputs and adaptive
// parameters; in position mode also the 3D path and its top view.
//
// The trace's columns are read from its header (names in README.md, "Trace CSV"); the gnuplot
// scripts address columns by these names. Every PNG is written by gnuplot to a temporary beside
// its target and renamed into place.
#include <string>
#include <vector>

namespace quadtune {

struct FigureSet {
  std::vector<std::string> files;  // the PNG paths written, in the order they were drawn
};

// Writes into out_dir (created if needed):
//   tracking.png             measured vs reference of z, roll, pitch, yaw (and x, y in position mode)
//   tracking_error.png       err_<ch> = measured - reference of the same channels
//   control_inputs.png       u_z_N, u_roll_Nm, u_pitch_Nm, u_yaw_Nm, rotor commands (saturation
//                            shaded) and, when present, rotor speeds
//   adaptive_parameters.png  c_hat_<ch>, w_norm_<ch>, L_hat_<ch>: only when at least one exists;
//                            a missing column leaves its panel out
//   path_3d.png, path_top.png  when the position columns ref_x, ref_y exist
// `title` heads every figure (e.g. "paper problem, nntsmc").
// A missing or unreadable CSV, or one lacking a required column, is an InputError naming the file
// and every missing column. gnuplot missing from PATH or failing is a std::runtime_error that
// includes gnuplot's messages.
FigureSet write_flight_figures(const std::string& trace_csv, const std::string& out_dir, const std::string& title);

// Runs gnuplot (without init files) on `script`, which is first written to script_path_for_errors
// so that gnuplot's messages ("file" line N: ...) point into a file one can open. The file is
// removed after a successful run and kept after a failure; the std::runtime_error then names it
// and carries gnuplot's output.
void run_gnuplot(const std::string& script, const std::string& script_path_for_errors);

// Draws one PNG: `body` (plot commands, no terminal or output) runs after
// `set terminal pngcairo size width,height font ",10"` with output to a temporary, which is renamed
// to png_path on success. The script goes to png_path + ".gp.tmp.<pid>" while gnuplot runs.
void render_png(const std::string& png_path, const std::string& body, int width_px = 1000, int height_px = 800);

// True when an executable `gnuplot` is on PATH.
bool gnuplot_on_path();

// `text` as a gnuplot single-quoted string literal (no escapes are interpreted inside; ' doubles).
std::string gnuplot_quote(const std::string& text);

}  // namespace quadtune
