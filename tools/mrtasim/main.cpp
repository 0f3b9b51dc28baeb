// mrtasim: the command-line front end over the core library.
#include <fmt/format.h>

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <array>
#include <atomic>

#include <boost/program_options.hpp>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <new>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli.hpp"
#include "isolation.hpp"
#include "output.hpp"
#include "plugin.hpp"
#include "progress.hpp"
#include "scenario.hpp"
#include "simulation.hpp"
#include "trace.hpp"
#include <mrta/version.hpp>

#include "tool_paths.hpp"

namespace po = boost::program_options;
namespace fs = std::filesystem;

using mrtasim::add_jobs_option;
using mrtasim::add_replications_option;
using mrtasim::add_scenario_options;
using mrtasim::jobs_option;
using mrtasim::kExitBadInput;
using mrtasim::kExitOk;
using mrtasim::kExitRunFailed;
using mrtasim::load;
using mrtasim::parse;
using mrtasim::replications_option;
using mrtasim::ScenarioArgs;

namespace {

constexpr const char* kUsage = R"(usage: mrtasim <command> [options]

Discrete-event simulator for multi-robot processing task allocation.

commands:
  run SCENARIO      run the scenario's allocators side by side on one trace
                    (per replication, with --replications N)
  sweep SCENARIO    a resumable parameter campaign: --vary KEY=VALUES ... (threads,
                    --shard K/N slices, or the ranks of mpirun)
  check SCENARIO    validate a scenario and its plugins without running it
  trace SCENARIO    write the scenario's environment trace (CSV)
  plugins           list the allocator plugins found, with their parameters
  report DIR        figures (PNG, SVG) and index.html from a run or sweep directory

Run 'mrtasim <command> --help' for the options of a command.
global options:
  -h [ --help ]     this text
  --version         print the version
)";

// Runs every (replication, allocator) simulation on `jobs` threads. Results
// land in pre-sized slots, so they depend neither on the number of threads
// nor on the order in which runs finish.
struct RunSlots {
  std::vector<std::optional<mrta::AllocatorResult>> results;  // [r * allocators + a]
  std::vector<std::string> errors;                            // "" when the run finished
};

// Creates a directory and its missing parents; unless keep() is called,
// removes again those it made that are still empty, so that a run that
// fails with an exception (out of memory, a full disk) leaves no empty
// result directory behind.
class NewDirectory {
 public:
  explicit NewDirectory(const fs::path& dir) {
    for (fs::path p = dir; !p.empty() && !fs::exists(p); p = p.parent_path()) {
      made_.push_back(p);
      if (p == p.parent_path()) {
        break;
      }
    }
    fs::create_directories(dir);
  }
  NewDirectory(const NewDirectory&) = delete;
  NewDirectory& operator=(const NewDirectory&) = delete;
  ~NewDirectory() {
    if (kept_) {
      return;
    }
    for (const fs::path& p : made_) {
      std::error_code ignored;
      fs::remove(p, ignored);  // only if empty
    }
  }
  void keep() { kept_ = true; }

 private:
  std::vector<fs::path> made_;  // innermost first
  bool kept_ = false;
};

