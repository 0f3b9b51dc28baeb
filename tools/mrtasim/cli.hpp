// What the subcommands of the mrtasim tool share: the scenario options
// (--set, --seed, --allocators), option parsing and the common options
// (--jobs, --replications, --max-memory).
#ifndef MRTASIM_CLI_HPP
#define MRTASIM_CLI_HPP

#include <mrta/engine.hpp>
#include <mrta/plugins.hpp>
#include <mrta/scenario.hpp>

#include <boost/program_options.hpp>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "exit_status.hpp"

namespace mrtasim {

namespace po = boost::program_options;

// Bad input found by the tool itself (an option out of range): exit 2.
[[noreturn]] void bad_input(const std::string& message);

struct ScenarioArgs {
  std::string file;
  std::vector<std::string> sets;
  std::string allocators;
  std::optional<std::uint64_t> seed;
};

// --set, --seed and --allocators, stored into `args` when parsed.
void add_scenario_options(po::options_description& options, ScenarioArgs& args);

// The scenario options as overrides, in the order they apply: --set, then
// --seed, then --allocators. Throws mrta::Error on a bad --allocators.
std::vector<std::string> scenario_overrides(const ScenarioArgs& args);
mrta::Scenario load(const ScenarioArgs& args, const mrta::PluginRegistry& plugins);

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

// --max-memory SIZE (default: half the physical memory).
void add_memory_option(po::options_description& options);
std::uint64_t memory_limit(const po::variables_map& vm);

// Ctrl-C (or SIGTERM) once: `token` starts no new run and the runs in
// progress finish (a note says so on standard error); twice: the default
// action, at once. For the commands that run campaigns (sweep, claims).
void catch_stop_signals(const mrta::CancellationToken& token);
// Back to the default action of SIGINT and SIGTERM.
void release_stop_signals();

// `mrtasim sweep` (sweep_command.cpp).
int command_sweep(const std::vector<std::string>& argv);
// `mrtasim claims` (claims_command.cpp).
int command_claims(const std::vector<std::string>& argv);

}  // namespace mrtasim

#endif  // MRTASIM_CLI_HPP
