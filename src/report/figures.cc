#include "quadtune/report/figures.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "quadtune/io/csv.hpp"
#include "quadtune/io/output_files.hpp"
#include "quadtune/core/strict_json.hpp"

namespace quadtune {
namespace {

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

const std::array<const char*, 4> kInputColumns = {"u_z_N", "u_roll_Nm", "u_pitch_Nm", "u_yaw_Nm"};
const std::array<const char*, 4> kInputLabels = {"thrust u_z (N)", "roll torque u_φ (N m)", "pitch torque u_θ (N m)",
                                                 "yaw torque u_ψ (N m)"};
std::string rotor_column(const char* stem, int i) { return stem + std::to_string(i + 1) + "_radps"; }

const char* const kMeasuredColour = "#1f77b4";
const char* const kReferenceColour = "#d62728";
const char* const kErrorColour = "#2ca02c";
const char* const kInputColour = "#9467bd";
const std::array<const char*, 4> kRotorColours = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728"};
const std::array<const char*, 4> kChannelColours = {"#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd"};

// ---------------------------------------------------------------------------------------------
// Reading the trace.

struct TraceHeader {
  std::string path;
  std::vector<std::string> names;  // in file order
  std::map<std::string, std::size_t> index;
  std::size_t rows = 0;
  bool has(const std::string& column) const { return index.count(column) > 0; }
};

// The header, and the number of data rows (the trace read as io/csv.hpp's read_named_csv reads it).
TraceHeader read_trace_header(const std::string& path) {
  TraceHeader h;
  h.path = path;
  const auto on_header = [&](const std::vector<std::string>& names) {
    h.names = names;
    for (std::size_t j = 0; j < names.size(); ++j) h.index.emplace(names[j], j);
  };
  read_named_csv(path, on_header, [&](const std::vector<double>&) { ++h.rows; });
  return h;
}

void require_columns(const TraceHeader& h, const std::vector<std::string>& required, const std::string& why) {
  std::string missing;
  for (const auto& c : required) {
    if (!h.has(c)) missing += (missing.empty() ? "" : ", ") + c;
  }
  if (!missing.empty()) throw InputError(h.path + ": " + why + ": missing column(s) " + missing);
}

// What gnuplot reads: the plotted columns only, at most kEnvelopeBuckets min/max pairs. A figure
// panel is a few hundred pixels wide, so the envelope of each column over 1/2000 of the flight
// draws exactly what every sample would (chattering included) at a fraction of gnuplot's time.
constexpr std::size_t kEnvelopeBuckets = 2000;

struct DrawData {
  std::vector<std::string> columns;
  std::map<std::string, std::pair<double, double>> range;  // finite min, max over the whole trace
  std::string envelope_csv;                                // time histories
  std::string path_csv;                                    // every stride-th row, for x-y paths
  std::size_t path_rows = 0;
};

std::string cell_text(double v) { return std::isfinite(v) ? format_number(v) : "nan"; }

// The envelope of the trace's columns, one bucket of rows at a time: each column's finite min and
// max in the bucket and the rows where they occur.
class Envelope {
 public:
  explicit Envelope(std::size_t columns) : lo_(columns), hi_(columns), lo_at_(columns), hi_at_(columns) { reset(); }

  void add(std::size_t j, double v, std::size_t row) {
    if (!(v >= lo_[j])) lo_[j] = v, lo_at_[j] = row;
    if (!(v <= hi_[j])) hi_[j] = v, hi_at_[j] = row;
  }
  // One more row in the bucket; its rows are written out when there are `stride` of them.
  void row_done(std::size_t stride, std::string& csv) {
    ++in_bucket_;
    if (in_bucket_ == stride) flush(csv);
  }
  // Two rows per bucket, each column's extremes in the order they occurred; time_s's are the
  // bucket's first and last times, so the drawn line passes through both extremes.
  void flush(std::string& csv) {
    if (in_bucket_ == 0) return;
    for (int pass = 0; pass < (in_bucket_ > 1 ? 2 : 1); ++pass) {
      for (std::size_t j = 0; j < lo_.size(); ++j) {
        const bool min_first = lo_at_[j] <= hi_at_[j];
        const double v = (pass == 0) == min_first ? lo_[j] : hi_[j];
        if (j > 0) csv += ',';
        csv += cell_text(v);
      }
      csv += "\n";
    }
    reset();
  }