RunSlots run_all(const mrta::Scenario& scenario,
                 const std::vector<mrta::PreparedAllocator>& allocators,
                 const std::vector<std::uint64_t>& seeds,
                 const std::optional<mrta::Trace>& file_trace, const mrta::RunOptions& run_options,
                 mrta::Isolation isolation, std::size_t jobs, mrtasim::Progress& progress) {
  const std::size_t n_allocators = allocators.size();
  const std::size_t n_replications = seeds.size();
  const std::size_t total = n_allocators * n_replications;
  RunSlots slots;
  slots.results.resize(total);
  slots.errors.resize(total);
  // Only replication 0 saves plugin state (every replication would write the
  // same file).
  std::vector<mrta::PreparedAllocator> no_save = allocators;
  for (mrta::PreparedAllocator& allocator : no_save) {
    allocator.spec.save_state.reset();
  }
  // A generated trace per replication, made by the first run that needs it
  // and dropped when the replication's last run is done.
  std::vector<std::optional<mrta::Trace>> traces(n_replications);
  std::vector<std::once_flag> made(n_replications);
  std::vector<std::atomic<std::size_t>> remaining(n_replications);
  for (auto& count : remaining) {
    count.store(n_allocators);
  }
  std::atomic<std::size_t> next{0};
  std::mutex failure_mutex;
  std::exception_ptr failure;

  const auto worker = [&] {
    // Each thread's simulations run in its child process, which draws the
    // generated traces itself (everything else it needs exists by now).
    std::optional<mrta::ContainedRunner> runner;
    if (isolation == mrta::Isolation::ChildProcess) {
      runner.emplace();
    }
    for (;;) {
      const std::size_t job = next.fetch_add(1);
      if (job >= total) {
        return;
      }
      const std::size_t r = job / n_allocators;
      const std::size_t a = job % n_allocators;
      try {
        const mrta::Trace* trace = nullptr;
        if (file_trace) {
          trace = &*file_trace;
        } else if (!runner) {
          std::call_once(made[r], [&] { traces[r] = mrta::generate_trace(scenario, seeds[r]); });
          trace = &*traces[r];
        }
        const mrta::PreparedAllocator& allocator = r == 0 ? allocators[a] : no_save[a];
        try {
          slots.results[job] =
              runner ? runner->simulate(scenario, trace, seeds[r], allocator, seeds[r], run_options)
                     : mrta::simulate(scenario, *trace, allocator, seeds[r], run_options);
        } catch (const mrta::SimulationError& error) {
          slots.errors[job] = error.what();
        }
        if (remaining[r].fetch_sub(1) == 1) {
          traces[r].reset();
        }
        progress.done(fmt::format("{} replication {}", allocators[a].spec.name, r));
      } catch (...) {
        // Anything but a failed run (out of memory, ...) ends the whole run.
        const std::lock_guard lock(failure_mutex);
        if (!failure) {
          failure = std::current_exception();
        }
        next.store(total);
        return;
      }
    }
  };
  std::vector<std::thread> threads;
  const std::size_t n_threads =
      isolation == mrta::Isolation::ChildProcess && mrta::kContainedRunsNeedOneThread
          ? 1
          : std::min(jobs, total);
  for (std::size_t i = 1; i < n_threads; ++i) {
    threads.emplace_back(worker);
  }
  worker();
  for (std::thread& thread : threads) {
    thread.join();
  }
  progress.finish();
  if (failure) {
    std::rethrow_exception(failure);
  }
  return slots;
}

// The scenario's allocators, loaded and checked as `run` needs them: the
// parameters, the `load` / `save` keys for `replications`, and one instance
// of each created and destroyed, so whatever a plugin refuses is bad input
// found before anything runs (the same checks for check and run).
std::vector<mrta::PreparedAllocator> prepare_allocators(const mrta::Scenario& scenario,
                                                        std::int64_t replications,
                                                        bool in_process = false) {
  std::vector<mrta::PreparedAllocator> allocators;
  for (const mrta::AllocatorSpec& spec : scenario.allocators) {
    allocators.push_back(mrta::prepare_allocator(spec));
  }
  for (const mrta::PreparedAllocator& allocator : allocators) {
    mrta::check_allocator_state(allocator, replications);
  }
  for (const mrta::PreparedAllocator& allocator : allocators) {
    mrta::probe_allocator(scenario, allocator, nullptr, in_process);
  }
  return allocators;
}

