// What the subcommands of the mrtasim tool share: exit codes, the scenario
// options (--set, --seed, --allocators) and option parsing.
#ifndef MRTASIM_CLI_HPP
#define MRTASIM_CLI_HPP

#include <boost/program_options.hpp>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include "memory_estimate.hpp"
#include "scenario.hpp"
#include "simulation.hpp"

namespace mrtasim {

namespace po = boost::program_options;

// The tool's exit statuses, the same for every command (README, "Exit
// status"): what went wrong decides the status, not which command it was.
//   1: an allocator's run failed; the others' results are written.
//   2: bad input; nothing ran and nothing was written.
//   3: a file could not be written or read, or an internal error.
//   130: stopped by SIGINT or SIGTERM (128 + SIGINT, as a shell reports it).
inline constexpr int kExitOk = 0;
inline constexpr int kExitRunFailed = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitIoError = 3;
inline constexpr int kExitInterrupted = 130;

// The exit status for an exception that left a command, after printing
// its message: ScenarioError, PluginError and option errors are bad input;
// IoError, file system errors, exhausted memory and anything else are
// kExitIoError.
struct Failure {
  int status = kExitIoError;
  std::string message;  // one line, "mrtasim: ..."
};
Failure describe_failure(const std::string& command, const std::exception_ptr& failure);
// describe_failure, printed to stderr; returns the status.
int report_failure(const std::string& command, const std::exception_ptr& failure);

struct ScenarioArgs {
  std::string file;
  std::vector<std::string> sets;
  std::string allocators;
  std::optional<std::uint64_t> seed;
};

// --set, --seed and --allocators, stored into `args` when parsed.
void add_scenario_options(po::options_description& options, ScenarioArgs& args);

// The scenario options as overrides, in the order they apply: --set, then
// --seed, then --allocators. Throws ScenarioError on a bad --allocators.
std::vector<std::string> scenario_overrides(const ScenarioArgs& args);
// Loader options: `overrides`, and plugin lookup for allocator tables.
mrta::ScenarioOptions scenario_options(std::vector<std::string> overrides);
mrta::Scenario load(const ScenarioArgs& args);
// Loads the plugin of every allocator table that `allocators` does not list
// and checks its parameters (mrta::prepare_allocator), so that a bad table
// is bad input even while its allocator is not run. Throws as
// prepare_allocator does.
void check_unlisted(const mrta::Scenario& scenario, mrta::PluginCache* cache = nullptr);

// The scenario file as given (before --set), with a leading comment naming
// `command` and listing the --set overrides: the scenario.toml a result
// directory keeps, so it says what produced it.
std::string scenario_copy(const ScenarioArgs& args, const char* command);

// Parses a subcommand's options; returns false after printing help.
bool parse(const std::vector<std::string>& argv, const char* synopsis,
           po::options_description& options, po::positional_options_description& positional,
           po::variables_map& vm);

// --jobs J (default: the hardware threads) and --replications N, each
// checked to be >= 1.
void add_jobs_option(po::options_description& options, const char* what);
std::size_t jobs_option(const po::variables_map& vm);
void add_replications_option(po::options_description& options);
std::optional<std::int64_t> replications_option(const po::variables_map& vm);

// The help of --in-process (run and sweep).
inline constexpr const char* kInProcessHelp =
    "run the simulations in the mrtasim process itself, not in child processes: for a debugger "
    "(gdb, valgrind); a plugin that crashes or calls exit() then ends mrtasim";

// --max-memory SIZE (default: half the physical memory), and the check
// that a run's estimated memory (mrta::estimate_memory) stays within it.
void add_memory_option(po::options_description& options);
std::uint64_t memory_limit(const po::variables_map& vm);
// Throws ScenarioError naming the key that drives the estimate (at its
// place in the scenario, or `replications_where` for the replications when
// given on the command line), what the run would need and the limit.
void check_memory(const mrta::Scenario& scenario, mrta::MemoryPlan plan, std::uint64_t limit,
                  const std::string& replications_where = "");
// The plan of `run`/`check` for a scenario: its replications (or
// `replications`), allocators, threads and trace file size.
mrta::MemoryPlan run_plan(const mrta::Scenario& scenario, std::int64_t replications,
                          std::size_t jobs);

// `mrtasim sweep` (sweep_command.cpp).
int command_sweep(const std::vector<std::string>& argv);

}  // namespace mrtasim

#endif  // MRTASIM_CLI_HPP
