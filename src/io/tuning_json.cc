#include "quadtune/io/tuning_json.hpp"

#include <nlopt.h>

#include <algorithm>
#include <limits>
#include <tuple>

#include "quadtune/core/rules.hpp"
#include "quadtune/io/disturbance_set.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/io/scenario_json.hpp"

namespace quadtune {

namespace {

// ---- The formats (core/json_format.hpp) ---------------------------------------------------------

// {"scenario": SPEC, "count": n} (samples 0..n-1 of a spec), {"set": FILE, "count": n} or
// {"sets": [FILE, ...], "count": n} (held-out draws of disturbance sets), docs/formats.md §2.5.
FormatPtr training_format() {
  const char* held_out = "drawn held out: more samples of its generators, never one of the scenarios validate --set "
                         "flies (docs/formats.md §4.2)";
  return share(ObjectFormat("The training scenarios: count samples of a scenario, or count held-out draws of one or "
                            "more disturbance sets. Rule the loader also checks: every set has a monte_carlo entry.")
                   .integer("count", 1, 1000, "Number of training scenarios.")
                   .when_present("set", ObjectFormat().string("set", std::string("A disturbance set file (docs/formats.md "
                                                                                 "§4), relative to this file, ") +
                                                                         held_out + "."))
                   .when_present("sets", ObjectFormat().strings("sets", std::string("Disturbance set files, relative to "
                                                                                     "this file, drawn in turn, each ") +
                                                                           held_out + "."))
                   .when_absent("set", ObjectFormat().when_absent("sets", ObjectFormat().object(
                                                                               "scenario", scenario_format(), ""))));
}

// Reads "training_scenarios" into t: the scenario spec, or count held-out draws of the sets, scenario
// i being draw i / S of set i mod S.
void read_training(JsonReader r, TuningSpec& t) {
  t.training_count = static_cast<int>(r.integer("count"));
  if (r.has("set") || r.has("sets")) {
    if (r.has("set") && r.has("sets")) r.fail("sets", "must be absent when set is given (name one set or a list)");
    const std::string key = r.has("set") ? "set" : "sets";
    const std::vector<std::string> names = key == "set" ? std::vector<std::string>{r.string("set")} : r.strings("sets");
    if (names.empty()) r.fail("sets", "must name at least one disturbance set");
    std::vector<DisturbanceSet> sets;
    TrainingSet training;
    for (const std::string& name : names) {
      const std::string file = resolve_path(r.file(), name);
      try {
        sets.push_back(load_disturbance_set(file));
      } catch (const InputError& e) {
        r.fail(key, std::string("cannot use the disturbance set: ") + e.what());
      }
      if (sets.back().generator_count() == 0)
        r.fail(key, file + " has no monte_carlo entry to draw held-out training scenarios from");
      training.sets.push_back({file, sets.back().sha256, sets.back().name});
    }
    const int n = static_cast<int>(sets.size());
    for (int i = 0; i < t.training_count; ++i)
      training.scenarios.push_back(sets[static_cast<std::size_t>(i % n)].draw_held_out(DrawPool::training, i / n).scenario);
    t.training_set = std::move(training);
  } else {
    JsonReader spec = r.object("scenario");
    t.training = read_scenario_spec(spec);
  }
  r.finish();
}

FormatPtr make_stage_format() {
  using S = StageSpec;
  return share(
      ObjectFormat("One optimizer stage; each stage starts from the best point so far. Rule the loader also "
                   "checks: an NLopt algorithm name NLopt knows, which needs no local optimizer of its own.",
                   "stage")
          .number("max_time_s", S::kMaxTime, "Time budget of the stage, s.")
          .variants("optimizer", "The optimizer library.",
                    {{"nlopt", ObjectFormat("An NLopt algorithm (LD_* are fed the exact gradient).")
                                   .string("algorithm", "NLopt's name, e.g. GN_CRS2_LM, LN_BOBYQA, LD_LBFGS.")
                                   .integer("max_evaluations", S::kMaxEvaluations.lo, S::kMaxEvaluations.hi,
                                            "Evaluation budget.")
                                   .integer("multistart", S::kMultistart.lo, S::kMultistart.hi,
                                            "Local algorithms: random starts in all.")
                                   .number("ftol_rel", S::kTolerance, "Relative tolerance on the cost.")
                                   .number("xtol_rel", S::kTolerance, "Relative tolerance on the gains.")},
                     {"ceres", ObjectFormat("Ceres' nonlinear least squares on the residuals.")
                                   .choice("method", {"levenberg_marquardt", "dogleg"}, "Trust-region method.")
                                   .choice("jacobian", {"jet", "numeric"}, "Exact (Jet) or numeric Jacobian.")
                                   .integer("max_iterations", S::kMaxIterations.lo, S::kMaxIterations.hi,
                                            "Iteration budget.")
                                   .number("function_tolerance", S::kTolerance, "Ceres' function tolerance.")
                                   .choice("line_search", {"cubic", "quadratic", "bisection"},
                                           "Trial steps of Ceres' projected line search on the bounded problem: "
                                           "cubic (Ceres' default; a Jacobian per trial), quadratic or bisection "
                                           "(a plain evaluation per trial). Default cubic.")
                                   .optional()}}));
}

FormatPtr make_tuning_format() {
  using W = CostWeights;
  const FormatPtr entry = share(
      ObjectFormat("One searched gain. Rules the loader also checks: the gain belongs to the starting gain set's "
                   "controller, the bounds lie within the gain's range and hold the starting value, tied channels "
                   "start equal, a log scale has a positive lower bound, and Gamma's upper bound keeps "
                   "Gamma dt (1 + sigma) < 2.",
                   "search_entry")
          .string("gain", "A gain of the starting gain set's controller (or of the outer loop).")
          .strings("channels", "Channels tied to one value: z, roll, pitch, yaw, or \"outer_loop\" alone.")
          .at_least(1, "must name at least one channel (z, roll, pitch, yaw or outer_loop)")
          .numbers("bounds", 2, Range::any(), "[lower, upper] of the search.")
          .choice("scale", {"linear", "log"}, "Searched linearly or on a log scale."));
  const FormatPtr weights = share(ObjectFormat("Weights of the cost's terms (docs/cost.md).")
                                      .number("track", W::kWeight, "Tracking.")
                                      .number("effort", W::kWeight, "Control effort.")
                                      .number("chatter", W::kWeight, "Rotor command increments.")
                                      .number("saturation", W::kWeight, "Fraction of saturated ticks.")
                                      .number("crash", W::kCrashWeight, "Crash penalty."));
  const FormatPtr normalisers = share(
      ObjectFormat("Shared physical normalisers of the cost's terms (docs/cost.md §3): when present every controller "
                   "tuned on the problem divides by these instead of by its own starting flight's means, so equal "
                   "weights mean the same trade-off for every controller (quadtune compare). Absent: each tuning "
                   "normalises by its own starting gains.")
          .numbers("track", 4, Range::positive(1e12),
                   "N_c per reference channel (z, roll, pitch, yaw or x, y, z, yaw), m^2 or rad^2 (ise), m s or rad s (itae).")
          .numbers("effort", 4, Range::positive(1e12), "E_c per virtual input (u_z, u_roll, u_pitch, u_yaw), N^2 or (N m)^2.")
          .number("chatter", Range::positive(1e12), "C, (rad/s)^2 of rotor-command increment."));
  ObjectFormat aggregate("How the training scenarios' costs J_s make J (docs/cost.md §5.3).");
  aggregate.choice("measure", {"mean", "cvar", "worst"},
                   "Their mean, CVaR_alpha (the mean of the worst (1 - alpha) share) or the worst one.")
      .when("measure", "cvar",
            ObjectFormat().number("alpha", Range{0.0, 1.0, true, false},
                                  "The share of the best scenarios CVaR leaves out, 0 <= alpha < 1."));
  const FormatPtr cost = share(ObjectFormat("The cost J (docs/cost.md).")
                                   .choice("tracking", {"ise", "itae"}, "Tracking integral.")
                                   .object("weights", weights, "")
                                   .integer("window_ticks", W::kWindowTicks.lo, W::kWindowTicks.hi,
                                            "Ticks per residual window.")
                                   .object("normalisers", normalisers, "")
                                   .optional()
                                   .choice("normalisers_from", {"training_scenarios", "nominal_scenario"},
                                           "Without `normalisers`: the starting gains' flights the terms are "
                                           "normalised by (docs/cost.md §3), the training scenarios' mean "
                                           "(default) or the nominal scenario's alone (no parameter error, no "
                                           "disturbance), which does not change with the training set.")
                                   .optional()
                                   .object("aggregate", share(std::move(aggregate)),
                                           "Absent: the mean over the training scenarios.")
                                   .optional());
  const FormatPtr optimizer = share(ObjectFormat("The optimizer pipeline.")
                                        .integer("seed", 0, kMaxScenarioSeed, "Seed of the optimizers.")
                                        .integer("threads", 1, 256, "Threads evaluating training scenarios.")
                                        .objects("stages", stage_format(), "Stages run in order.")
                                        .at_least(1, "must list at least one optimizer stage"));
  return share(ObjectFormat("What `quadtune tune` searches and how (docs/formats.md). Rule the loader also "
                            "checks: each gain of each channel searched by one entry at most.",
                            "tuning")
                   .objects("search_space", entry, "The gains searched.")
                   .at_least(1, "must list at least one gain to search")
                   .object("cost", cost, "")
                   .object("training_scenarios", training_format(), "The training scenarios.")
                   .object("optimizer", optimizer, ""));
}

}  // namespace

const FormatPtr& stage_format() {
  static const FormatPtr format = make_stage_format();
  return format;
}

const FormatPtr& tuning_format() {
  static const FormatPtr format = make_tuning_format();
  return format;
}

namespace {

// The entry's gain and channels: the gain must be one of the controller's (of the outer loop, or at
// the same place of every channel named). Returns the gain's table entry.
const GainInfo& read_searched_gain(JsonReader& e, SearchParameter& p, const GainSet& start) {
  const auto names = inner_channel_names();
  p.gain = e.string("gain");
  p.channels = e.strings("channels");
  p.outer_loop = p.channels.size() == 1 && p.channels[0] == "outer_loop";
  // The table of the first channel named; the others must have the gain at the same place (checked below).
  const auto first = std::find(names.begin(), names.end(), p.channels[0]);
  const auto info_table =
      p.outer_loop ? outer_loop_gain_table(start.type)
                   : channel_gain_table(start.type, first == names.end() ? 0 : static_cast<std::size_t>(first - names.begin()));
  const auto it = std::find_if(info_table.begin(), info_table.end(), [&](const GainInfo& g) { return p.gain == g.name; });
  if (it == info_table.end()) {
    std::string list;
    for (const GainInfo& g : info_table) list += (list.empty() ? "" : ", ") + std::string(g.name);
    e.fail("gain", "\"" + p.gain + "\" is not a gain of " +
                       (p.outer_loop ? std::string("the outer loop")
                        : start.type == ControllerType::se3 ? std::string("se3 in channel ") + p.channels[0]
                                                            : std::string(to_string(start.type))) +
                       ": one of " + list);
  }
  p.gain_index = static_cast<int>(it - info_table.begin());
  if (p.outer_loop && start.mode != FlightMode::position)
    e.fail("channels", "the outer loop exists in position mode only");
  if (!p.outer_loop) {
    for (std::size_t i = 0; i < p.channels.size(); ++i) {
      const auto c = std::find(names.begin(), names.end(), p.channels[i]);
      if (c == names.end())
        e.fail_at(e.pointer("channels") + "/" + std::to_string(i),
                  "\"" + p.channels[i] + "\" is not a channel: one of z, roll, pitch, yaw (or outer_loop alone)");
      p.channel_indices.push_back(static_cast<int>(c - names.begin()));
      const auto own = channel_gain_table(start.type, static_cast<std::size_t>(c - names.begin()));
      if (own[static_cast<std::size_t>(p.gain_index)].name != p.gain)
        e.fail_at(e.pointer("channels") + "/" + std::to_string(i),
                  "\"" + p.gain + "\" is not a gain of " + to_string(start.type) + " in channel " + p.channels[i]);
    }
  }
  return *it;
}

// The entry's bounds and scale, within the gain's own range.
void read_search_bounds(JsonReader& e, SearchParameter& p, const GainInfo& info, const GainSet& start) {
  const auto bounds = e.numbers("bounds");
  p.lo = bounds[0];
  p.hi = bounds[1];
  const Range allowed{info.min, info.max, info.min_inclusive, info.max_inclusive};
  if (!allowed.contains(p.lo) || !allowed.contains(p.hi))
    e.fail("bounds", "[" + describe_value(p.lo) + ", " + describe_value(p.hi) + "] must lie within the range of " +
                         p.gain + ": " + allowed.describe());
  if (!(p.hi > p.lo)) e.fail("bounds", "the upper bound must be greater than the lower bound");
  p.log_scale = e.choice("scale") == 1;
  if (p.log_scale && !(p.lo > 0.0)) e.fail("scale", "a log scale needs a positive lower bound");
  const bool gamma = !p.outer_loop && p.gain == "Gamma";
  if (gamma) {
    // The loader's rule Gamma dt (1 + sigma) < 2 with the starting sigma; a candidate whose
    // searched sigma breaks it anyway is given the crash penalty (tune/tuning_cost.cc).
    const int sigma_index =
        start.type == ControllerType::annc ? static_cast<int>(annc_gain::sigma) : static_cast<int>(nntsmc_gain::sigma);
    double sigma = 0.0;
    for (int c : p.channel_indices) sigma = std::max(sigma, start.gains.channel[static_cast<std::size_t>(c)](sigma_index));
    const double dt = 1.0 / start.control_rate_hz;
    const double step = p.hi * dt * (1.0 + sigma);
    if (step >= 2.0)
      e.fail("bounds", "Gamma up to " + describe_value(p.hi) + " gives Gamma * dt * (1 + sigma) = " +
                           describe_value(step) +
                           " with the starting sigma at the gain set's rate: must stay < 2");
  }
}

// Each gain searched once; the starting gains inside the box, tied channels equal.
void check_searched_start(JsonReader& e, const SearchParameter& p, const GainSet& start,
                          std::vector<std::pair<bool, int>>& claimed) {
  for (int c : p.outer_loop ? std::vector<int>{0} : p.channel_indices) {
    const std::pair<bool, int> slot{p.outer_loop, p.gain_index * 4 + c};
    if (std::find(claimed.begin(), claimed.end(), slot) != claimed.end())
      e.fail("channels", p.label() + " is searched twice");
    claimed.push_back(slot);
  }
  std::vector<double> values;
  if (p.outer_loop) values.push_back(start.gains.outer(p.gain_index));
  for (int c : p.channel_indices) values.push_back(start.gains.channel[static_cast<std::size_t>(c)](p.gain_index));
  for (double v : values) {
    if (v < p.lo || v > p.hi)
      e.fail("bounds", "the starting gain set's " + p.label() + " = " + describe_value(v) + " lies outside [" +
                           describe_value(p.lo) + ", " + describe_value(p.hi) + "]");
    if (v != values[0])
      e.fail("channels", "tied channels must start equal: the starting gain set has " + describe_value(values[0]) +
                             " and " + describe_value(v) + " for " + p.gain);
  }
}

}  // namespace

SearchSpace read_search_space(JsonReader& problem, const std::string& key, const GainSet& start) {
  SearchSpace space;
  std::vector<std::pair<bool, int>> claimed;  // (outer, gain * 4 + channel) already searched
  const auto entries = problem.objects(key);
  for (JsonReader e : entries) {
    SearchParameter p;
    const GainInfo& info = read_searched_gain(e, p, start);
    read_search_bounds(e, p, info, start);
    e.finish();
    check_searched_start(e, p, start, claimed);
    space.parameters.push_back(p);
  }
  return space;
}

StageSpec read_stage(JsonReader& reader) {
  JsonReader r = reader.bound_to(*stage_format());
  StageSpec s;
  s.kind = r.choice("optimizer") == 0 ? OptimizerKind::nlopt : OptimizerKind::ceres;
  s.max_time_s = r.number("max_time_s");
  if (s.kind == OptimizerKind::nlopt) {
    s.algorithm = r.string("algorithm");
    s.max_evaluations = r.integer("max_evaluations");
    s.multistart = static_cast<int>(r.integer("multistart"));
    s.ftol_rel = r.number("ftol_rel");
    s.xtol_rel = r.number("xtol_rel");
  } else {
    s.method = r.choice("method") == 0 ? CeresMethod::levenberg_marquardt : CeresMethod::dogleg;
    s.jacobian = r.choice("jacobian") == 0 ? CeresJacobian::jet : CeresJacobian::numeric;
    s.max_iterations = static_cast<int>(r.integer("max_iterations"));
    s.function_tolerance = r.number("function_tolerance");
    if (r.has("line_search")) s.line_search = static_cast<CeresLineSearch>(r.choice("line_search"));
  }
  enforce(s.validate(), r);
  r.finish();
  return s;
}

TuningSpec read_tuning_spec(JsonReader& reader, const GainSet& start) {
  JsonReader r = reader.bound_to(*tuning_format());
  TuningSpec t;
  t.space = read_search_space(r, "search_space", start);

  JsonReader cost = r.object("cost");
  t.weights.tracking = cost.choice("tracking") == 0 ? TrackingIntegral::ise : TrackingIntegral::itae;
  JsonReader weights = cost.object("weights");
  t.weights.track = weights.number("track");
  t.weights.effort = weights.number("effort");
  t.weights.chatter = weights.number("chatter");
  t.weights.saturation = weights.number("saturation");
  t.weights.crash = weights.number("crash");
  t.weights.window_ticks = static_cast<int>(cost.integer("window_ticks"));
  if (const RuleCheck broken = t.weights.validate())
    (broken->field == "window_ticks" ? cost : weights).fail(broken->field, broken->message);
  if (cost.has("normalisers")) {
    JsonReader n = cost.object("normalisers");
    CostNormalisers shared;
    const std::vector<double> track = n.numbers("track"), effort = n.numbers("effort");
    for (int c = 0; c < 4; ++c) {
      shared.track(c) = track[static_cast<std::size_t>(c)];
      shared.effort(c) = effort[static_cast<std::size_t>(c)];
    }
    shared.chatter = n.number("chatter");
    n.finish();
    t.normalisers = shared;
  }
  if (cost.has("normalisers_from")) {
    if (t.normalisers)
      cost.fail("normalisers_from", "must be absent when normalisers are stated (they are used as they are)");
    t.normalisers_from = static_cast<NormaliserFlights>(cost.choice("normalisers_from"));
  }
  if (cost.has("aggregate")) {
    JsonReader a = cost.object("aggregate");
    t.aggregate.measure = static_cast<RiskMeasure>(a.choice("measure"));
    if (t.aggregate.measure == RiskMeasure::cvar) t.aggregate.alpha = a.number("alpha");
    a.finish();
  }
  weights.finish();
  cost.finish();

  read_training(r.object("training_scenarios"), t);

  JsonReader optimizer = r.object("optimizer");
  t.seed = static_cast<std::uint64_t>(optimizer.integer("seed"));
  t.threads = static_cast<int>(optimizer.integer("threads"));
  for (JsonReader stage : optimizer.objects("stages")) t.stages.push_back(read_stage(stage));
  optimizer.finish();
  r.finish();
  return t;
}

}  // namespace quadtune