int command_run(const std::vector<std::string>& argv) {
  ScenarioArgs args;
  std::string out;
  bool no_timing = false;
  bool check_invariants = false;
  bool in_process = false;
  bool quiet = false;
  po::options_description options("run options");
  options.add_options()("scenario", po::value(&args.file)->required(), "scenario file (TOML)")(
      "out,o", po::value(&out), "result directory (default: results/<scenario name>)")(
      "no-timing", po::bool_switch(&no_timing),
      "do not measure wall-clock decision times (decision_time_us is null); every output is "
      "then byte-identical for the same scenario and seed")(
      "check-invariants", po::bool_switch(&check_invariants),
      "check the model's invariants after every cycle (always on in debug builds)")(
      "in-process", po::bool_switch(&in_process), mrtasim::kInProcessHelp)(
      "quiet,q", po::bool_switch(&quiet), "print nothing but errors (and no progress)");
  add_replications_option(options);
  add_jobs_option(options,
                  "simulations run in parallel (default: the number of hardware threads); the "
                  "results do not depend on it");
  mrtasim::add_memory_option(options);
  add_scenario_options(options, args);
  po::positional_options_description positional;
  positional.add("scenario", 1);
  po::variables_map vm;
  if (!parse(argv,
             "usage: mrtasim run SCENARIO [--set K=V]... [--seed N] [--allocators a,b] "
             "[--replications N] [--jobs J] [--max-memory SIZE] [--out DIR]",
             options, positional, vm)) {
    return kExitOk;
  }
  const std::size_t jobs = jobs_option(vm);
  const mrta::Scenario scenario = load(args);
  const std::int64_t n_replications = replications_option(vm).value_or(scenario.replications);
  // Every plugin is loaded, checked and created once before anything runs
  // or is written.
  const std::vector<mrta::PreparedAllocator> allocators =
      prepare_allocators(scenario, n_replications, in_process);
  mrtasim::check_unlisted(scenario);
  // Before anything is sized by the scenario (the trace, the seeds, the
  // result slots): a run that would exhaust the memory is bad input.
  mrtasim::check_memory(scenario, mrtasim::run_plan(scenario, n_replications, jobs),
                        mrtasim::memory_limit(vm),
                        vm.count("replications") != 0 ? "--replications" : "");
  // A trace file is read (and checked) once, before anything is written.
  std::optional<mrta::Trace> file_trace;
  if (scenario.trace_file) {
    file_trace = mrta::read_trace(*scenario.trace_file, scenario);
    if (n_replications > 1 && !quiet) {
      std::cerr << fmt::format(
          "warning: the trace is read from {}: the {} replications differ only in the "
          "allocators' random streams\n",
          scenario.trace_file->string(), n_replications);
    }
  }
  std::vector<std::uint64_t> seeds;
  for (std::int64_t r = 0; r < n_replications; ++r) {
    seeds.push_back(mrta::replication_seed(scenario.seed, static_cast<std::size_t>(r)));
  }
  // The result directory is made before the long work, so a bad --out is
  // reported at once.
  const fs::path dir = out.empty() ? fs::path("results") / scenario.name : fs::path(out);
  NewDirectory made(dir);

  mrta::RunOptions run_options;
  run_options.timing = !no_timing;
  run_options.check_invariants = run_options.check_invariants || check_invariants;
  // RunOptions.event_log stays null: runs share nothing mutable.
  mrtasim::Progress progress(seeds.size() * allocators.size(), !quiet,
                             {static_cast<double>(scenario.cycles), "cycles"});
  RunSlots slots = run_all(scenario, allocators, seeds, file_trace, run_options,
                           in_process ? mrta::Isolation::InProcess : mrta::Isolation::ChildProcess,
                           jobs, progress);

  const bool replicated = seeds.size() > 1;
  mrta::Replications replications;
  replications.scenario = &scenario;
  replications.seeds = seeds;
  for (const auto& allocator : allocators) {
    replications.allocators.push_back(allocator.spec.name);
  }
  mrta::RunReport report;
  report.scenario = &scenario;
  report.seed = scenario.seed;
  std::size_t failed_runs = 0;
  for (std::size_t r = 0; r < seeds.size(); ++r) {
    auto& row = replications.results.emplace_back();
    for (std::size_t a = 0; a < allocators.size(); ++a) {
      const std::size_t job = r * allocators.size() + a;
      const std::string& name = allocators[a].spec.name;
      const std::string& error = slots.errors[job];
      if (!error.empty()) {
        ++failed_runs;
        const std::string message =
            replicated ? fmt::format("replication {} (seed {}): {}", r, seeds[r], error) : error;
        std::cerr << "mrtasim: " << message << "\n";
        report.errors.emplace(name, message);  // the first failure of each allocator
      } else if (r == 0) {
        report.results.push_back(*slots.results[job]);
      }
      row.push_back(std::move(slots.results[job]));
    }
  }
  std::vector<std::pair<fs::path, std::string>> files = {
      {dir / "summary.json", mrta::summary_json(report, &replications)},
      {dir / "cycles.csv", mrta::cycles_csv(report)},
      {dir / "runs.csv", mrta::runs_csv(replications)},
      {dir / "aggregate.csv", mrta::aggregate_csv(replications)},
      {dir / "paired.csv", mrta::paired_csv(replications)},
  };
  // The scenario as given (before --set), so a result directory says what
  // produced it; overrides are listed in a leading comment.
  if (!scenario.file.empty()) {
    files.emplace_back(dir / "scenario.toml", mrtasim::scenario_copy(args, "run"));
  }
  if (replicated) {
    files.emplace_back(dir / "cycles_all.csv", mrta::cycles_all_csv(replications));
  } else {
    // A stale one from an earlier replicated run into the same directory
    // would not belong to these results.
    std::error_code ignored;
    fs::remove(dir / "cycles_all.csv", ignored);
  }
  for (const auto& [path, content] : files) {
    mrta::write_atomically(path, content);
  }
  made.keep();
  if (!quiet) {
    std::cout << (replicated ? mrta::replications_table(replications)
                             : mrta::results_table(report));
    // What the runs noticed beyond the results (refused requests by status
    // and where the first was, offers nobody could answer), over the whole
    // run and every replication.
    for (std::size_t a = 0; a < allocators.size(); ++a) {
      mrta::Diagnostics diagnostics;
      std::size_t runs = 0;
      for (std::size_t r = 0; r < replications.results.size(); ++r) {
        if (const auto& result = replications.results[r][a]) {
          diagnostics.merge(result->diagnostics, r);
          ++runs;
        }
      }
      for (const std::string& line : diagnostics.warnings(allocators[a].spec.name, runs)) {
        std::cout << "warning: " << line << "\n";
      }
    }
    std::string names;
    for (std::size_t i = 0; i < files.size(); ++i) {
      names += fmt::format("{}{}",
                           i == 0                  ? ""
                           : i + 1 == files.size() ? " and "
                                                   : ", ",
                           files[i].first.filename().string());
    }
    std::cout << fmt::format("wrote {} into {}\n", names, dir.string());
  }
  return failed_runs == 0 ? kExitOk : kExitRunFailed;
}

