#include "quadtune/report/figures.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "quadtune/io/output_files.hpp"
#include "quadtune/io/strict_json.hpp"

namespace quadtune {
namespace {

// ---------------------------------------------------------------------------------------------
// The trace's header: which columns exist.

struct TraceHeader {
  std::string path;
  std::set<std::string> columns;
  bool has(const std::string& column) const { return columns.count(column) > 0; }
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  const auto e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

TraceHeader read_trace_header(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the trace file");
  TraceHeader header{path, {}};
  std::string line;
  bool header_seen = false;
  bool data_seen = false;
  while (std::getline(in, line)) {
    const std::string text = trim(line);
    if (text.empty() || text[0] == '#') continue;
    if (header_seen) {
      data_seen = true;
      break;
    }
    std::stringstream cells(text);
    std::string cell;
    while (std::getline(cells, cell, ',')) {
      const std::string name = trim(cell);
      if (name.empty()) throw InputError(path + ": the header has an empty column name");
      if (!header.columns.insert(name).second) throw InputError(path + ": the header repeats the column " + name);
    }
    header_seen = true;
  }
  if (!header_seen) throw InputError(path + ": no header line (the file is empty)");
  if (!data_seen) throw InputError(path + ": no data rows after the header");
  return header;
}

void require_columns(const TraceHeader& header, const std::vector<std::string>& required, const std::string& why) {
  std::string missing;
  for (const auto& c : required) {
    if (!header.has(c)) missing += (missing.empty() ? "" : ", ") + c;
  }
  if (!missing.empty()) throw InputError(header.path + ": " + why + ": missing column(s) " + missing);
}

// ---------------------------------------------------------------------------------------------
// Channels and their columns.

struct Channel {
  std::string name;      // the suffix of ref_<name>, err_<name>, c_hat_<name>, ...
  std::string measured;  // the state column
  std::string label;     // axis quantity
  std::string unit;
};

const Channel kX{"x", "x_m", "x", "m"};
const Channel kY{"y", "y_m", "y", "m"};
const Channel kZ{"z", "z_m", "height z", "m"};
const Channel kRoll{"roll", "roll_rad", "roll φ", "rad"};
const Channel kPitch{"pitch", "pitch_rad", "pitch θ", "rad"};
const Channel kYaw{"yaw", "yaw_rad", "yaw ψ", "rad"};
const std::array<Channel, 4> kInnerChannels = {kZ, kRoll, kPitch, kYaw};

// The adaptive laws' outputs, one column per inner channel: <prefix><channel>.
struct AdaptiveParameter {
  std::string prefix;
  std::string symbol;
  std::string meaning;
};
const std::array<AdaptiveParameter, 3> kAdaptiveParameters = {{
    {"c_hat_", "ĉ", "estimate of c* = 1/g"},
    {"w_norm_", "‖Ŵ‖", "norm of the RBF weights"},
    {"L_hat_", "L̂", "adaptive switching gain"},
}};

const char* const kMeasuredColour = "#1f77b4";
const char* const kReferenceColour = "#d62728";
const char* const kErrorColour = "#2ca02c";
const char* const kInputColour = "#9467bd";
const std::array<const char*, 4> kRotorColours = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728"};
const std::array<const char*, 4> kChannelColours = {"#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd"};

// ---------------------------------------------------------------------------------------------
// Script pieces.

struct Curve {
  std::vector<std::string> columns;  // x, y (and z for splot): header names, or "(expr)" literals
  std::string style;                 // "with lines ..."
  std::string title;                 // legend entry
  std::string every;                 // optional "every ..." clause
  bool on_y2 = false;                // drawn against y2 (left out of the y tic step)
};

std::string plot_command(const std::string& verb, const std::string& data, const std::vector<Curve>& curves,
                         bool with_titles) {
  std::string out = verb + " ";
  for (std::size_t i = 0; i < curves.size(); ++i) {
    const Curve& c = curves[i];
    if (i > 0) out += ", \\\n     ";
    out += gnuplot_quote(data) + " ";
    if (!c.every.empty()) out += c.every + " ";
    out += "using ";
    for (std::size_t k = 0; k < c.columns.size(); ++k) {
      out += (k > 0 ? ":" : "") + (c.columns[k].front() == '(' ? c.columns[k] : gnuplot_quote(c.columns[k]));
    }
    if (c.on_y2) out += " axes x1y2";
    out += " " + c.style + " " + (with_titles && !c.title.empty() ? "title " + gnuplot_quote(c.title) : "notitle");
  }
  return out + "\n";
}

std::string line_style(const char* colour, double width = 1.5, int dash = 1) {
  char lw[16];
  std::snprintf(lw, sizeof lw, "%g", width);
  std::string s = std::string("with lines lw ") + lw + " lc rgb '" + colour + "'";
  if (dash != 1) s += " dt " + std::to_string(dash);
  return s;
}

// Settings shared by every figure. nice_step(r): the smallest 1-2-5 tic step that puts at most
// qt_tics tics over a span r (gnuplot's own choice crowds the small panels of a multiplot).
std::string common_settings() {
  return "set encoding utf8\n"
         "set datafile separator ','\n"
         "set grid xtics ytics lc rgb '#d9d9d9' lw 1 dt 1\n"
         "set border lc rgb '#404040'\n"
         "set key top right opaque box lc rgb '#bfbfbf' samplen 2.5 spacing 1.1 font ',9'\n"
         "set tics font ',9'\n"
         "qt_tics = 8\n"
         "nice_step(r) = (qt_e = 10.0**floor(log10(r/qt_tics)), qt_f = r/qt_tics/qt_e, "
         "(qt_f <= 1 ? 1 : qt_f <= 2 ? 2 : qt_f <= 5 ? 5 : 10) * qt_e)\n";
}

// One panel of a multiplot; without curves it is an empty slot of the layout.
struct Panel {
  std::string ylabel;
  std::vector<Curve> curves;
  std::string settings;  // extra settings for this panel only
  std::string heading;   // a title over the panel
  bool legend = false;   // this panel's curve titles form the figure's legend, under the figure title
};

std::string panel_script(const Panel& p, const std::string& data) {
  if (p.curves.empty()) return "set multiplot next\n";
  std::string s = "set ylabel " + gnuplot_quote(p.ylabel) + " offset 0.5,0\n";
  s += p.heading.empty() ? "unset title\n" : "set title " + gnuplot_quote(p.heading) + " font ',10' offset 0,-0.4\n";
  s += p.legend ? "set key at screen 0.975, 0.948 right center horizontal maxrows 1 noopaque nobox samplen 3 width 1 font ',10'\n"
                : "unset key\n";
  s += "unset xzeroaxis\nunset y2tics\nset y2range [*:*]\n";
  // The y tic step from the span of the plotted columns.
  s += "qt_lo = 1e308; qt_hi = -1e308\n";
  for (const Curve& c : p.curves) {
    if (c.on_y2 || c.columns.size() < 2 || c.columns[1].front() == '(') continue;
    s += "undefine QT_*\nstats " + gnuplot_quote(data) + " using " + gnuplot_quote(c.columns[1]) +
         " nooutput prefix 'QT'\n"
         "if (exists('QT_min')) { qt_lo = QT_min < qt_lo ? QT_min : qt_lo; qt_hi = QT_max > qt_hi ? QT_max : qt_hi }\n";
  }
  s += "if (qt_hi > qt_lo) { set ytics nice_step(qt_hi - qt_lo) } else { set ytics autofreq }\n";
  s += p.settings;
  return s + plot_command("plot", data, p.curves, p.legend);
}

// A multiplot of time histories, the panels filling the layout row by row (or column by column).
std::string time_multiplot(const std::string& title, const std::string& data, int rows, int cols,
                           bool columns_first, const std::vector<Panel>& panels) {
  std::string s = common_settings();
  s += "set autoscale xfixmin\nset autoscale xfixmax\n";
  s += "set offsets 0, 0, graph 0.06, graph 0.06\n";
  s += "set xlabel 'time (s)' offset 0,0.4\n";
  s += "qt_tics = " + std::to_string(rows <= 2 ? 7 : rows == 3 ? 5 : 4) + "\n";
  s += "set multiplot layout " + std::to_string(rows) + "," + std::to_string(cols) +
       (columns_first ? " columnsfirst" : " rowsfirst") + " title " + gnuplot_quote(title) +
       " font ',12' margins 0.085,0.975,0.065,0.905 spacing 0.085,0.085\n";
  for (const Panel& p : panels) s += panel_script(p, data);
  s += "unset multiplot\n";
  return s;
}

std::string axis_label(const Channel& c) { return c.label + " (" + c.unit + ")"; }

// ---------------------------------------------------------------------------------------------
// The figures.

std::vector<Channel> tracked_channels(bool position_mode) {
  if (position_mode) return {kX, kY, kZ, kRoll, kPitch, kYaw};  // columns: position | attitude
  return {kZ, kRoll, kPitch, kYaw};
}

std::string tracking_script(const TraceHeader& h, bool position_mode, const std::string& title) {
  std::vector<Panel> panels;
  for (const Channel& c : tracked_channels(position_mode)) {
    panels.push_back({axis_label(c),
                      {{{"time_s", c.measured}, line_style(kMeasuredColour), "measured", ""},
                       {{"time_s", "ref_" + c.name}, line_style(kReferenceColour, 1.5, 2), "reference", ""}},
                      "",
                      "",
                      panels.empty()});
  }
  return time_multiplot(title + ": tracking", h.path, position_mode ? 3 : 2, 2, position_mode, panels);
}

std::string tracking_error_script(const TraceHeader& h, bool position_mode, const std::string& title) {
  std::vector<Panel> panels;
  for (const Channel& c : tracked_channels(position_mode)) {
    panels.push_back({"error " + axis_label(c),
                      {{{"time_s", "err_" + c.name}, line_style(kErrorColour), "", ""}},
                      "set xzeroaxis lt -1 lw 1\n",
                      "",
                      false});
  }
  return time_multiplot(title + ": tracking error (measured − reference)", h.path, position_mode ? 3 : 2, 2,
                        position_mode, panels);
}

std::string control_inputs_script(const TraceHeader& h, const std::string& title) {
  const std::array<std::pair<const char*, const char*>, 4> inputs = {{
      {"u_z_N", "thrust u_z (N)"},
      {"u_roll_Nm", "roll torque u_φ (N m)"},
      {"u_pitch_Nm", "pitch torque u_θ (N m)"},
      {"u_yaw_Nm", "yaw torque u_ψ (N m)"},
  }};
  std::vector<Panel> panels;
  for (const auto& [column, label] : inputs) {
    panels.push_back({label, {{{"time_s", column}, line_style(kInputColour), "", ""}}, "", "", false});
  }
  Panel commands{"rotor command Ω_cmd (rad/s)", {}, "", "", true};
  if (h.has("saturated")) {
    // Ticks where the mixer clipped a rotor command, shaded over the panel's full height.
    commands.curves.push_back({{"time_s", "(0)", "saturated"},
                               "with filledcurves fs solid 0.35 noborder lc rgb '#f08080'",
                               "saturated",
                               "",
                               true});
    commands.settings = "set y2range [0:1]\n";
  }
  Panel speeds{"rotor speed Ω (rad/s)", {}, "", "", false};
  bool have_speeds = true;
  for (int i = 0; i < 4; ++i) {
    const std::string n = std::to_string(i + 1);
    commands.curves.push_back({{"time_s", "cmd" + n + "_radps"}, line_style(kRotorColours[i], 1.2), "rotor " + n, ""});
    have_speeds = have_speeds && h.has("omega" + n + "_radps");
    speeds.curves.push_back({{"time_s", "omega" + n + "_radps"}, line_style(kRotorColours[i], 1.2), "", ""});
  }
  panels.push_back(commands);
  if (have_speeds) panels.push_back(speeds);
  return time_multiplot(title + ": control inputs", h.path, 3, 2, false, panels);
}

bool has_adaptive_columns(const TraceHeader& h) {
  for (const auto& p : kAdaptiveParameters) {
    for (const auto& c : kInnerChannels) {
      if (h.has(p.prefix + c.name)) return true;
    }
  }
  return false;
}

// Rows: the inner channels with any adaptive column; columns: the parameters any channel has. A
// missing column leaves its slot empty.
std::string adaptive_parameters_script(const TraceHeader& h, const std::string& title) {
  std::vector<const AdaptiveParameter*> parameters;
  for (const auto& p : kAdaptiveParameters) {
    for (const auto& c : kInnerChannels) {
      if (h.has(p.prefix + c.name)) {
        parameters.push_back(&p);
        break;
      }
    }
  }
  std::vector<Panel> panels;
  int rows = 0;
  for (std::size_t ci = 0; ci < kInnerChannels.size(); ++ci) {
    const Channel& c = kInnerChannels[ci];
    std::vector<Panel> row;
    bool any = false;
    for (const AdaptiveParameter* p : parameters) {
      const std::string column = p->prefix + c.name;
      Panel panel{p->symbol + " " + c.name, {}, "", rows == 0 ? p->symbol + ": " + p->meaning : "", false};
      if (h.has(column)) {
        any = true;
        panel.curves.push_back({{"time_s", column}, line_style(kChannelColours[ci]), "", ""});
      }
      row.push_back(panel);
    }
    if (!any) continue;
    ++rows;
    panels.insert(panels.end(), row.begin(), row.end());
  }
  return time_multiplot(title + ": adaptive parameters", h.path, rows, static_cast<int>(parameters.size()), false,
                        panels);
}

// The start (filled) and end (open circle) of the measured path. qt_last: the last data row.
std::vector<Curve> path_end_markers(const std::vector<std::string>& xyz) {
  return {{xyz, "with points pt 7 ps 1.4 lc rgb '#000000'", "start", "every ::0::0"},
          {xyz, "with points pt 6 ps 1.6 lw 2 lc rgb '#000000'", "end", "every ::qt_last::qt_last"}};
}

std::string last_row(const std::string& data) {
  return "stats " + gnuplot_quote(data) + " using 'time_s' nooutput prefix 'QT'\nqt_last = QT_records - 1\n";
}

std::string path_3d_script(const TraceHeader& h, const std::string& title) {
  std::string s = common_settings() + last_row(h.path);
  s += "set title " + gnuplot_quote(title + ": 3D path") + " font ',12'\n";
  s += "set xlabel 'x (m)'\nset ylabel 'y (m)'\nset zlabel 'z (m)' rotate parallel\n";
  s += "set view 58, 35, 1.15, 1\nset view equal xy\nset xyplane at 0\nset grid xtics ytics ztics\n";
  // The ground track at z = 0 and the path's height above it: the world frame is z up.
  std::vector<Curve> curves = {
      {{"x_m", "y_m", "z_m"}, line_style(kMeasuredColour, 2.0), "measured", ""},
      {{"ref_x", "ref_y", "ref_z"}, line_style(kReferenceColour, 1.5, 2), "reference", ""},
      {{"x_m", "y_m", "(0)"}, "with lines lw 1 lc rgb '#a0a0a0'", "ground track", ""}};
  for (auto& m : path_end_markers({"x_m", "y_m", "z_m"})) curves.push_back(m);
  return s + plot_command("splot", h.path, curves, true);
}

std::string path_top_script(const TraceHeader& h, const std::string& title) {
  std::string s = common_settings() + last_row(h.path);
  s += "set title " + gnuplot_quote(title + ": path, top view") + " font ',12'\n";
  s += "set xlabel 'x (m)'\nset ylabel 'y (m)'\n";
  s += "set size ratio -1\nset offsets graph 0.05, graph 0.05, graph 0.05, graph 0.05\n";
  std::vector<Curve> curves = {{{"x_m", "y_m"}, line_style(kMeasuredColour, 2.0), "measured", ""},
                               {{"ref_x", "ref_y"}, line_style(kReferenceColour, 1.5, 2), "reference", ""}};
  for (auto& m : path_end_markers({"x_m", "y_m"})) curves.push_back(m);
  return s + plot_command("plot", h.path, curves, true);
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char ch : s) out += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return out + "'";
}

}  // namespace

std::string gnuplot_quote(const std::string& text) {
  std::string out = "'";
  for (char ch : text) {
    if (ch == '\n') continue;  // a string literal cannot span lines
    out += ch == '\'' ? std::string("''") : std::string(1, ch);
  }
  return out + "'";
}

bool gnuplot_on_path() {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return false;
  std::stringstream dirs(path);
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const std::string candidate = (dir.empty() ? "." : dir) + "/gnuplot";
    std::error_code ec;
    if (std::filesystem::is_regular_file(candidate, ec) && ::access(candidate.c_str(), X_OK) == 0) return true;
  }
  return false;
}

