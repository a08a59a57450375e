#include "quadtune/report/validation_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "quadtune/io/csv.hpp"
#include "quadtune/report/figures.hpp"

namespace quadtune {

namespace {

std::vector<std::string> rms_metrics(FlightMode mode) {
  std::vector<std::string> m = {"position_rms_error_m"};
  for (const std::string& name : scenario_metric_names(mode))
    if (name.rfind("rms_error.", 0) == 0) m.push_back(name);
  return m;
}

std::string fixed(double x, int digits = 4) {
  if (!std::isfinite(x)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return buf;
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

std::string read_binary(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path + " to embed it in report.html");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// value / bound for the margins figure.
double bound_ratio(const RequirementResult& r) {
  if (!r.value) return 2.0;  // the scenario at the rank crashed
  if (r.requirement.max > 0.0) return *r.value / r.requirement.max;
  return r.holds ? 0.0 : 2.0;
}

// The unit of a metric the distributions show: m for positions, rad for angles.
std::string metric_unit(const std::string& metric) {
  const std::string channel = metric.substr(metric.rfind('.') + 1);
  if (metric.size() > 2 && metric.compare(metric.size() - 2, 2, "_m") == 0) return "m";
  if (channel == "x" || channel == "y" || channel == "z") return "m";
  if (channel == "roll" || channel == "pitch" || channel == "yaw") return "rad";
  return "";
}

std::string ecdf_panel(const std::vector<ScenarioOutcome>& outcomes, const ValidationVerdict& verdict,
                       const std::string& metric, int block) {
  std::vector<double> v;
  for (const ScenarioOutcome& o : outcomes)
    if (!o.metrics.crashed) v.push_back(scenario_metric(o.metrics, metric));
  std::sort(v.begin(), v.end());
  std::string s = "$d" + std::to_string(block) + " << EOD\n";
  for (std::size_t i = 0; i < v.size(); ++i)
    s += format_number(v[i]) + " " + format_number(static_cast<double>(i + 1) / static_cast<double>(v.size())) + "\n";
  s += "EOD\n";
  const std::string unit = metric_unit(metric);
  s += "set title " + gnuplot_quote(metric) + "\nunset arrow\nset xlabel " +
       gnuplot_quote(unit.empty() ? metric : metric + " (" + unit + ")") + "\n";
  double x_max = v.empty() ? 0.0 : v.back();
  for (const RequirementResult& r : verdict.requirements)
    if (r.requirement.metric == metric) x_max = std::max(x_max, r.requirement.max);
  s += "set xrange [0:" + format_number(x_max > 0.0 ? 1.05 * x_max : 1.0) + "]\n";
  bool holds = false, fails = false;
  for (const RequirementResult& r : verdict.requirements)
    if (r.requirement.metric == metric) {
      s += "set arrow from " + format_number(r.requirement.max) + ", graph 0 to " + format_number(r.requirement.max) +
           ", graph 1 nohead lw 2 lc rgb '" + (r.holds ? "#2a9d2a" : "#d62728") + "'\n";
      (r.holds ? holds : fails) = true;
    }
  // The arrows have no legend entry of their own: empty curves of their colours name them.
  std::string legend;
  if (holds) legend += ", NaN with lines lw 2 lc rgb '#2a9d2a' title 'bound, holds'";
  if (fails) legend += ", NaN with lines lw 2 lc rgb '#d62728' title 'bound, fails'";
  if (v.empty())
    return s + "set label 1 'every scenario crashed' at graph 0.5, 0.5 center\nplot [0:1] NaN notitle" + legend +
           "\nunset label 1\n";
  return s + "plot $d" + std::to_string(block) + " using 1:2 with steps lw 2 lc rgb '#1f77b4' title 'scenarios'" +
         legend + "\n";
}

int distribution_rows(FlightMode mode) { return static_cast<int>((rms_metrics(mode).size() + 1) / 2); }

}  // namespace

std::string distributions_script(const std::vector<ScenarioOutcome>& outcomes, const ValidationVerdict& verdict,
                                 FlightMode mode, const std::string& title) {
  const std::vector<std::string> metrics = rms_metrics(mode);
  std::string body = "set multiplot layout " + std::to_string(distribution_rows(mode)) + ",2 title " +
                     gnuplot_quote(title + ": distribution over the scenarios that did not crash (empirical CDF)") +
                     "\nset grid\nset key bottom right\nset ylabel 'fraction of scenarios'\nset yrange [0:1.02]\n";
  for (std::size_t i = 0; i < metrics.size(); ++i) body += ecdf_panel(outcomes, verdict, metrics[i], static_cast<int>(i));
  return body + "unset multiplot\n";
}

std::string margins_script(const ValidationVerdict& verdict, const std::string& title) {
  std::string bars = "$m << EOD\n";
  double y_max = 1.2;
  for (std::size_t i = 0; i < verdict.requirements.size(); ++i) {
    const RequirementResult& r = verdict.requirements[i];
    y_max = std::max(y_max, 1.1 * bound_ratio(r));
    // A double-quoted label: gnuplot splits data on blanks outside double quotes.
    std::string label = r.requirement.describe();
    std::replace(label.begin(), label.end(), '"', '\'');
    bars += std::to_string(i) + " " + format_number(bound_ratio(r)) + " " + (r.holds ? "0x2a9d2a" : "0xd62728") +
            " \"" + label + "\"\n";
  }
  bars += "EOD\n";
  bars += "set title " + gnuplot_quote(title + ": requirements, value / bound (1 is the bound)") +
          "\nset style fill solid 0.8\nset boxwidth 0.6\nset grid y\nset xtics rotate by -30 left\n"
          "set yrange [0:" + format_number(y_max) + "]\nset xrange [-0.6:" + std::to_string(verdict.requirements.size()) + "-0.4]\n"
          "set bmargin 12\nset rmargin 12\n"
          "plot $m using 1:2:3:xtic(4) with boxes lc rgb variable notitle, 1 with lines dt 2 lc rgb 'black' title 'bound'\n";
  // A bar whose rank reached a crash has no value: it stands at 2, marked, not as a small miss.
  std::string marks;
  for (std::size_t i = 0; i < verdict.requirements.size(); ++i) {
    const RequirementResult& r = verdict.requirements[i];
    if (r.value) continue;
    marks += "set label " + std::to_string(i + 1) + " " +
             gnuplot_quote("crashed (scenario " + std::to_string(r.scenario) + ")") + " at " + std::to_string(i) +
             ", 1 center rotate by 90 front\n";  // upright inside the bar: neighbours' marks do not overlap
  }
  return bars.insert(bars.rfind("plot $m"), marks);
}

std::vector<std::string> write_validation_figures(const std::vector<ScenarioOutcome>& outcomes,
                                                  const ValidationVerdict& verdict, FlightMode mode,
                                                  const std::string& out_dir, const std::string& title) {
  const std::string distributions = out_dir + "/error_distributions.png";
  render_png(distributions, distributions_script(outcomes, verdict, mode, title), 1000, 300 * distribution_rows(mode) + 100);
  const std::string margins = out_dir + "/requirement_margins.png";
  render_png(margins, margins_script(verdict, title), 1000, 600);
  return {distributions, margins};
}

namespace {

// "every requirement holds" or "3 of 6 requirements hold".
std::string requirements_held(const ValidationVerdict& v) {
  const auto held = std::count_if(v.requirements.begin(), v.requirements.end(), [](const auto& r) { return r.holds; });
  if (v.passed()) return "every requirement holds";
  if (v.not_enough_evidence()) return "every requirement on the flights holds, the evidence is too thin";
  return std::to_string(held) + " of " + std::to_string(v.requirements.size()) + " requirements hold";
}

// "PASS", "FAIL" or "NOT ENOUGH EVIDENCE".
const char* verdict_word(const ValidationVerdict& v) {
  return v.passed() ? "PASS" : v.not_enough_evidence() ? "NOT ENOUGH EVIDENCE" : "FAIL";
}

}  // namespace

std::string validation_summary(const ValidationVerdict& v, FlightMode mode, int scenarios) {
  std::ostringstream s;
  s << verdict_word(v) << ": " << requirements_held(v) << "; " << scenarios << " scenarios, "
    << v.crashed << " crashed, worst scenario " << v.worst_scenario << "\n";
  char evidence[200];
  std::snprintf(evidence, sizeof evidence,
                "  evidence: %d of %d scenarios failed (crashed or broke a bound on their own flight): a scenario of "
                "this world fails with probability at most %.3g at %.0f %% confidence (Clopper-Pearson)\n",
                v.failed, scenarios, failure_probability_bound(v.failed, scenarios, kEvidenceConfidence),
                100.0 * kEvidenceConfidence);
  s << evidence;
  for (const RequirementResult& r : v.requirements)
    if (v.wants_more_scenarios(r))
      s << "  " << r.requirement.describe() << " needs at least "
        << scenarios_needed(r.requirement.max, r.requirement.confidence)
        << " scenarios with none failing (more when some fail): validate with a larger --count\n";
  for (const RequirementResult& r : v.requirements) {
    s << "  " << (r.holds ? "ok  " : "FAIL") << "  " << r.requirement.describe() << ": ";
    if (!r.value)
      s << "scenario " << r.scenario << " crashed";
    else
      s << "value " << fixed(*r.value) << ", margin " << fixed(*r.margin)
        << (r.scenario >= 0 ? ", scenario " + std::to_string(r.scenario) : std::string());
    s << "\n";
  }
  char line[160];
  const int flown = v.aggregates.empty() ? scenarios : v.aggregates.front().count;
  if (flown < scenarios)
    s << "  statistics over the " << flown << " of " << scenarios << " scenarios that did not crash:\n";
  std::snprintf(line, sizeof line, "  %-26s %10s %10s %10s %10s %10s %8s\n", "metric", "mean", "p50", "p95", "p99",
                "worst", "scenario");
  s << line;
  for (const MetricSummary& m : v.aggregates) {
    const auto names = rms_metrics(mode);
    if (std::find(names.begin(), names.end(), m.metric) == names.end()) continue;
    std::snprintf(line, sizeof line, "  %-26s %10s %10s %10s %10s %10s %8d\n", m.metric.c_str(), fixed(m.mean).c_str(),
                  fixed(m.p50).c_str(), fixed(m.p95).c_str(), fixed(m.p99).c_str(), fixed(m.worst).c_str(),
                  m.worst_scenario);
    s << line;
  }
  return s.str();
}

std::string base64(const std::string& bytes) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned n = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    for (int k = 3; k >= 0; --k) out += table[(n >> (6 * k)) & 63];
  }
  if (i + 1 == bytes.size()) {
    const unsigned n = static_cast<unsigned char>(bytes[i]) << 16;
    out += table[(n >> 18) & 63];
    out += table[(n >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const unsigned n = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8);
    out += table[(n >> 18) & 63];
    out += table[(n >> 12) & 63];
    out += table[(n >> 6) & 63];
    out += '=';
  }
  return out;
}

std::string validation_html(const ValidationInputs& inputs, const ValidationVerdict& v, FlightMode mode,
                            const std::string& title, const std::string& tool, const std::vector<std::string>& figures) {
  std::ostringstream h;
  const bool pass = v.passed();
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" << html_escape(title)
    << "</title>\n<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}"
       "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}"
       "th{background:#eee}td.l{text-align:left}.pass{color:#2a7a2a}.fail{color:#c62828}img{max-width:100%}"
       "code{font-size:90%}</style></head><body>\n";
  h << "<h1>" << html_escape(title) << "</h1>\n<p class=\"" << (pass ? "pass" : "fail") << "\"><b>"
    << verdict_word(v) << "</b>: " << requirements_held(v) << " over " << inputs.value("count", 0)
    << " scenarios; " << v.crashed << " crashed; worst scenario " << v.worst_scenario << ".</p>\n";
  h << "<h2>Inputs</h2>\n<table><tr><th>input</th><th>file</th><th>SHA-256</th></tr>\n";
  for (const char* key : {"problem", "gain_set", "scenarios", "requirements"}) {
    if (!inputs.contains(key)) continue;
    const auto& in = inputs.at(key);
    h << "<tr><td class=\"l\">" << key << "</td><td class=\"l\">"
      << html_escape(in.contains("file") ? in.at("file").get<std::string>() : in.value("kind", ""))
      << "</td><td class=\"l\"><code>" << html_escape(in.contains("sha256") ? in.at("sha256").get<std::string>() : "")
      << "</code></td></tr>\n";
  }
  h << "</table>\n<h2>Requirements</h2>\n<table><tr><th>status</th><th>requirement</th><th>value</th><th>margin</th>"
       "<th>scenario</th></tr>\n";
  for (const RequirementResult& r : v.requirements)
    h << "<tr><td class=\"l " << (r.holds ? "pass\">ok" : "fail\">FAIL") << "</td><td class=\"l\">"
      << html_escape(r.requirement.describe()) << "</td><td>" << (r.value ? fixed(*r.value, 6) : "crashed") << "</td><td>"
      << (r.margin ? fixed(*r.margin, 6) : "-") << "</td><td>" << r.scenario << "</td></tr>\n";
  h << "</table>\n<h2>Aggregates (scenarios that did not crash)</h2>\n<table><tr><th>metric</th><th>count</th>"
       "<th>mean</th><th>p50</th><th>p95</th><th>p99</th><th>worst</th><th>worst scenario</th></tr>\n";
  for (const MetricSummary& m : v.aggregates)
    h << "<tr><td class=\"l\">" << m.metric << "</td><td>" << m.count << "</td><td>" << fixed(m.mean, 6) << "</td><td>"
      << fixed(m.p50, 6) << "</td><td>" << fixed(m.p95, 6) << "</td><td>" << fixed(m.p99, 6) << "</td><td>"
      << fixed(m.worst, 6) << "</td><td>" << m.worst_scenario << "</td></tr>\n";
  h << "</table>\n<h2>Figures</h2>\n";
  for (const std::string& f : figures) {
    const std::string name = f.substr(f.find_last_of('/') + 1);
    h << "<figure><img alt=\"" << html_escape(name) << "\" src=\"data:image/png;base64," << base64(read_binary(f))
      << "\"><figcaption>" << html_escape(name) << "</figcaption></figure>\n";
  }
  h << "<p><small>" << html_escape(tool) << "; mode " << to_string(mode)
    << ". Percentiles are nearest-rank; a crashed scenario ranks above every flown one.</small></p>\n</body></html>\n";
  return h.str();
}

}  // namespace quadtune