// Where two runs of one allocator on one trace first differ, or "" when
// they do not: the event log (every task event, in order), then the
// per-cycle records, then the summary.
std::string first_difference(const mrta::AllocatorResult& a, const std::vector<std::string>& a_log,
                             const mrta::AllocatorResult& b,
                             const std::vector<std::string>& b_log) {
  for (std::size_t i = 0; i < std::max(a_log.size(), b_log.size()); ++i) {
    if (i >= a_log.size() || i >= b_log.size() || a_log[i] != b_log[i]) {
      return fmt::format("event {}: '{}' against '{}'", i, i < a_log.size() ? a_log[i] : "(none)",
                         i < b_log.size() ? b_log[i] : "(none)");
    }
  }
  for (std::size_t c = 0; c < std::min(a.cycles.size(), b.cycles.size()); ++c) {
    if (!(a.cycles[c] == b.cycles[c])) {
      return fmt::format("the records of cycle {}", a.cycles[c].cycle);
    }
  }
  if (a.cycles.size() != b.cycles.size() ||
      mrta::metric_values(a.summary) != mrta::metric_values(b.summary)) {
    return "the summary";
  }
  return {};
}

// `check --determinism`: each allocator on a short copy of the scenario,
// run three ways in this process — once, again after it, and twice at once
// on two threads. A plugin that keeps mutable global state (which the ABI
// forbids, mrta/policy.h) gives a run that differs from the first.
int check_determinism(const mrta::Scenario& scenario,
                      const std::vector<mrta::PreparedAllocator>& allocators,
                      std::int64_t max_cycles) {
  mrta::Scenario shortened = scenario;
  if (!scenario.trace_file && scenario.cycles > max_cycles) {
    shortened.cycles = max_cycles;
    shortened.warmup = std::min(scenario.warmup, max_cycles / 2);
  }
  const mrta::Trace trace = mrta::scenario_trace(shortened, shortened.seed);
  // A check writes nothing: not the allocators' `save` files either (and
  // two runs at once would race on them).
  std::vector<mrta::PreparedAllocator> unsaved = allocators;
  for (mrta::PreparedAllocator& allocator : unsaved) {
    allocator.spec.save_state.reset();
  }
  mrta::RunOptions options;
  options.timing = false;
  options.check_invariants = true;
  struct Run {
    std::optional<mrta::AllocatorResult> result;
    std::vector<std::string> log;
    std::string error;
  };
  const auto simulate = [&](const mrta::PreparedAllocator& allocator, Run& run) {
    mrta::RunOptions logged = options;
    logged.event_log = &run.log;
    try {
      run.result = mrta::simulate(shortened, trace, allocator, shortened.seed, logged);
    } catch (const mrta::SimulationError& error) {
      run.error = error.what();
    }
  };
  int status = kExitOk;
  for (const mrta::PreparedAllocator& allocator : unsaved) {
    const std::string& name = allocator.spec.name;
    Run first;
    Run again;
    std::array<Run, 2> parallel;
    simulate(allocator, first);
    simulate(allocator, again);
    {
      std::thread other([&] { simulate(allocator, parallel[1]); });
      simulate(allocator, parallel[0]);
      other.join();
    }
    std::string verdict;
    const std::array<std::pair<const char*, const Run*>, 3> others = {
        {{"a second run in the same process", &again},
         {"a run on one of two threads at once", &parallel[0]},
         {"a run on the other of two threads at once", &parallel[1]}}};
    if (!first.error.empty()) {
      verdict = fmt::format("the run failed: {}", first.error);
    }
    for (const auto& [what, run] : others) {
      if (!verdict.empty()) {
        break;
      }
      if (!run->error.empty()) {
        verdict = fmt::format("{} failed where the first did not: {}", what, run->error);
      } else if (const std::string where =
                     first_difference(*first.result, first.log, *run->result, run->log);
                 !where.empty()) {
        verdict = fmt::format("{} differs from the first at {}", what, where);
      }
    }
    if (verdict.empty()) {
      std::cout << fmt::format(
          "determinism: {} ok (4 runs of {} cycles: again in this process, and on 2 threads at "
          "once)\n",
          name, shortened.cycles);
    } else {
      std::cout << fmt::format(
          "determinism: {} FAILED: {} (does the plugin keep mutable global or static state? "
          "see docs/plugin-guide.md)\n",
          name, verdict);
      status = kExitRunFailed;
    }
  }
  return status;
}

