#pragma once
// What `quadtune validate` shows a person: figures of the scenario distribution (gnuplot, like
// report/figures.hpp), a summary table for the terminal, and report.html, one self-contained page
// (the figures embedded as data URIs) with the verdict, the inputs and their SHA-256, the
// requirements and the aggregates.
#include <string>
#include <vector>

#include "quadtune/io/validation_files.hpp"

namespace quadtune {

// Writes into out_dir:
//   error_distributions.png  empirical CDF over the scenarios that did not crash of the position RMS
//                            error and of each channel's RMS error (x axis: the metric and its unit),
//                            with every requirement's bound on that metric as a vertical line, green
//                            when it holds and red when not, both named in the legend
//   requirement_margins.png  value / bound of each requirement (1 is the bound; a crash count with
//                            bound 0 is drawn at 0 when it holds and at 2 when it does not); a bar
//                            whose rank reached a crash is drawn at 2 and marked "crashed"
// Returns the paths written; the gnuplot scripts are the two functions below.
std::vector<std::string> write_validation_figures(const std::vector<ScenarioOutcome>& outcomes,
                                                  const ValidationVerdict& verdict, FlightMode mode,
                                                  const std::string& out_dir, const std::string& title);

std::string distributions_script(const std::vector<ScenarioOutcome>& outcomes, const ValidationVerdict& verdict,
                                 FlightMode mode, const std::string& title);
std::string margins_script(const ValidationVerdict& verdict, const std::string& title);

// The terminal summary: the verdict, one line per requirement (value, bound, margin, the scenario
// that gave the value), and mean / p50 / p95 / p99 / worst of the position and channel RMS errors.
std::string validation_summary(const ValidationVerdict& verdict, FlightMode mode, int scenarios);

// report.html: `figures` (PNG paths) are read and embedded in order, captioned by file name.
std::string validation_html(const ValidationInputs& inputs, const ValidationVerdict& verdict, FlightMode mode,
                            const std::string& title, const std::string& tool, const std::vector<std::string>& figures);

// RFC 4648 base64 (with padding).
std::string base64(const std::string& bytes);

}  // namespace quadtune
