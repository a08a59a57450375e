#pragma once
// Figures of a closed-loop flight, drawn by gnuplot (pngcairo, 1000x800) from the trace CSV, after
// the paper's Figs. 3-6: tracking of each channel, tracking error, control inputs and adaptive
// parameters; in position mode also the 3D path and its top view.
//
// The trace's columns are found by their header names (docs/formats.md §10.4). gnuplot reads a
// reduced copy holding only the plotted columns: at most 2000 min/max pairs per column over time,
// so a long 1 kHz flight draws in about a second and sliding-mode chattering still shows as the
// band it is. A column with no finite value at all (an estimate that is NaN from the start) is
// drawn as an empty frame that says so. Every PNG is written by gnuplot to a temporary beside its
// target and renamed into place; no temporary is left behind.
#include <string>
#include <vector>

namespace quadtune {

struct FigureSet {
  std::vector<std::string> files;  // the PNG paths written, in the order they were drawn
};

// Writes into out_dir (created if needed):
//   tracking.png             measured vs reference of z, roll, pitch, yaw (2x2), or in position mode
//                            x, y, z | roll, pitch, yaw (3x2; roll and pitch references come from
//                            the outer loop)
//   tracking_error.png       err_<ch> = measured - reference of the same channels
//   control_inputs.png       u_z_N, u_roll_Nm, u_pitch_Nm, u_yaw_Nm, rotor commands (the ticks with
//                            saturated = 1 shaded, and in the legend only if there are any) and,
//                            when omega1..4_radps exist, rotor speeds
//   adaptive_parameters.png  c_hat_<ch>, w_norm_<ch>, L_hat_<ch> (rows: channels, columns:
//                            parameters); only when at least one exists; a missing column leaves
//                            its panel out
//   path_3d.png, path_top.png  when the position columns ref_x, ref_y, err_x, err_y exist
// `title` heads every figure (e.g. "paper problem, nntsmc").
// Required: time_s, x_m, y_m, z_m, roll_rad, pitch_rad, yaw_rad, ref_/err_ of z, roll, pitch, yaw,
// the four u_ columns and cmd1..4_radps. A missing or empty CSV, a missing required column (all
// are named), a row of the wrong width or a cell that is not a number is an InputError naming the
// file (and line and column); nothing is written then. gnuplot missing from PATH or failing is a
// std::runtime_error that includes gnuplot's messages.
FigureSet write_flight_figures(const std::string& trace_csv, const std::string& out_dir, const std::string& title);

// The convergence of a tuning run: best cost so far and every evaluation's cost against the
// evaluation number, log scale, from the history CSV (columns evaluation and cost).
void write_convergence_figure(const std::string& history_csv, const std::string& png_path, const std::string& title);

// Runs gnuplot (without init files) on `script`, which is first written to script_path_for_errors
// so that gnuplot's messages ("file" line N: ...) point into a file one can open. The file is
// removed after a successful run and kept after a failure; the std::runtime_error then names it
// and carries gnuplot's output (stdout and stderr).
void run_gnuplot(const std::string& script, const std::string& script_path_for_errors);

// Draws one PNG: `body` (plot commands, no terminal or output) runs after
// `set terminal pngcairo noenhanced size width,height font ",10"` with output to
// png_path + ".tmp.<pid>", renamed to png_path on success. The script is png_path + ".gp.tmp.<pid>".
// noenhanced: underscores in titles and file names print as they are; use UTF-8 for symbols.
void render_png(const std::string& png_path, const std::string& body, int width_px = 1000, int height_px = 800);

// True when an executable `gnuplot` is on PATH.
bool gnuplot_on_path();

// `text` as a gnuplot single-quoted string literal (no escapes are interpreted inside; ' doubles;
// newlines are dropped).
std::string gnuplot_quote(const std::string& text);

}  // namespace quadtune