int command_check(const std::vector<std::string>& argv) {
  ScenarioArgs args;
  bool determinism = false;
  std::int64_t determinism_cycles = 200;
  po::options_description options("check options");
  options.add_options()("scenario", po::value(&args.file)->required(), "scenario file (TOML)")(
      "determinism", po::bool_switch(&determinism),
      "also run each allocator four times in this process (twice in a row, then twice at once "
      "on two threads) on a short copy of the scenario and compare the runs event by event; a "
      "difference (exit 1) means the plugin keeps mutable global state")(
      "determinism-cycles", po::value(&determinism_cycles)->default_value(200),
      "cycles of the short copy used by --determinism");
  mrtasim::add_memory_option(options);
  add_scenario_options(options, args);
  po::positional_options_description positional;
  positional.add("scenario", 1);
  po::variables_map vm;
  if (!parse(argv,
             "usage: mrtasim check SCENARIO [--set K=V]... [--allocators a,b] [--max-memory SIZE]\n"
             "                     [--determinism]",
             options, positional, vm)) {
    return kExitOk;
  }
  if (determinism_cycles < 1) {
    throw mrta::ScenarioError(
        fmt::format("--determinism-cycles: {} is out of range (must be >= 1)", determinism_cycles));
  }
  const mrta::Scenario scenario = load(args);
  const std::vector<mrta::PreparedAllocator> allocators =
      prepare_allocators(scenario, scenario.replications);
  mrtasim::check_unlisted(scenario);
  // As `run` would, with the scenario's replications and the default --jobs.
  mrtasim::check_memory(scenario,
                        mrtasim::run_plan(scenario, scenario.replications, jobs_option(vm)),
                        mrtasim::memory_limit(vm));
  if (scenario.trace_file) {
    mrta::read_trace(*scenario.trace_file, scenario);
  }
  std::cout << fmt::format("{}: ok ({} robots, {} areas, {} cycles, allocators: ", args.file,
                           scenario.robots.size(), scenario.n_areas, scenario.cycles);
  for (std::size_t i = 0; i < scenario.allocators.size(); ++i) {
    std::cout << (i == 0 ? "" : ", ") << scenario.allocators[i].name;
  }
  std::cout << ")\n";
  return determinism ? check_determinism(scenario, allocators, determinism_cycles) : kExitOk;
}