void run_gnuplot(const std::string& script, const std::string& script_path_for_errors) {
  if (!gnuplot_on_path()) {
    throw std::runtime_error(
        "gnuplot is not on PATH: it draws quadtune's figures; install the Debian package gnuplot-nox "
        "(scripts/setup.sh installs it)");
  }
  {
    std::ofstream out(script_path_for_errors, std::ios::binary | std::ios::trunc);
    out << script;
    out.flush();
    if (!out) throw std::runtime_error("cannot write the gnuplot script " + script_path_for_errors);
  }
  // -d: no init files, so a user's ~/.gnuplot cannot change the figures. stderr joins stdout.
  const std::string command = "gnuplot -d " + shell_quote(script_path_for_errors) + " 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) throw std::runtime_error("cannot start gnuplot for " + script_path_for_errors);
  std::string output;
  std::array<char, 4096> buffer{};
  std::size_t n = 0;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) output.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  if (status == -1 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    const std::string how = status != -1 && WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status))
                                                              : "abnormal termination";
    throw std::runtime_error("gnuplot failed (" + how + ") on " + script_path_for_errors +
                             " (the script is kept there):\n" + trim(output));
  }
  std::remove(script_path_for_errors.c_str());
}

void render_png(const std::string& png_path, const std::string& body, int width_px, int height_px) {
  const std::string suffix = ".tmp." + std::to_string(::getpid());
  const std::string tmp_png = png_path + suffix;
  const std::string script_path = png_path + ".gp" + suffix;
  const std::string script = "set terminal pngcairo noenhanced size " + std::to_string(width_px) + "," +
                             std::to_string(height_px) + " font ',10'\n" + "set output " +
                             gnuplot_quote(tmp_png) + "\n" + body + "unset output\n";
  try {
    run_gnuplot(script, script_path);
  } catch (...) {
    std::remove(tmp_png.c_str());
    throw;
  }
  std::error_code ec;
  if (!std::filesystem::is_regular_file(tmp_png, ec) || std::filesystem::file_size(tmp_png, ec) == 0) {
    throw std::runtime_error("gnuplot wrote no image for " + png_path);
  }
  std::filesystem::rename(tmp_png, png_path, ec);
  if (ec) {
    std::remove(tmp_png.c_str());
    throw std::runtime_error("cannot rename " + tmp_png + " to " + png_path + ": " + ec.message());
  }
}

