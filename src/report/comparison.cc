#include "quadtune/report/comparison.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "quadtune/report/figures.hpp"

namespace quadtune {
namespace {

// The paper's Table 1 (section 5.3): tracking error, control effort, robustness; no units or definitions given.
struct PaperRow {
  const char* controller;
  double tracking, effort;
  const char* robustness;
};
constexpr PaperRow kTable1[] = {{"nntsmc", 0.05, 1.2, "High"}, {"smc", 0.12, 1.8, "Medium"}, {"annc", 0.08, 1.5, "Medium"}};

const PaperRow* paper_row(const std::string& controller) {
  for (const PaperRow& r : kTable1)
    if (controller == r.controller) return &r;
  return nullptr;
}

std::string num(double x, int digits = 4) {
  if (!std::isfinite(x)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return buf;
}

std::string f_or(double x) {
  if (!std::isfinite(x)) return "NaN";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", x);
  return buf;
}

nlohmann::ordered_json number_or_null(double x) { return std::isfinite(x) ? nlohmann::ordered_json(x) : nlohmann::ordered_json(); }

double mean(const std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  double s = 0.0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

// Nearest rank (sim/requirements.hpp) of the finite values.
double percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(nearest_rank(p, static_cast<int>(v.size())) - 1)];
}

nlohmann::ordered_json reading_json(const ComparisonReading& r) {
  nlohmann::ordered_json j;
  j["tracking_error"] = {{"mean", number_or_null(r.tracking_mean)}, {"p95", number_or_null(r.tracking_p95)},
                         {"worst", number_or_null(r.tracking_worst)}};
  j["position_rms_error_m_mean"] = number_or_null(r.position_rms_mean);
  j["effort_above_feedforward"] = {{"u_z_N", number_or_null(r.effort_z_N)}, {"torque_Nm", number_or_null(r.effort_torque_Nm)}};
  j["effort_u_z_minus_hover_N"] = number_or_null(r.effort_z_total_N);
  j["chattering_mean_squared_increment_radps2"] = number_or_null(r.chattering);
  j["saturation_time_s"] = number_or_null(r.saturation_time_s);
  j["scenarios_flown"] = r.flown;
  return j;
}

const ControllerComparison* find(const ComparisonRun& run, const std::string& controller) {
  for (const ControllerComparison& c : run.controllers)
    if (c.controller == controller) return &c;
  return nullptr;
}

}  // namespace

double combined_tracking_error(const FlightMetrics& m, FlightMode mode) {
  const std::vector<std::string> channels =
      mode == FlightMode::attitude ? std::vector<std::string>{"z", "roll", "pitch", "yaw"}
                                   : std::vector<std::string>{"x", "y", "z", "yaw"};
  double sum = 0.0;
  for (const std::string& c : channels) sum += std::pow(scenario_metric(m, "rms_error." + c), 2);
  return std::sqrt(sum / 4.0);
}

ComparisonReading reading_of(const std::vector<FlightMetrics>& metrics, const std::vector<Eigen::Vector4d>& effort_ff,
                             FlightMode mode, std::vector<double>* tracking) {
  ComparisonReading r;
  std::vector<double> track, pos, ez, et, ezt, chat, sat;
  if (tracking) tracking->clear();
  for (std::size_t i = 0; i < metrics.size(); ++i) {
    const FlightMetrics& m = metrics[i];
    if (m.crashed) {
      if (tracking) tracking->push_back(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    const double t = combined_tracking_error(m, mode);
    if (tracking) tracking->push_back(t);
    track.push_back(t);
    pos.push_back(m.position_rms_error_m);
    ez.push_back(effort_ff[i](0));
    et.push_back(std::sqrt(effort_ff[i].tail<3>().squaredNorm() / 3.0));
    ezt.push_back(m.control_effort_rms(0));
    chat.push_back(m.chattering_mean_squared_increment);
    sat.push_back(m.saturation_time_s);
  }
  r.flown = static_cast<int>(track.size());
  r.tracking_mean = mean(track);
  r.tracking_p95 = percentile(track, 95.0);
  r.tracking_worst = percentile(track, 100.0);
  r.position_rms_mean = mean(pos);
  r.effort_z_N = mean(ez);
  r.effort_torque_Nm = mean(et);
  r.effort_z_total_N = mean(ezt);
  r.chattering = mean(chat);
  r.saturation_time_s = mean(sat);
  return r;
}

ErrorTrace error_trace(const FlightRecord& r, int every) {
  ErrorTrace t;
  for (std::size_t k = 0; k < r.size(); k += static_cast<std::size_t>(std::max(1, every))) {
    std::array<double, 5> row{r.time_s[k], 0, 0, 0, 0};
    if (r.mode == FlightMode::attitude) {
      for (int c = 0; c < 4; ++c) row[static_cast<std::size_t>(c + 1)] = r.channel[k][static_cast<std::size_t>(c)].error;
    } else {
      row[1] = r.horizontal_error[k](0);
      row[2] = r.horizontal_error[k](1);
      row[3] = r.channel[k][0].error;
      row[4] = r.channel[k][3].error;
    }
    t.push_back(row);
  }
  return t;
}

std::string comparison_json(const ComparisonRun& run) {
  nlohmann::ordered_json j;
  j["format"] = "quadtune.comparison";
  j["version"] = 1;
  j["tool"] = run.tool;
  j["problem"] = {{"file", run.problem_file}, {"sha256", run.problem_sha256}, {"name", run.problem_name}};
  j["scenarios"] = run.scenarios;
  j["window_start_s"] = run.window_start_s;
  j["definitions"] = "README.md, \"Comparison\": every metric twice, over the whole flight and over t >= window_start_s";
  nlohmann::ordered_json fair;
  fair["pipeline"] = run.stages;
  fair["normalisers"] = run.normalisers == "shared"
                            ? "shared: the problem's tuning.cost.normalisers, the same for every controller"
                            : "own: each controller's starting flights (the problem states no cost.normalisers; equal "
                              "weights then mean different trade-offs)";
  fair["training_scenarios"] = "the problem's tuning.training_scenarios, the same for every controller";
  j["fairness"] = fair;
  j["controllers"] = nlohmann::ordered_json::array();
  for (const ControllerComparison& c : run.controllers) {
    nlohmann::ordered_json o;
    o["controller"] = c.controller;
    o["start_gain_set"] = c.start_gain_set;
    o["tuned_gain_set"] = c.tuned_gain_set;
    o["gains_searched"] = c.gains_searched;
    o["budget"] = {{"nlopt_evaluations", c.budget_nlopt_evaluations}, {"ceres_iterations", c.budget_ceres_iterations}};
    o["evaluations_used"] = c.evaluations;
    o["stage_evaluations"] = c.stage_evaluations;
    o["cost_start"] = c.cost_start;
    o["cost_tuned"] = c.cost_best;
    o["gains_at_bounds"] = nlohmann::ordered_json::array();
    for (const GainAtBound& b : c.at_bounds)
      o["gains_at_bounds"].push_back({{"gain", b.label}, {"bound", b.upper ? "upper" : "lower"}, {"value", b.bound}});
    o["tune_wall_s"] = c.tune_wall_s;
    o["validate_wall_s"] = c.validate_wall_s;
    o["whole_flight"] = reading_json(c.whole);
    o["window"] = reading_json(c.window);
    o["robustness"] = {{"pass_rate", c.pass_rate},
                       {"crashed", c.crashed},
                       {"verdict", c.verdict.name()},
                       {"tracking_error_p95_whole", number_or_null(c.whole.tracking_p95)},
                       {"tracking_error_worst_whole", number_or_null(c.whole.tracking_worst)},
                       {"tracking_error_p95_window", number_or_null(c.window.tracking_p95)},
                       {"tracking_error_worst_window", number_or_null(c.window.tracking_worst)}};
    o["requirements"] = nlohmann::ordered_json::array();
    for (const RequirementResult& r : c.verdict.requirements) o["requirements"].push_back(requirement_json(r));
    o["aggregates"] = nlohmann::ordered_json::object();
    for (const MetricSummary& s : c.verdict.aggregates)
      o["aggregates"][s.metric] = {{"mean", number_or_null(s.mean)}, {"p95", number_or_null(s.p95)},
                                   {"worst", number_or_null(s.worst)}};
    o["tracking_error_per_scenario"] = {{"whole", nlohmann::ordered_json::array()}, {"window", nlohmann::ordered_json::array()}};
    for (double v : c.tracking_whole) o["tracking_error_per_scenario"]["whole"].push_back(number_or_null(v));
    for (double v : c.tracking_window) o["tracking_error_per_scenario"]["window"].push_back(number_or_null(v));
    j["controllers"].push_back(o);
  }
  nlohmann::ordered_json paper = nlohmann::ordered_json::array();
  for (const PaperRow& r : kTable1)
    paper.push_back({{"controller", r.controller}, {"tracking_error", r.tracking}, {"control_effort", r.effort},
                     {"robustness", r.robustness}});
  j["paper_table_1"] = paper;
  nlohmann::ordered_json ratios = nlohmann::ordered_json::object();
  const ControllerComparison* nn = find(run, "nntsmc");
  for (const char* other : {"smc", "annc"}) {
    const ControllerComparison* o = find(run, other);
    const PaperRow* pn = paper_row("nntsmc");
    const PaperRow* po = paper_row(other);
    nlohmann::ordered_json r;
    r["paper_tracking"] = pn->tracking / po->tracking;
    r["paper_effort"] = pn->effort / po->effort;
    if (nn && o) {
      r["tracking_whole"] = number_or_null(nn->whole.tracking_mean / o->whole.tracking_mean);
      r["tracking_window"] = number_or_null(nn->window.tracking_mean / o->window.tracking_mean);
      r["effort_z_whole"] = number_or_null(nn->whole.effort_z_N / o->whole.effort_z_N);
      r["effort_z_window"] = number_or_null(nn->window.effort_z_N / o->window.effort_z_N);
    }
    ratios[std::string("nntsmc/") + other] = r;
  }
  j["ratios"] = ratios;
  return j.dump(2) + "\n";
}

std::string comparison_markdown(const ComparisonRun& run) {
  std::string s = "# " + run.problem_name + ": controllers compared (" + std::to_string(run.count) +
                  " validation scenarios)\n\n";
  s += "Each controller tuned with the same pipeline, training scenarios and budget, then flown on the same scenarios. "
       "Metrics as defined in README.md \"Comparison\"; each in two readings: the whole flight | t >= " +
       num(run.window_start_s) + " s. Normalisers: " + run.normalisers + ".\n\n";
  s += "| controller | tracking error (mean) | p95 | worst | effort above ff u_z (N) | torque above ff (N m) | "
       "chattering ((rad/s)^2) | saturation (s) | pass rate | Table 1 (paper's problem): tracking | effort | robustness |\n";
  s += "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const ControllerComparison& c : run.controllers) {
    const PaperRow* p = paper_row(c.controller);
    auto both = [](double a, double b) { return num(a) + " \\| " + num(b); };
    s += "| " + c.controller + " | " + both(c.whole.tracking_mean, c.window.tracking_mean) + " | " +
         both(c.whole.tracking_p95, c.window.tracking_p95) + " | " + both(c.whole.tracking_worst, c.window.tracking_worst) +
         " | " + both(c.whole.effort_z_N, c.window.effort_z_N) + " | " +
         both(c.whole.effort_torque_Nm, c.window.effort_torque_Nm) + " | " + both(c.whole.chattering, c.window.chattering) +
         " | " + both(c.whole.saturation_time_s, c.window.saturation_time_s) + " | " + num(c.pass_rate, 3) + " | " +
         (p ? num(p->tracking) : "—") + " | " + (p ? num(p->effort) : "—") + " | " + (p ? p->robustness : "—") + " |\n";
  }
  const ControllerComparison* nn = find(run, "nntsmc");
  s += "\nRatios NN-TSMC / other (tracking error mean, whole | window; paper):\n\n| ratio | ours, whole | ours, window | paper |\n|---|---|---|---|\n";
  for (const char* other : {"smc", "annc"}) {
    const ControllerComparison* o = find(run, other);
    const double paper = paper_row("nntsmc")->tracking / paper_row(other)->tracking;
    s += std::string("| nntsmc/") + other + " | " + (nn && o ? num(nn->whole.tracking_mean / o->whole.tracking_mean, 3) : "—") +
         " | " + (nn && o ? num(nn->window.tracking_mean / o->window.tracking_mean, 3) : "—") + " | " + num(paper, 3) + " |\n";
  }
  s += "\nFairness (budget: the NLopt stages' evaluations + the Ceres stages' iterations; used: evaluations, the start's "
       "included, per stage in brackets):\n\n| controller | gains searched | budget | used | cost start → tuned | gains on a bound | tune wall (s) | validate wall (s) |\n|---|---|---|---|---|---|---|---|\n";
  for (const ControllerComparison& c : run.controllers) {
    std::string bounds;
    for (const GainAtBound& b : c.at_bounds) bounds += (bounds.empty() ? "" : ", ") + b.label + (b.upper ? " (upper)" : " (lower)");
    std::string per;
    for (long e : c.stage_evaluations) per += (per.empty() ? "" : " + ") + std::to_string(e);
    s += "| " + c.controller + " | " + std::to_string(c.gains_searched) + " | " + std::to_string(c.budget_nlopt_evaluations) +
         " evaluations + " + std::to_string(c.budget_ceres_iterations) + " iterations | " + std::to_string(c.evaluations) +
         " (1 + " + per + ") | " + num(c.cost_start) + " → " + num(c.cost_best) + " | " +
         (bounds.empty() ? "none" : bounds) + " | " + num(c.tune_wall_s, 3) + " | " + num(c.validate_wall_s, 3) + " |\n";
  }
  s += "\nThe paper's Table 1 defines neither its tracking error nor its effort (README.md \"Comparison\"); its numbers are "
       "shown beside ours, not as the same measurement.\n";
  return s;
}

std::string comparison_csv(const ComparisonRun& run) {
  std::string s = "controller,reading,tracking_error_mean,tracking_error_p95,tracking_error_worst,position_rms_error_m_mean,"
                  "effort_above_ff_u_z_N,effort_above_ff_torque_Nm,effort_u_z_minus_hover_N,chattering_radps2,"
                  "saturation_time_s,pass_rate,budget_nlopt_evaluations,budget_ceres_iterations,evaluations_used,tune_wall_s\n";
  char buf[64];
  auto f = [&](double x) {
    std::snprintf(buf, sizeof buf, "%.17g", x);
    return std::string(buf);
  };
  for (const ControllerComparison& c : run.controllers)
    for (const auto& [name, r] : {std::pair{"whole", &c.whole}, std::pair{"window", &c.window}})
      s += c.controller + "," + name + "," + f(r->tracking_mean) + "," + f(r->tracking_p95) + "," + f(r->tracking_worst) +
           "," + f(r->position_rms_mean) + "," + f(r->effort_z_N) + "," + f(r->effort_torque_Nm) + "," +
           f(r->effort_z_total_N) + "," + f(r->chattering) + "," + f(r->saturation_time_s) + "," + f(c.pass_rate) + "," +
           std::to_string(c.budget_nlopt_evaluations) + "," + std::to_string(c.budget_ceres_iterations) + "," +
           std::to_string(c.evaluations) + "," + f(c.tune_wall_s) + "\n";
  return s;
}

void write_comparison_figures(const ComparisonRun& run, const std::vector<ErrorTrace>& traces, const std::string& out_dir,
                              const std::string& title) {
  static const char* colours[] = {"#1f77b4", "#d62728", "#2a9d2a", "#ff7f0e", "#9467bd", "#8c564b"};
  std::string body = "set multiplot layout 1,2 title " +
                     gnuplot_quote(title + ": tracking error over the scenarios (empirical CDF)") +
                     "\nset grid\nset ylabel 'fraction of scenarios'\nset yrange [0:1.02]\nset key bottom right\n";
  int block = 0;
  for (int reading = 0; reading < 2; ++reading) {
    std::string plots;
    for (std::size_t i = 0; i < run.controllers.size(); ++i) {
      const ControllerComparison& c = run.controllers[i];
      std::vector<double> v;
      for (double x : reading == 0 ? c.tracking_whole : c.tracking_window)
        if (std::isfinite(x)) v.push_back(x);
      std::sort(v.begin(), v.end());
      const std::string name = "$d" + std::to_string(block++);
      body += name + " << EOD\n";
      for (std::size_t k = 0; k < v.size(); ++k)
        body += f_or(v[k]) + " " + f_or(static_cast<double>(k + 1) / static_cast<double>(v.size())) + "\n";
      body += "EOD\n";
      if (!v.empty())
        plots += std::string(plots.empty() ? "" : ", ") + name + " using 1:2 with steps lw 2 lc rgb '" + colours[i % 6] +
                 "' title " + gnuplot_quote(c.controller);
    }
    body += "set title " +
            gnuplot_quote(reading == 0 ? std::string("whole flight") : "t >= " + num(run.window_start_s) + " s") +
            "\nset xlabel 'tracking error (RMS over the four channels)'\nset logscale x\n";
    body += plots.empty() ? "plot [0:1] NaN notitle\n" : "plot " + plots + "\n";
  }
  body += "unset multiplot\n";
  render_png(out_dir + "/error_distributions.png", body, 1200, 500);

  const std::vector<std::string> channels = run.mode == FlightMode::attitude
                                                ? std::vector<std::string>{"z (m)", "roll (rad)", "pitch (rad)", "yaw (rad)"}
                                                : std::vector<std::string>{"x (m)", "y (m)", "z (m)", "yaw (rad)"};
  std::string fb;
  for (std::size_t i = 0; i < traces.size(); ++i) {
    fb += "$f" + std::to_string(i) + " << EOD\n";
    for (const auto& row : traces[i])
      fb += f_or(row[0]) + " " + f_or(row[1]) + " " + f_or(row[2]) + " " + f_or(row[3]) + " " + f_or(row[4]) + "\n";
    fb += "EOD\n";
  }
  fb += "set multiplot layout 2,2 title " + gnuplot_quote(title + ": one flight of each controller, the problem's scenario") +
        "\nset grid\nset xlabel 't (s)'\nset key top right\n";
  for (int c = 0; c < 4; ++c) {
    fb += "set title " + gnuplot_quote("error " + channels[static_cast<std::size_t>(c)]) + "\nplot ";
    for (std::size_t i = 0; i < traces.size() && i < run.controllers.size(); ++i)
      fb += std::string(i ? ", " : "") + "$f" + std::to_string(i) + " using 1:" + std::to_string(c + 2) +
            " with lines lw 1.5 lc rgb '" + colours[i % 6] + "' title " + gnuplot_quote(run.controllers[i].controller);
    fb += "\n";
  }
  fb += "unset multiplot\n";
  render_png(out_dir + "/flights.png", fb, 1200, 900);
}

}  // namespace quadtune