int command_trace(const std::vector<std::string>& argv) {
  ScenarioArgs args;
  std::string out;
  po::options_description options("trace options");
  options.add_options()("scenario", po::value(&args.file)->required(), "scenario file (TOML)")(
      "out,o", po::value(&out), "trace file to write (default: standard output)");
  mrtasim::add_memory_option(options);
  add_scenario_options(options, args);
  po::positional_options_description positional;
  positional.add("scenario", 1);
  po::variables_map vm;
  if (!parse(argv,
             "usage: mrtasim trace SCENARIO [--set K=V]... [--seed N] [--max-memory SIZE] "
             "[--out FILE]",
             options, positional, vm)) {
    return kExitOk;
  }
  const mrta::Scenario scenario = load(args);
  // The trace needs no allocator, but a scenario with a bad allocator table
  // is bad input for every command.
  mrta::PluginCache plugins;
  for (const mrta::AllocatorSpec& spec : scenario.allocators) {
    mrta::prepare_allocator(spec, &plugins);
  }
  mrtasim::check_unlisted(scenario, &plugins);
  mrta::MemoryPlan plan = mrtasim::run_plan(scenario, 1, 1);
  plan.command = mrta::MemoryPlan::Command::Trace;
  mrtasim::check_memory(scenario, plan, mrtasim::memory_limit(vm));
  const mrta::Trace trace = mrta::scenario_trace(scenario, scenario.seed);
  std::ostringstream text;
  mrta::write_trace(trace, text);
  if (out.empty()) {
    std::cout << text.str();
  } else {
    mrta::write_atomically(out, text.str());
  }
  return kExitOk;
}

const char* type_name(int type) {
  switch (type) {
    case MRTA_PARAM_BOOL: return "bool";
    case MRTA_PARAM_INT: return "int";
    case MRTA_PARAM_DOUBLE: return "number";
    default: return "string";
  }
}

// The figure script: $MRTASIM_PLOT_SCRIPT, the installed copy beside the
// binary (../share/mrtasim/plot), else the source tree it was built from.
fs::path plot_script() {
  if (const char* script = std::getenv("MRTASIM_PLOT_SCRIPT")) {
    return script;
  }
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  if (!error) {
    const fs::path installed = self.parent_path() / mrtasim::kPlotScriptFromBinary;
    if (fs::exists(installed)) {
      return installed.lexically_normal();
    }
  }
  return mrtasim::kPlotScriptInSource;
}

int command_report(const std::vector<std::string>& argv) {
  std::string dir;
  std::string compare;
  std::string out;
  std::string x_key;
  po::options_description options("report options");
  options.add_options()("dir", po::value(&dir)->required(),
                        "result directory of `mrtasim run` or `mrtasim sweep`")(
      "x", po::value(&x_key),
      "for a sweep: the varied key on the x axis (default: the first with two values or more)")(
      "compare", po::value(&compare),
      "a second result directory (e.g. range next to baseline): adds the comparison of "
      "transfers by range")("out,o", po::value(&out),
                            "where to write the figures and index.html (default: DIR)");
  po::positional_options_description positional;
  positional.add("dir", 1);
  po::variables_map vm;
  if (!parse(argv,
             "usage: mrtasim report DIR [--compare OTHER_DIR] [--x KEY] [--out OUT_DIR]\n\n"
             "Runs tools/plot/report.py with $MRTASIM_PYTHON (default /usr/bin/python3, which "
             "needs python3-matplotlib).",
             options, positional, vm)) {
    return kExitOk;
  }
  const fs::path script = plot_script();
  if (!fs::exists(script)) {
    throw std::runtime_error(
        fmt::format("{}: the figure script is missing (set MRTASIM_PLOT_SCRIPT)", script.string()));
  }
  const char* python_env = std::getenv("MRTASIM_PYTHON");
  const std::string python = python_env != nullptr ? python_env : "/usr/bin/python3";
  std::vector<std::string> command = {python, script.string(), dir};
  if (!compare.empty()) {
    command.insert(command.end(), {"--compare", compare});
  }
  if (!x_key.empty()) {
    command.insert(command.end(), {"--x", x_key});
  }
  if (!out.empty()) {
    command.insert(command.end(), {"--out", out});
  }
  std::vector<char*> raw;
  raw.reserve(command.size() + 1);
  for (std::string& word : command) {
    raw.push_back(word.data());
  }
  raw.push_back(nullptr);
  pid_t child = 0;
  if (posix_spawn(&child, python.c_str(), nullptr, nullptr, raw.data(), environ) != 0) {
    throw std::runtime_error(fmt::format("{}: cannot start Python (set MRTASIM_PYTHON)", python));
  }
  int status = 0;
  if (waitpid(child, &status, 0) < 0 || !WIFEXITED(status)) {
    throw std::runtime_error("the figure script did not finish");
  }
  // The script's own messages name the file and key; keep its exit status
  // (1 bad input, 2 bad usage) as ours for bad input.
  return WEXITSTATUS(status) == 0 ? kExitOk : kExitBadInput;
}

