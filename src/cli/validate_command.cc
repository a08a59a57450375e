// quadtune validate: flies a gain set through every scenario of a disturbance set (or of the
// problem's validation section), judges the requirements and writes, under --out:
//   validation.json   the verdict bound to the SHA-256 of the gain set, the problem, the set and the
//                     requirements; aggregates and each requirement's value, margin and scenario
//   scenarios.json, scenarios.csv, aggregates.csv   every scenario and the statistics
//   error_distributions.png, requirement_margins.png, worst_scenario/ (trace and figures), report.html
// --shard I/N flies one slice and writes shard-I-of-N.json instead; quadtune merge combines the
// slices into the same files a single run writes. Exit status: 0 every requirement holds, 1 one
// fails, 2 bad input (docs/formats.md §7), 130/143 stopped by SIGINT/SIGTERM (cli/interrupt.hpp:
// nothing is written then; an existing output directory stays as it was). The output directory is
// checked before anything is flown and replaced whole (io/output_files.hpp, docs/formats.md §0.1).
// The loading, judging and writing are quadtune/workflow/validate.hpp's; the command parses the
// options, flies the scenarios (with its progress, on threads, shards or MPI ranks) and prints.
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>

#include "cli/commands.hpp"
#include "cli/tool_identity.hpp"
#include "cli/interrupt.hpp"
#include "cli/mpi_deadline.hpp"
#include "cli/mpi_world.hpp"
#include "cli/progress.hpp"
#include "cli/warnings.hpp"
#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/output_files.hpp"
#include "quadtune/io/scenario_json.hpp"
#include "quadtune/io/validation_files.hpp"
#include "quadtune/report/validation_report.hpp"
#include "quadtune/workflow/margins.hpp"
#include "quadtune/workflow/validate.hpp"

namespace quadtune::cli {
namespace {

const std::string kTool = tool_description();

struct ValidateOptions {
  ValidationRequest request;
  std::string out_dir, shard;
  int threads = 0;
  bool figures = true, quiet = false, force = false;
  bool has_shard = false;  // given, even as ""
  bool margins = false;
  MarginOptions margin_options;
};

ValidationJob load_job(const ValidateOptions& o) { return load_validation_job(o.request, stderr_warnings(o.quiet)); }

// "I/N" with 1 <= I <= N <= 100000, both decimal digits only: sscanf's %d took "" for not given and
// wrapped 4294967297 to 1.
std::pair<int, int> parse_shard(const std::string& text) {
  const auto number = [&text](std::size_t begin, std::size_t end) {
    int value = 0;
    const char* first = text.data() + begin;
    const char* last = text.data() + end;
    const auto [stop, error] = std::from_chars(first, last, value);
    const bool digits = first != last && *first >= '0' && *first <= '9' && stop == last && error == std::errc();
    return digits ? value : -1;
  };
  const std::size_t slash = text.find('/');
  const int i = slash == std::string::npos ? -1 : number(0, slash);
  const int n = slash == std::string::npos ? -1 : number(slash + 1, text.size());
  if (n < 1 || n > 100000 || i < 1 || i > n)
    throw InputError("--shard: \"" + text + "\" must be I/N with 1 <= I <= N <= 100000 (e.g. 3/8)");
  return {i, n};
}

class ScenarioProgress {
 public:
  explicit ScenarioProgress(bool quiet) : quiet_(quiet), terminal_(::isatty(2) == 1) {}
  void operator()(int flown, int total) {
    if (quiet_) return;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double rate = elapsed > 0 ? flown / elapsed : 0.0;
    const double left = rate > 0 ? (total - flown) / rate : 0.0;
    if (terminal_) {
      std::fprintf(stderr, "\r  %s %d/%d scenarios  %.1f/s  ~%.0f s left   ",
                   progress_bar(static_cast<double>(flown) / std::max(1, total)).c_str(), flown, total, rate, left);
      if (flown == total) std::fputc('\n', stderr);
    } else if (elapsed - last_ >= 2.0 || flown == total) {
      std::fprintf(stderr, "  %d of %d scenarios flown, %.1f/s, about %.0f s left\n", flown, total, rate, left);
      last_ = elapsed;
    }
  }