 private:
  void reset() {
    std::fill(lo_.begin(), lo_.end(), std::numeric_limits<double>::quiet_NaN());
    std::fill(hi_.begin(), hi_.end(), std::numeric_limits<double>::quiet_NaN());
    in_bucket_ = 0;
  }
  std::vector<double> lo_, hi_;
  std::vector<std::size_t> lo_at_, hi_at_;
  std::size_t in_bucket_ = 0;
};

DrawData read_draw_data(const TraceHeader& h, const std::vector<std::string>& columns,
                        const std::vector<std::string>& path_columns) {
  DrawData d;
  d.columns = columns;
  const std::size_t n_cols = columns.size();
  std::vector<std::size_t> source(n_cols);
  for (std::size_t j = 0; j < n_cols; ++j) source[j] = h.index.at(columns[j]);
  std::vector<std::size_t> path_pick;  // positions within `columns`
  for (const auto& c : path_columns) {
    path_pick.push_back(static_cast<std::size_t>(std::find(columns.begin(), columns.end(), c) - columns.begin()));
  }
  const std::size_t stride = (h.rows + kEnvelopeBuckets - 1) / kEnvelopeBuckets;
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  for (const auto& c : columns) d.range[c] = {kNaN, kNaN};

  std::string envelope = csv_header(columns) + "\n";
  std::string path = csv_header(path_columns) + "\n";
  Envelope bucket(n_cols);
  std::size_t row = 0;
  std::vector<double> values(n_cols);
  read_named_csv(h.path, [](const std::vector<std::string>&) {}, [&](const std::vector<double>& cells) {
    for (std::size_t j = 0; j < n_cols; ++j) values[j] = cells[source[j]];
    for (std::size_t j = 0; j < n_cols; ++j) {
      const double v = values[j];
      if (!std::isfinite(v)) continue;
      auto& [mn, mx] = d.range[columns[j]];
      if (!(v >= mn)) mn = v;  // NaN-safe: the first finite value sets both ends
      if (!(v <= mx)) mx = v;
      bucket.add(j, v, row);
    }
    bucket.row_done(stride, envelope);
    if (!path_columns.empty() && (row % stride == 0 || row + 1 == h.rows)) {
      for (std::size_t k = 0; k < path_pick.size(); ++k) {
        if (k > 0) path += ',';
        path += cell_text(values[path_pick[k]]);
      }
      path += "\n";
      ++d.path_rows;
    }
    ++row;
  });
  bucket.flush(envelope);
  d.envelope_csv = std::move(envelope);
  d.path_csv = std::move(path);
  return d;
}

// Removes the files it holds when it goes out of scope.
struct TemporaryFiles {
  std::vector<std::string> paths;
  ~TemporaryFiles() {
    for (const auto& p : paths) std::remove(p.c_str());
  }
  std::string write(const std::string& path, const std::string& content) {
    paths.push_back(path);
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << content;
    out.flush();
    if (!out) throw std::runtime_error("cannot write " + path);
    return path;
  }
};

// ---------------------------------------------------------------------------------------------
// Script pieces.

struct Curve {
  std::vector<std::string> columns;  // x, y (and z for splot): header names, or "(expr)" literals
  std::string style;                 // "with lines ..."
  std::string title;                 // legend entry (3D and top-view paths)
  std::string every;                 // optional "every ..." clause
  bool on_y2 = false;                // drawn against y2 (left out of the y tic step)
};

bool is_expression(const std::string& column) { return column.front() == '('; }

// A CSV that gnuplot reads. Scripts name its columns through variables <prefix><column> holding
// the column numbers: as readable as gnuplot's `using "name"`, which looks the name up again on
// every row and triples the drawing time.
struct DataFile {
  std::string path;
  std::string prefix;
  std::vector<std::string> columns;