int command_plugins(const std::vector<std::string>& argv) {
  po::options_description options("plugins options");
  po::positional_options_description positional;
  po::variables_map vm;
  if (!parse(argv,
             "usage: mrtasim plugins\n\nSearch path: next to the mrtasim binary, "
             "<binary>/../lib/mrtasim/plugins, then MRTASIM_PLUGIN_PATH (colon-separated).",
             options, positional, vm)) {
    return kExitOk;
  }
  const auto found = mrta::discover_plugins();
  if (found.empty()) {
    std::cout << "no plugins found on the search path:\n";
    for (const auto& dir : mrta::plugin_search_path()) {
      std::cout << "  " << dir.string() << "\n";
    }
    return kExitOk;
  }
  for (const auto& path : found) {
    try {
      const auto library = mrta::PluginLibrary::load(path);
      const mrta_policy& t = library->table();
      std::cout << fmt::format("{} {} (ABI {}) — {}\n  file: {}\n", t.name,
                               t.version != nullptr ? t.version : "", t.abi_version,
                               t.description != nullptr ? t.description : "", path.string());
      std::cout << fmt::format(
          "  capabilities: robot turn{}{}{}{}\n", t.answer ? ", answer offers" : "",
          t.coordinator_turn ? ", coordinator" : "",
          t.on_event != nullptr || t.on_event_checked != nullptr ? ", events" : "",
          t.save_state ? ", save/load state" : "");
      for (std::size_t i = 0; i < t.n_params; ++i) {
        const mrta_param_spec& p = t.params[i];
        const std::string limits = mrta::limits_text(p.type, library->limits(i));
        std::cout << fmt::format("  {} ({}, default {}{}): {}\n", p.name, type_name(p.type),
                                 p.default_value != nullptr ? p.default_value : "-",
                                 limits.empty() ? "" : ", " + limits,
                                 p.description != nullptr ? p.description : "");
      }
    } catch (const mrta::PluginError& error) {
      std::cout << fmt::format("unusable: {}\n", error.what());
    }
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::cout << kUsage;
    return args.empty() ? kExitBadInput : kExitOk;
  }
  if (args[0] == "--version") {
    std::cout << "mrtasim " << mrta::kVersion << " (policy ABI " << MRTA_ABI_VERSION << ")\n";
    return kExitOk;
  }
  const std::string command = args[0];
  args.erase(args.begin());
  try {
    if (command == "run") {
      return command_run(args);
    }
    if (command == "sweep") {
      return mrtasim::command_sweep(args);
    }
    if (command == "check") {
      return command_check(args);
    }
    if (command == "trace") {
      return command_trace(args);
    }
    if (command == "report") {
      return command_report(args);
    }
    if (command == "plugins") {
      return command_plugins(args);
    }
    std::cerr << fmt::format("mrtasim: unknown command '{}'\n\n{}", command, kUsage);
    return kExitBadInput;
  } catch (...) {
    return mrtasim::report_failure(command, std::current_exception());
  }
}