FigureSet write_flight_figures(const std::string& trace_csv, const std::string& out_dir, const std::string& title) {
  const TraceHeader h = read_trace_header(trace_csv);

  std::vector<std::string> required = {"time_s", "x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad",
                                       "u_z_N", "u_roll_Nm", "u_pitch_Nm", "u_yaw_Nm"};
  for (const auto& c : kInnerChannels) {
    required.push_back("ref_" + c.name);
    required.push_back("err_" + c.name);
  }
  for (int i = 1; i <= 4; ++i) required.push_back("cmd" + std::to_string(i) + "_radps");
  require_columns(h, required, "a closed-loop trace needs these columns");
  const std::vector<std::string> position_columns = {"ref_x", "ref_y", "err_x", "err_y"};
  bool position_mode = false;
  for (const auto& c : position_columns) position_mode = position_mode || h.has(c);
  if (position_mode) require_columns(h, position_columns, "a position-mode trace needs all of ref_x, ref_y, err_x, err_y");

  ensure_directory(out_dir);
  FigureSet set;
  const auto draw = [&](const std::string& name, const std::string& body) {
    const std::string path = (std::filesystem::path(out_dir) / name).string();
    render_png(path, body);
    set.files.push_back(path);
  };
  draw("tracking.png", tracking_script(h, position_mode, title));
  draw("tracking_error.png", tracking_error_script(h, position_mode, title));
  draw("control_inputs.png", control_inputs_script(h, title));
  if (has_adaptive_columns(h)) draw("adaptive_parameters.png", adaptive_parameters_script(h, title));
  if (position_mode) {
    draw("path_3d.png", path_3d_script(h, title));
    draw("path_top.png", path_top_script(h, title));
  }
  return set;
}

}  // namespace quadtune