  std::string definitions() const {
    std::string s = "set datafile columnheaders\n";
    for (std::size_t j = 0; j < columns.size(); ++j) s += prefix + columns[j] + " = " + std::to_string(j + 1) + "\n";
    return s;
  }
  std::string column(const std::string& name) const {
    if (is_expression(name)) return name;
    if (std::find(columns.begin(), columns.end(), name) == columns.end()) {
      throw std::logic_error("figures: column " + name + " is not in " + path);
    }
    return prefix + name;
  }
};

std::string plot_command(const std::string& verb, const DataFile& data, const std::vector<Curve>& curves,
                         bool with_titles) {
  std::string out = verb + " ";
  for (std::size_t i = 0; i < curves.size(); ++i) {
    const Curve& c = curves[i];
    if (i > 0) out += ", \\\n     ";
    out += gnuplot_quote(data.path) + " ";
    if (!c.every.empty()) out += c.every + " ";
    out += "using ";
    for (std::size_t k = 0; k < c.columns.size(); ++k) {
      if (k > 0) out += ':';
      out += data.column(c.columns[k]);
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

// The smallest 1-2-5 tic step that puts at most max_tics intervals over `span` (gnuplot's own
// choice crowds the small panels of a multiplot); "autofreq" when the span is empty.
std::string tics_setting(const char* axis, double span, int max_tics) {
  const std::string set = std::string("set ") + axis + "tics ";
  if (!(span > 0.0) || !std::isfinite(span)) return set + "autofreq\n";
  const double raw = span / max_tics;
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / decade;
  const double step = (f <= 1.0 ? 1.0 : f <= 2.0 ? 2.0 : f <= 5.0 ? 5.0 : 10.0) * decade;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", step);
  return set + buf + "\n";
}

// Settings shared by every figure.
std::string common_settings() {
  return "set encoding utf8\n"
         "set datafile separator ','\n"
         "set grid xtics ytics lc rgb '#d9d9d9' lw 1 dt 1\n"
         "set border lc rgb '#404040'\n"
         "set key top right opaque box lc rgb '#bfbfbf' samplen 2.5 spacing 1.1 font ',9'\n"
         "set tics font ',9'\n";
}

// One panel of a multiplot; without curves it is an empty slot of the layout.
struct Panel {
  std::string ylabel;
  std::vector<Curve> curves;
  std::string settings;  // extra settings for this panel only
  std::string heading;   // a title over the panel
};

// An entry of a figure's legend: a gnuplot style whose key sample matches the curves it names.
struct LegendEntry {
  std::string style;
  std::string title;
};

// gnuplot refuses a plot in which some axis gets no defined point ("all points y value
// undefined!"), as when an estimate is NaN from the first tick. Such a plot is drawn as an empty
// frame that says so.
bool drawable(const std::vector<Curve>& curves, const DrawData& d) {
  for (std::size_t axis = 0; axis < 3; ++axis) {
    bool used = false, defined = false;
    for (const Curve& c : curves) {
      if (c.on_y2 || c.columns.size() <= axis) continue;
      used = true;
      const std::string& column = c.columns[axis];
      defined = defined || is_expression(column) || std::isfinite(d.range.at(column).first);
    }
    if (used && !defined) return false;
  }
  return true;
}

std::string undefined_columns(const std::vector<Curve>& curves) {
  std::set<std::string> names;
  for (const Curve& c : curves) {
    for (const auto& column : c.columns) {
      if (!is_expression(column) && column != "time_s") names.insert(column);
    }
  }
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  return list;
}

// x_range: "[a:b]" or "[-1:1]"; the settings changed here are restored by the caller's next plot.
std::string empty_frame(const std::string& verb, const std::vector<Curve>& curves, const std::string& x_range) {
  std::string s = "set label 1 " + gnuplot_quote("no finite values in " + undefined_columns(curves)) +
                  " at graph 0.5, 0.5 center textcolor rgb '#a00000'\n";
  s += "set xrange " + x_range + "\nset yrange [-1:1]\nset zrange [-1:1]\nset ytics autofreq\n";
  s += verb + " NaN notitle\n";
  return s + "unset label 1\nset xrange [*:*]\nset yrange [*:*]\nset zrange [*:*]\n";
}

std::string time_range(const DrawData& d) {
  const auto [t0, t1] = d.range.at("time_s");
  if (!(t1 > t0)) return "[-1:1]";
  return "[" + format_number(t0) + ":" + format_number(t1) + "]";
}

std::string panel_script(const Panel& p, const DrawData& d, const DataFile& data, int max_tics) {
  if (p.curves.empty()) return "set multiplot next\n";
  std::string s = "set ylabel " + gnuplot_quote(p.ylabel) + " offset 0.5,0\n";
  s += p.heading.empty() ? "unset title\n" : "set title " + gnuplot_quote(p.heading) + " font ',10' offset 0,-0.4\n";
  s += "unset key\n";
  s += "unset xzeroaxis\nunset y2tics\nset y2range [*:*]\n";
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Curve& c : p.curves) {
    if (c.on_y2 || c.columns.size() < 2 || is_expression(c.columns[1])) continue;
    const auto& [mn, mx] = d.range.at(c.columns[1]);
    if (std::isfinite(mn)) lo = std::min(lo, mn), hi = std::max(hi, mx);
  }
  s += tics_setting("y", hi - lo, max_tics);
  s += p.settings;
  if (!drawable(p.curves, d)) {
    return s + empty_frame("plot", p.curves, time_range(d)) + "set autoscale xfixmin\nset autoscale xfixmax\n";
  }
  return s + plot_command("plot", data, p.curves, false);
}

// One legend for the whole multiplot, in a strip under its title: a key-only plot spanning the
// panels' width (a panel's own key could only be as wide as the panel).
std::string legend_strip(const std::vector<LegendEntry>& entries) {
  if (entries.empty()) return "";
  std::string s =
      "unset title\nunset xlabel\nunset ylabel\nunset border\nunset tics\nunset grid\nunset xzeroaxis\n"
      "set offsets 0, 0, 0, 0\nset xrange [0:1]\nset yrange [0:1]\n"
      "set lmargin at screen 0.085\nset rmargin at screen 0.975\nset tmargin at screen 0.955\n"
      "set bmargin at screen 0.925\n"
      "set key inside center center horizontal maxrows 1 noopaque nobox samplen 3 width 1 font ',10'\n"
      "plot ";
  for (std::size_t i = 0; i < entries.size(); ++i) {
    if (i > 0) s += ", ";
    s += "NaN " + entries[i].style + " title " + gnuplot_quote(entries[i].title);
  }
  return s + "\n";
}

// A multiplot of time histories, the panels filling the layout row by row (or column by column).
std::string time_multiplot(const std::string& title, const DrawData& d, const DataFile& data, int rows, int cols,
                           bool columns_first, const std::vector<Panel>& panels,
                           const std::vector<LegendEntry>& legend = {}) {
  std::string s = common_settings() + data.definitions();
  s += "set autoscale xfixmin\nset autoscale xfixmax\n";
  s += "set offsets 0, 0, graph 0.06, graph 0.06\n";
  s += "set xlabel 'time (s)' offset 0,0.4\n";
  s += "set multiplot layout " + std::to_string(rows) + "," + std::to_string(cols) +
       (columns_first ? " columnsfirst" : " rowsfirst") + " title " + gnuplot_quote(title) +
       " font ',12' margins 0.085,0.975,0.065,0.905 spacing 0.085,0.085\n";
  const auto [t0, t1] = d.range.at("time_s");
  s += tics_setting("x", t1 - t0, cols <= 2 ? 8 : 5);
  const int max_tics = rows <= 2 ? 7 : rows == 3 ? 5 : 4;
  for (const Panel& p : panels) s += panel_script(p, d, data, max_tics);
  s += legend_strip(legend);
  s += "unset multiplot\n";
  return s;
}

std::string axis_label(const Channel& c) { return c.label + " (" + c.unit + ")"; }

// ---------------------------------------------------------------------------------------------
// The figures. Each takes the trace's header (which columns exist), the reduced data and the
// path of the file gnuplot reads.

struct Figures {
  const TraceHeader& h;
  const DrawData& d;
  DataFile data;       // the envelope CSV
  DataFile path_data;  // the path CSV (position mode)
  bool position_mode;
  std::string title;

  std::vector<Channel> tracked_channels() const {
    if (position_mode) return {kX, kY, kZ, kRoll, kPitch, kYaw};  // columns: position | attitude
    return {kZ, kRoll, kPitch, kYaw};
  }
  int channel_rows() const { return position_mode ? 3 : 2; }

  std::string tracking() const {
    std::vector<Panel> panels;
    for (const Channel& c : tracked_channels()) {
      panels.push_back({axis_label(c),
                        {{{"time_s", c.measured}, line_style(kMeasuredColour), "measured", ""},
                         {{"time_s", "ref_" + c.name}, line_style(kReferenceColour, 1.5, 2), "reference", ""}},
                        "",
                        ""});
    }
    return time_multiplot(
        title + ": tracking", d, data, channel_rows(), 2, position_mode, panels,
        {{line_style(kMeasuredColour), "measured"}, {line_style(kReferenceColour, 1.5, 2), "reference"}});
  }

  std::string tracking_error() const {
    std::vector<Panel> panels;
    for (const Channel& c : tracked_channels()) {
      panels.push_back({"error " + axis_label(c),
                        {{{"time_s", "err_" + c.name}, line_style(kErrorColour), "", ""}},
                        "set xzeroaxis lt -1 lw 1\n",
                        ""});
    }
    return time_multiplot(title + ": tracking error (measured − reference)", d, data, channel_rows(), 2, position_mode,
                          panels);
  }

  std::string control_inputs() const {
    std::vector<Panel> panels;
    for (std::size_t k = 0; k < kInputColumns.size(); ++k) {
      panels.push_back({kInputLabels[k], {{{"time_s", kInputColumns[k]}, line_style(kInputColour), "", ""}}, "", ""});
    }
    Panel commands{"rotor command Ω_cmd (rad/s)", {}, "", ""};
    std::vector<LegendEntry> legend;
    if (h.has("saturated") && d.range.at("saturated").second > 0.0) {
      // Ticks where the mixer clipped a rotor command, shaded over the panel's full height.
      commands.curves.push_back({{"time_s", "(0)", "saturated"},
                                 "with filledcurves fs solid 0.35 noborder lc rgb '#f08080'",
                                 "saturated",
                                 "",
                                 true});
      commands.settings = "set y2range [0:1]\n";
      legend.push_back({"with boxes fs solid 0.35 noborder lc rgb '#f08080'", "saturated"});
    }
    Panel speeds{"rotor speed Ω (rad/s)", {}, "", ""};
    for (int i = 0; i < 4; ++i) {
      const std::string n = std::to_string(i + 1);
      commands.curves.push_back(
          {{"time_s", rotor_column("cmd", i)}, line_style(kRotorColours[i], 1.2), "rotor " + n, ""});
      speeds.curves.push_back({{"time_s", rotor_column("omega", i)}, line_style(kRotorColours[i], 1.2), "", ""});
      legend.push_back({line_style(kRotorColours[i], 1.5), "rotor " + n});
    }
    panels.push_back(commands);
    if (has_rotor_speeds(h)) panels.push_back(speeds);
    return time_multiplot(title + ": control inputs", d, data, 3, 2, false, panels, legend);
  }

  static bool has_rotor_speeds(const TraceHeader& h) {
    for (int i = 0; i < 4; ++i) {
      if (!h.has(rotor_column("omega", i))) return false;
    }
    return true;
  }

  // The parameters that at least one channel has.
  static std::vector<const AdaptiveParameter*> adaptive_parameters_present(const TraceHeader& h) {
    std::vector<const AdaptiveParameter*> present;
    for (const auto& p : kAdaptiveParameters) {
      for (const auto& c : kInnerChannels) {
        if (h.has(p.prefix + c.name)) {
          present.push_back(&p);
          break;
        }
      }
    }
    return present;
  }

  // Rows: the inner channels with any adaptive column; columns: the parameters present. A missing
  // column leaves its slot empty.
  std::string adaptive_parameters() const {
    const auto parameters = adaptive_parameters_present(h);
    std::vector<Panel> panels;
    int rows = 0;
    for (std::size_t ci = 0; ci < kInnerChannels.size(); ++ci) {
      const Channel& c = kInnerChannels[ci];
      std::vector<Panel> row;
      bool any = false;
      for (const AdaptiveParameter* p : parameters) {
        const std::string column = p->prefix + c.name;
        Panel panel{p->symbol + " " + c.name, {}, "", rows == 0 ? p->symbol + ": " + p->meaning : ""};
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
    return time_multiplot(title + ": adaptive parameters", d, data, rows, static_cast<int>(parameters.size()), false,
                          panels);
  }

  // The start (filled) and end (open circle) of the measured path.
  std::vector<Curve> path_end_markers(const std::vector<std::string>& xyz) const {
    const std::string last = std::to_string(d.path_rows - 1);
    return {{xyz, "with points pt 7 ps 1.4 lc rgb '#000000'", "start", "every ::0::0"},
            {xyz, "with points pt 6 ps 1.6 lw 2 lc rgb '#000000'", "end", "every ::" + last + "::" + last}};
  }

  std::string path_3d() const {
    std::string s = common_settings() + path_data.definitions();
    s += "set title " + gnuplot_quote(title + ": 3D path") + " font ',12'\n";
    s += "set xlabel 'x (m)'\nset ylabel 'y (m)'\nset zlabel 'z (m)' rotate parallel\n";
    s += "set view 58, 35, 1.15, 1\nset view equal xy\nset xyplane at 0\nset grid xtics ytics ztics\n";
    // The ground track at z = 0 (world z up) shows the path's height above the ground.
    std::vector<Curve> curves = {{{"x_m", "y_m", "z_m"}, line_style(kMeasuredColour, 2.0), "measured", ""},
                                 {{"ref_x", "ref_y", "ref_z"}, line_style(kReferenceColour, 1.5, 2), "reference", ""},
                                 {{"x_m", "y_m", "(0)"}, "with lines lw 1 lc rgb '#a0a0a0'", "ground track", ""}};
    for (auto& m : path_end_markers({"x_m", "y_m", "z_m"})) curves.push_back(m);
    if (!drawable(curves, d)) return s + empty_frame("splot", curves, "[-1:1]");
    return s + plot_command("splot", path_data, curves, true);
  }

  std::string path_top() const {
    std::string s = common_settings() + path_data.definitions();
    s += "set title " + gnuplot_quote(title + ": path, top view") + " font ',12'\n";
    s += "set xlabel 'x (m)'\nset ylabel 'y (m)'\n";
    s += "set size ratio -1\nset offsets graph 0.05, graph 0.05, graph 0.05, graph 0.05\n";
    std::vector<Curve> curves = {{{"x_m", "y_m"}, line_style(kMeasuredColour, 2.0), "measured", ""},
                                 {{"ref_x", "ref_y"}, line_style(kReferenceColour, 1.5, 2), "reference", ""}};
    for (auto& m : path_end_markers({"x_m", "y_m"})) curves.push_back(m);
    if (!drawable(curves, d)) return s + empty_frame("plot", curves, "[-1:1]");
    return s + plot_command("plot", path_data, curves, true);
  }
};

// gnuplot's output in a message, without the blanks around it.
std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  const auto e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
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
                             std::to_string(height_px) + " font ',10'\n" + "set output " + gnuplot_quote(tmp_png) +
                             "\n" + body + "unset output\n";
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

  // The columns every closed-loop trace has, then the optional ones (position mode, saturation,
  // rotor speeds, adaptive estimates) that are drawn when present.
  std::vector<std::string> columns = {"time_s", "x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad"};
  for (const auto& c : kInnerChannels) {
    columns.push_back("ref_" + c.name);
    columns.push_back("err_" + c.name);
  }
  for (const char* u : kInputColumns) columns.emplace_back(u);
  for (int i = 0; i < 4; ++i) columns.push_back(rotor_column("cmd", i));
  require_columns(h, columns, "a closed-loop trace needs these columns");
  const std::vector<std::string> position_columns = {"ref_x", "ref_y", "err_x", "err_y"};
  bool position_mode = false;
  for (const auto& c : position_columns) position_mode = position_mode || h.has(c);
  if (position_mode) {
    require_columns(h, position_columns, "a position-mode trace needs all of ref_x, ref_y, err_x, err_y");
    columns.insert(columns.end(), position_columns.begin(), position_columns.end());
  }
  if (h.has("saturated")) columns.emplace_back("saturated");
  if (Figures::has_rotor_speeds(h)) {
    for (int i = 0; i < 4; ++i) columns.push_back(rotor_column("omega", i));
  }
  for (const auto* p : Figures::adaptive_parameters_present(h)) {
    for (const auto& c : kInnerChannels) {
      if (h.has(p->prefix + c.name)) columns.push_back(p->prefix + c.name);
    }
  }
  std::vector<std::string> path_columns;
  if (position_mode) path_columns = {"time_s", "x_m", "y_m", "z_m", "ref_x", "ref_y", "ref_z"};
  const DrawData d = read_draw_data(h, columns, path_columns);

  ensure_directory(out_dir);
  const std::filesystem::path dir(out_dir);
  const std::string suffix = ".tmp." + std::to_string(::getpid());
  TemporaryFiles temporaries;
  const DataFile data{temporaries.write((dir / ("figure_data.csv" + suffix)).string(), d.envelope_csv), "d_", columns};
  const DataFile path_data{
      position_mode ? temporaries.write((dir / ("figure_path.csv" + suffix)).string(), d.path_csv) : "", "p_",
      path_columns};
  const Figures figures{h, d, data, path_data, position_mode, title};
  FigureSet set;
  const auto draw = [&](const std::string& name, const std::string& body) {
    const std::string path = (dir / name).string();
    render_png(path, body);
    set.files.push_back(path);
  };
  draw("tracking.png", figures.tracking());
  draw("tracking_error.png", figures.tracking_error());
  draw("control_inputs.png", figures.control_inputs());
  if (!Figures::adaptive_parameters_present(h).empty()) draw("adaptive_parameters.png", figures.adaptive_parameters());
  if (position_mode) {
    draw("path_3d.png", figures.path_3d());
    draw("path_top.png", figures.path_top());
  }
  return set;
}

void write_convergence_figure(const std::string& history_csv, const std::string& png_path, const std::string& title) {
  // Columns 1 (evaluation) and 5 (cost) of the history (tune/tuning_record.hpp, history_columns).
  const std::string body =
      "set datafile separator ','\nset title " + gnuplot_quote(title) +
      "\nset xlabel 'evaluation'\nset ylabel 'cost J (best so far)'\nset logscale y\nset grid\nset key top right\n"
      "best = 1e300\nplot " + gnuplot_quote(history_csv) +
      " using 1:(best = ($5 < best ? $5 : best), best) every ::1 with lines lw 2 title 'best so far', \\\n  " +
      gnuplot_quote(history_csv) + " using 1:5 every ::1 with points pt 7 ps 0.3 lc rgb '#999999' title 'evaluations'\n";
  render_png(png_path, body, 1000, 600);
}

}  // namespace quadtune
