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

#include <mrta/policy.h>
#include <mrta/mrtasim.hpp>

#include "cli.hpp"
#include "progress.hpp"
#include "tool_paths.hpp"

namespace po = boost::program_options;
namespace fs = std::filesystem;

using mrtasim::add_jobs_option;
using mrtasim::add_replications_option;
using mrtasim::add_scenario_options;
using mrtasim::bad_input;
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
  claims FILE       judge the claims of a claims file (holds, fails, undecided), running
                    what they need; --vary KEY=VALUES ... for a sensitivity analysis
  check SCENARIO    validate a scenario and its plugins without running it
  trace SCENARIO    write the scenario's environment trace (CSV)
  plugins           list the allocator plugins found, with their parameters
  report DIR        figures (PNG, SVG) and index.html from a run, sweep or claims directory

Run 'mrtasim <command> --help' for the options of a command.
global options:
  -h [ --help ]     this text
  --version         print the version
)";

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
  // The options first, then the scenario (as the messages' order was).
  const std::size_t jobs = jobs_option(vm);
  const mrta::PluginRegistry plugins;
  const mrta::Scenario scenario = load(args, plugins);
  mrta::ExperimentOptions experiment_options;
  experiment_options.replications = replications_option(vm);
  experiment_options.replications_source = vm.count("replications") != 0 ? "--replications" : "";
  experiment_options.jobs = jobs;
  experiment_options.contain_failures = !in_process;
  experiment_options.max_memory = mrtasim::memory_limit(vm);
  // Every plugin is loaded, checked and created once, the memory estimated
  // and the trace file read, before anything runs or is written.
  const mrta::Experiment experiment(scenario, plugins, experiment_options);
  if (experiment.reads_trace_file() && experiment.replications() > 1 && !quiet) {
    std::cerr << fmt::format(
        "warning: the trace is read from {}: the {} replications differ only in the "
        "allocators' random streams\n",
        scenario.trace_file->string(), experiment.replications());
  }
  // The result directory is made before the long work, so a bad --out is
  // reported at once.
  const fs::path dir = out.empty() ? fs::path("results") / scenario.name : fs::path(out);
  NewDirectory made(dir);

  mrta::RunSettings settings;
  settings.timing = !no_timing;
  settings.check_invariants = check_invariants;
  const std::vector<std::string> names = experiment.allocators();
  mrtasim::Progress progress(experiment.replications() * names.size(), !quiet,
                             {static_cast<double>(scenario.cycles), "cycles"});
  settings.progress = [&progress](const mrta::ProgressUpdate& update) {
    progress.done(update.what);
  };
  const mrta::ExperimentResult result = experiment.run(settings);
  progress.finish();
  for (const mrta::RunFailure& failure : result.failures) {
    std::cerr << "mrtasim: " << result.describe(failure) << "\n";
  }
  std::vector<mrta::OutputFile> files = mrta::result_files(scenario, result);
  // The scenario as given (before --set), so a result directory says what
  // produced it; overrides are listed in a leading comment.
  if (!scenario.file.empty()) {
    files.insert(files.begin() + 5, {"scenario.toml", mrtasim::scenario_copy(args, "run")});
  }
  if (result.replications() == 1) {
    // A stale one from an earlier replicated run into the same directory
    // would not belong to these results.
    std::error_code ignored;
    fs::remove(dir / "cycles_all.csv", ignored);
  }
  mrta::write_files(dir, files);
  made.keep();
  if (!quiet) {
    std::cout << mrta::results_table(scenario, result);
    // What the runs noticed beyond the results (refused requests by status
    // and where the first was, offers nobody could answer), over the whole
    // run and every replication.
    for (std::size_t a = 0; a < names.size(); ++a) {
      mrta::Diagnostics diagnostics;
      std::size_t runs = 0;
      for (std::size_t r = 0; r < result.runs.size(); ++r) {
        if (const auto& run = result.runs[r][a]) {
          diagnostics.merge(run->diagnostics, r);
          ++runs;
        }
      }
      for (const std::string& line : diagnostics.warnings(names[a], runs)) {
        std::cout << "warning: " << line << "\n";
      }
    }
    std::string listed;
    for (std::size_t i = 0; i < files.size(); ++i) {
      listed += fmt::format("{}{}",
                            i == 0                  ? ""
                            : i + 1 == files.size() ? " and "
                                                    : ", ",
                            files[i].name);
    }
    std::cout << fmt::format("wrote {} into {}\n", listed, dir.string());
  }
  return result.failures.empty() ? kExitOk : kExitRunFailed;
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
    bad_input(
        fmt::format("--determinism-cycles: {} is out of range (must be >= 1)", determinism_cycles));
  }
  const mrta::PluginRegistry plugins;
  const mrta::Scenario scenario = load(args, plugins);
  // The checks of `run`, with the scenario's replications and the default
  // --jobs (the probe in a child process).
  mrta::ExperimentOptions experiment_options;
  experiment_options.jobs = jobs_option(vm);
  experiment_options.max_memory = mrtasim::memory_limit(vm);
  const mrta::Experiment experiment(scenario, plugins, experiment_options);
  std::cout << fmt::format("{}: ok ({} robots, {} areas, {} cycles, allocators: ", args.file,
                           scenario.robots.size(), scenario.n_areas, scenario.cycles);
  for (std::size_t i = 0; i < scenario.allocators.size(); ++i) {
    std::cout << (i == 0 ? "" : ", ") << scenario.allocators[i].name;
  }
  std::cout << ")\n";
  if (!determinism) {
    return kExitOk;
  }
  int status = kExitOk;
  for (const mrta::DeterminismVerdict& verdict : experiment.check_determinism(determinism_cycles)) {
    if (verdict.ok) {
      std::cout << fmt::format(
          "determinism: {} ok (4 runs of {} cycles: again in this process, and on 2 threads at "
          "once)\n",
          verdict.allocator,
          scenario.trace_file ? scenario.cycles : std::min(scenario.cycles, determinism_cycles));
    } else {
      std::cout << fmt::format(
          "determinism: {} FAILED: {} (does the plugin keep mutable global or static state? "
          "see docs/plugin-guide.md)\n",
          verdict.allocator, verdict.detail);
      status = kExitRunFailed;
    }
  }
  return status;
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
  const mrta::PluginRegistry plugins;
  const mrta::Scenario scenario = load(args, plugins);
  // The trace needs no allocator, but a scenario with a bad allocator table
  // is bad input for every command.
  mrta::check_allocator_tables(scenario, plugins);
  const std::string text = mrta::environment_trace_csv(scenario, mrtasim::memory_limit(vm));
  if (out.empty()) {
    std::cout << text;
  } else {
    mrta::write_file_atomically(out, text);
  }
  return kExitOk;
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
             "usage: mrtasim plugins\n\nSearch path: the plugin folder of the installation "
             "(<libdir>/mrtasim/plugins, beside libmrtasim), then MRTASIM_PLUGIN_PATH "
             "(colon-separated).",
             options, positional, vm)) {
    return kExitOk;
  }
  const mrta::PluginRegistry plugins;
  const std::vector<mrta::PluginDescription> found = plugins.list();
  if (found.empty()) {
    std::cout << "no plugins found on the search path:\n";
    for (const auto& dir : plugins.search_path()) {
      std::cout << "  " << dir.string() << "\n";
    }
    return kExitOk;
  }
  for (const mrta::PluginDescription& plugin : found) {
    if (!plugin.usable()) {
      std::cout << fmt::format("unusable: {}\n", plugin.error);
      continue;
    }
    std::cout << fmt::format("{} {} (ABI {}) — {}\n  file: {}\n", plugin.name, plugin.version,
                             plugin.abi_version, plugin.description, plugin.file.string());
    std::cout << fmt::format(
        "  capabilities: robot turn{}{}{}{}\n", plugin.answers_offers ? ", answer offers" : "",
        plugin.coordinator ? ", coordinator" : "", plugin.events ? ", events" : "",
        plugin.state ? ", save/load state" : "");
    for (const mrta::ParameterInfo& p : plugin.parameters) {
      std::cout << fmt::format("  {} ({}, default {}{}): {}\n", p.name, p.type,
                               p.has_default ? p.default_value : "-",
                               p.limits.empty() ? "" : ", " + p.limits, p.description);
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
    std::cout << "mrtasim " << mrta::library_version() << " (policy ABI " << MRTA_ABI_VERSION
              << ")\n";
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
    if (command == "claims") {
      return mrtasim::command_claims(args);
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