 private:
  bool quiet_, terminal_;
  double last_ = -1e9;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

std::vector<ScenarioOutcome> fly(const ValidationJob& job, int first, int last, int threads, bool quiet) {
  ScenarioProgress progress(quiet);
  // A signal stops the flying after the flights in the air (fly_scenarios stops on an exception).
  return fly_scenarios(job.problem, job.gains, *job.source, first, last, threads,
                       [](const Scenario& s) { return scenario_to_json(s); },
                       [&progress](int flown, int total) {
                         progress(flown, total);
                         throw_if_interrupted();
                       });
}

// --worst-case: the search from the worst Monte Carlo scenario, written under out/worst_case/;
// returns the summary that validation.json carries.
nlohmann::ordered_json write_worst_case(const ValidationJob& job, const ValidateOptions& o, int start,
                                        const std::string& out, const std::string& title, const std::string& shown) {
  const WorstCaseOutcome w = quadtune::write_worst_case(job, o.request.worst, start, out, title, o.figures);
  if (!o.quiet)
    std::cout << "worst case: severity score " << w.found.search.best_value << " after " << w.found.search.evaluations
              << " flights (scenario " << start << ", the worst flown, scored " << w.found.start_margin
              << "); requirements " << (w.holds ? "hold" : "do NOT hold") << " there; fly it: quadtune simulate --problem "
              << job.problem.file << " --gains " << job.inputs["gain_set"]["file"].get<std::string>() << " --set "
              << shown << "/worst_case/worst_case_set.json --scenario " << w.replay_index << "\n";
  return w.summary;
}

// The outputs of a whole validation (a single run or merged shards) into the staging directory,
// then swapped in; returns the exit status.
int default_threads() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

// --margins: the loop-gain and delay margins over the first scenarios (workflow/margins.hpp).
nlohmann::ordered_json measure_and_print_margins(const ValidationJob& job, const ValidateOptions& o) {
  const Margins m = measure_margins(job, o.margin_options, o.threads > 0 ? o.threads : default_threads(), &g_interrupt);
  if (!o.quiet) {
    if (!m.nominal_holds)
      std::cout << "margins: the requirements do not hold on the first " << m.scenarios
                << " scenarios as they are: no margin\n";
    else
      std::cout << "margins over the first " << m.scenarios << " scenarios: every requirement holds for loop gains "
                << m.gain_down << " to " << m.gain_up << " (searched " << o.margin_options.gain_min << " to "
                << o.margin_options.gain_max << ") and " << m.delay_ticks << " extra ticks of command delay ("
                << m.delay_s * 1e3 << " ms; searched to " << o.margin_options.max_delay_ticks << ")\n";
  }
  return margins_json(m, o.margin_options);
}

int write_outputs(const ValidationJob& job, const std::vector<ScenarioOutcome>& outcomes, OutputDirectory& staging,
                  const ValidateOptions& o) {
  const std::string& out = staging.path();
  const ValidationVerdict verdict = write_validation_files(job, outcomes, out, o.figures, kTool, &g_interrupt);
  if (!o.quiet) std::cout << validation_summary(verdict, job.problem.mode, job.count);
  const nlohmann::ordered_json worst_case =
      o.request.worst_case
          ? write_worst_case(job, o, verdict.worst_scenario, out, validation_title(job), staging.target())
          : nlohmann::ordered_json();
  const nlohmann::ordered_json margins = o.margins ? measure_and_print_margins(job, o) : nlohmann::ordered_json();
  throw_if_interrupted();
  // The verdict last: a validation.json present means every other file is complete.
  write_file_atomically(out + "/validation.json", validation_json(job.inputs, verdict, kTool, worst_case, margins));
  staging.commit();
  if (!o.quiet) std::cout << "wrote " << staging.target() << "\n";
  return verdict.passed() ? 0 : 1;
}

// mpirun -n K: rank r flies shard r + 1 of K, rank 0 gathers the shards, merges them and writes
// what a single process writes; every rank returns rank 0's exit status.
int run_validate_ranks(const ValidationJob& job, const ValidateOptions& o, const std::string& out, int threads) {
  const MpiWorld& world = mpi_world();
  if (o.has_shard) throw InputError("--shard: under mpirun the ranks share the scenarios already; give one of them");
  const auto [first, last] = shard_range(world.rank() + 1, world.size(), job.count);
  OutputDirectory::check(out, o.force, "--out");
  std::unique_ptr<OutputDirectory> staging;
  std::unique_ptr<SigkillDeadline> deadline;  // mpirun's SIGKILL follows its SIGTERM (cli/mpi_deadline.hpp)
  if (world.rank() == 0) {
    staging = std::make_unique<OutputDirectory>(out, o.force, "--out");
    deadline = std::make_unique<SigkillDeadline>(*staging, SigkillDeadline::Settle::discard, g_interrupt,
                                                 "quadtune validate: mpirun is ending the job; nothing written");
  }
  const auto mine = fly(job, first, last, threads, o.quiet || world.rank() > 0);
  const std::vector<std::string> parts =
      world.gather_to_root(shard_json(job.inputs, world.rank() + 1, world.size(), mine));
  int status = 0;
  if (world.rank() == 0) {
    if (!deadline->finish()) throw_if_interrupted();  // the watchdog removed the staging directory
    std::vector<Shard> shards;
    for (std::size_t r = 0; r < parts.size(); ++r) shards.push_back(shard_from_text(parts[r], "MPI rank " + std::to_string(r)));
    if (!o.quiet)
      std::cerr << "quadtune validate: " << job.count << " scenarios of " << job.problem.name << " flown on "
                << world.size() << " MPI ranks\n";
    status = write_outputs(job, merge_shards(shards), *staging, o);
  }
  return world.broadcast_from_root(status);
}

int run_validate_alone(const ValidationJob& job, const ValidateOptions& o, const std::string& out, int threads) {
  if (o.has_shard) {
    // A shard is one file in a directory the shards share: that file is never overwritten
    // without --force (docs/formats.md §0.1).
    const auto [i, n] = parse_shard(o.shard);
    const auto [first, last] = shard_range(i, n, job.count);
    const std::string file = out + "/shard-" + std::to_string(i) + "-of-" + std::to_string(n) + ".json";
    check_output_place(out, "--out");
    check_output_file(file, o.force, "--out");
    const auto outcomes = fly(job, first, last, threads, o.quiet);
    write_output_file(file, shard_json(job.inputs, i, n, outcomes));
    if (!o.quiet) std::cerr << "quadtune validate: shard " << i << "/" << n << ": scenarios " << first << ".." << last - 1
                            << " flown; wrote " << file << "\n";
    return 0;
  }
  OutputDirectory staging(out, o.force, "--out");
  const auto start = std::chrono::steady_clock::now();
  const auto outcomes = fly(job, 0, job.count, threads, o.quiet);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!o.quiet)
    std::cerr << "quadtune validate: " << job.count << " scenarios of " << job.problem.name << " flown in " << wall_s
              << " s on " << threads << " thread(s)\n";
  return write_outputs(job, outcomes, staging, o);
}

int run_validate(const ValidateOptions& given) {
  ValidateOptions o = given;
  if (mpi_world().rank() > 0) o.quiet = true;  // rank 0 speaks for the job
  const ValidationJob job = load_job(o);
  const std::string out = o.out_dir.empty() ? "results/" + job.problem.name + "/validate" : o.out_dir;
  const int threads = o.threads > 0 ? o.threads : default_threads();
  if (!o.quiet)
    for (const Requirement& r : job.requirements)
      if (r.is_evidence()) {
        const int needed = scenarios_needed(r.max, r.confidence);
        std::cerr << "quadtune validate: " << r.describe() << " needs at least " << needed
                  << " scenarios, none failing; this run flies " << job.count
                  << (job.count < needed ? ": too few to pass, give --count " + std::to_string(needed) + " or more" : "")
                  << "\n";
      }
  if (mpi_world().size() > 1) {
    const int status =
        run_interruptible("validate", "nothing written", [&] { return run_validate_ranks(job, o, out, threads); });
    // An interrupted rank must not leave the others waiting in the gather: the job ends with it.
    if (g_interrupt.load() != 0 && status == interrupted_status(g_interrupt.load())) mpi_world().abort(status);
    return status;
  }
  // A signal stops the run before the commit: the staging directory goes, nothing is written.
  return run_interruptible("validate", "nothing written", [&] { return run_validate_alone(job, o, out, threads); });
}

// merge: the shards name their inputs; they are loaded again and must still have the SHA-256
// the shards recorded.
int run_merge(const std::vector<std::string>& files, const ValidateOptions& merge_options) {
  std::vector<Shard> shards;
  for (const std::string& f : files) shards.push_back(load_shard(f));
  const std::vector<ScenarioOutcome> outcomes = merge_shards(shards);
  const ValidationInputs& in = shards.front().inputs;
  ValidateOptions o;
  o.quiet = merge_options.quiet;
  o.figures = merge_options.figures;
  try {
    ValidationRequest& r = o.request;
    r.problem_file = in.at("problem").at("file").get<std::string>();
    r.gains_file = in.at("gain_set").at("file").get<std::string>();
    if (in.at("scenarios").at("kind") == "disturbance_set") r.set_file = in.at("scenarios").at("file").get<std::string>();
    if (in.at("requirements").at("kind") == "file")
      r.requirements_file = in.at("requirements").at("file").get<std::string>();
    r.count = in.at("count").get<long>();
    r.has_count = true;
  } catch (const nlohmann::json::exception&) {
    throw InputError(shards.front().file + ": /inputs: must name the problem, gain set, scenarios, count and requirements");
  }
  const ValidationJob job = load_job(o);
  if (nlohmann::json::parse(job.inputs.dump()) != nlohmann::json::parse(in.dump()))  // key order aside
    throw InputError(shards.front().file + ": /inputs: the files it names have changed since it was written (SHA-256 "
                     "or content differs): validate again");
  const std::string out =
      merge_options.out_dir.empty() ? "results/" + job.problem.name + "/validate" : merge_options.out_dir;
  return run_interruptible("merge", "nothing written", [&] {
    OutputDirectory staging(out, merge_options.force, "--out");
    return write_outputs(job, outcomes, staging, o);
  });
}

}  // namespace

void add_validate_command(CLI::App& app, Action& run) {
  auto o = std::make_shared<ValidateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "validate", "Fly a gain set through a disturbance set and judge its requirements (exit 0 pass, 1 fail, 2 bad input)");
  ValidationRequest& r = o->request;
  cmd->add_option("--problem", r.problem_file, "Problem file (problems/*.json)")->required();
  cmd->add_option("--gains", r.gains_file, "Gain set to validate (default: the problem's starting gain set)");
  cmd->add_option("--set", r.set_file, "Disturbance set (problems/disturbances/*.json); default: the problem's "
                                        "validation section");
  auto* count = cmd->add_option("--count", r.count, "Fly only the first N scenarios")->check(whole_number());
  cmd->add_option("--requirements", r.requirements_file,
                  "Requirements file (quadtune.requirements); default: the problem's validation requirements");
  cmd->add_option("--threads", o->threads, "Threads flying scenarios (default: every core; the bytes do not depend on it)")
      ->check(whole_number_in(1, 256));
  auto* shard = cmd->add_option("--shard", o->shard, "Fly slice I of N only and write shard-I-of-N.json (quadtune merge combines them)");
  cmd->add_flag("--worst-case", r.worst_case,
                "Then search the set's parameter box from the worst scenario for a worse one (NLopt)");
  cmd->add_flag("--margins", o->margins,
                "Then measure the loop-gain and command-delay margins over the first --margin-count scenarios");
  cmd->add_option("--margin-count", o->margin_options.count, "Scenarios each margin trial flies [20]")
      ->check(whole_number_in(1, 100000));
  cmd->add_option("--margin-steps", o->margin_options.steps, "Bisection halvings of each loop-gain interval [6]")
      ->check(whole_number_in(1, MarginOptions::kMaxSteps));
  cmd->add_option("--margin-max-delay", o->margin_options.max_delay_ticks, "Longest extra delay searched, ticks [32]")
      ->check(whole_number_in(0, MarginOptions::kMaxDelayTicks));
  cmd->add_option("--worst-case-evaluations", r.worst.max_evaluations, "Flights the worst-case search may use [200]")
      ->check(whole_number_in(2, 100000));
  cmd->add_option("--worst-case-algorithm", r.worst.algorithm,
                  "NLopt derivative-free algorithm of the search (LN_* or GN_*) [LN_SBPLX]");
  cmd->add_option("--worst-case-step", r.worst.initial_step,
                  "First step of the search, as a fraction of each parameter's box, [1e-6, 0.5] [0.02]")
      ->check(decimal_number());
  cmd->add_option("--out", o->out_dir, "Output directory (default results/<problem>/validate)")->check(non_empty_path());
  cmd->add_flag("--force", o->force, "Replace an existing, non-empty output directory (or shard file)");
  cmd->add_flag("!--no-figures", o->figures, "Do not draw figures or report.html");
  cmd->add_flag("--quiet", o->quiet, "Print nothing but errors");
  cmd->callback([&run, o, count, shard] {
    o->request.has_count = count->count() > 0;
    o->has_shard = shard->count() > 0;
    run = [o] { return run_validate(*o); };
  });

  auto files = std::make_shared<std::vector<std::string>>();
  auto merge = std::make_shared<ValidateOptions>();
  CLI::App* m = app.add_subcommand("merge", "Combine the shards of quadtune validate --shard into the outputs of one run");
  m->add_option("shards", *files, "shard-I-of-N.json files, all N of them")->required();
  m->add_option("--out", merge->out_dir, "Output directory (default results/<problem>/validate)")->check(non_empty_path());
  m->add_flag("--force", merge->force, "Replace an existing, non-empty output directory");
  m->add_flag("!--no-figures", merge->figures, "Do not draw figures or report.html");
  m->add_flag("--quiet", merge->quiet, "Print nothing but errors");
  m->callback([&run, files, merge] {
    run = [files, merge] { return run_merge(*files, *merge); };
  });
}

}  // namespace quadtune::cli
