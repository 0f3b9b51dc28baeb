// mrtasim: the command-line front end over the core library.
#include <fmt/format.h>

#include <boost/program_options.hpp>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "output.hpp"
#include "plugin.hpp"
#include "scenario.hpp"
#include "simulation.hpp"
#include "trace.hpp"
#include "version.hpp"

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace {

constexpr int kExitOk = 0;
constexpr int kExitRunFailed = 1;
constexpr int kExitBadInput = 2;

constexpr const char* kUsage = R"(usage: mrtasim <command> [options]

Discrete-event simulator for multi-robot processing task allocation.

commands:
  run SCENARIO      run the scenario's allocators side by side on one trace
  check SCENARIO    validate a scenario and its plugins without running it
  trace SCENARIO    write the scenario's environment trace (CSV)
  plugins           list the allocator plugins found, with their parameters

Run 'mrtasim <command> --help' for the options of a command.
global options:
  -h [ --help ]     this text
  --version         print the version
)";

struct ScenarioArgs {
  std::string file;
  std::vector<std::string> sets;
  std::string allocators;
  std::optional<std::uint64_t> seed;
};

void add_scenario_options(po::options_description& options, ScenarioArgs& args) {
  options.add_options()(
      "set", po::value(&args.sets)->composing(),
      "override a scenario key: --set key.path=value (repeatable; the value is TOML, or a bare "
      "string)")("seed", po::value<std::uint64_t>(),
                 "the run's seed (overrides the scenario's `seed`)")(
      "allocators", po::value(&args.allocators),
      "comma-separated allocators to run (overrides the scenario's `allocators`)");
}

mrta::Scenario load(const ScenarioArgs& args) {
  mrta::ScenarioOptions options;
  options.overrides = args.sets;
  if (args.seed) {
    options.overrides.push_back(fmt::format("seed={}", *args.seed));
  }
  if (!args.allocators.empty()) {
    std::string list;
    std::stringstream stream(args.allocators);
    std::string name;
    while (std::getline(stream, name, ',')) {
      if (name.empty()) {
        throw mrta::ScenarioError(fmt::format("--allocators {}: empty name", args.allocators));
      }
      list += fmt::format("{}\"{}\"", list.empty() ? "" : ", ", name);
    }
    options.overrides.push_back(fmt::format("allocators=[{}]", list));
  }
  options.is_allocator = [](std::string_view name) {
    try {
      mrta::find_plugin(std::string(name));
      return true;
    } catch (const mrta::PluginError&) {
      return false;
    }
  };
  return mrta::load_scenario(args.file, options);
}

// Parses a subcommand's options; returns false after printing help.
bool parse(const std::vector<std::string>& argv, const char* synopsis,
           po::options_description& options, po::positional_options_description& positional,
           po::variables_map& vm) {
  options.add_options()("help,h", "this text");
  po::store(po::command_line_parser(argv).options(options).positional(positional).run(), vm);
  if (vm.count("help") != 0) {
    std::cout << synopsis << "\n\n" << options << "\n";
    return false;
  }
  po::notify(vm);
  return true;
}

int command_run(const std::vector<std::string>& argv) {
  ScenarioArgs args;
  std::string out;
  bool no_timing = false;
  bool check_invariants = false;
  bool quiet = false;
  po::options_description options("run options");
  options.add_options()("scenario", po::value(&args.file)->required(), "scenario file (TOML)")(
      "out,o", po::value(&out), "result directory (default: results/<scenario name>)")(
      "no-timing", po::bool_switch(&no_timing),
      "do not measure wall-clock decision times (decision_time_us is null); every output is "
      "then byte-identical for the same scenario and seed")(
      "check-invariants", po::bool_switch(&check_invariants),
      "check the model's invariants after every cycle (always on in debug builds)")(
      "quiet,q", po::bool_switch(&quiet), "print nothing but errors");
  add_scenario_options(options, args);
  po::positional_options_description positional;
  positional.add("scenario", 1);
  po::variables_map vm;
  if (!parse(argv,
             "usage: mrtasim run SCENARIO [--set K=V]... [--seed N] [--allocators a,b] [--out DIR]",
             options, positional, vm)) {
    return kExitOk;
  }
  if (vm.count("seed") != 0) {
    args.seed = vm["seed"].as<std::uint64_t>();
  }
  const mrta::Scenario scenario = load(args);
  // Every plugin is loaded and checked before anything runs or is written.
  std::vector<mrta::PreparedAllocator> allocators;
  for (const mrta::AllocatorSpec& spec : scenario.allocators) {
    allocators.push_back(mrta::prepare_allocator(spec));
  }
  const mrta::Trace trace = mrta::scenario_trace(scenario, scenario.seed);
  // The result directory is made before the long work, so a bad --out is
  // reported at once.
  const fs::path dir = out.empty() ? fs::path("results") / scenario.name : fs::path(out);
  fs::create_directories(dir);

  mrta::RunOptions run_options;
  run_options.timing = !no_timing;
  run_options.check_invariants = run_options.check_invariants || check_invariants;
  mrta::RunReport report;
  report.scenario = &scenario;
  report.seed = scenario.seed;
  for (const mrta::PreparedAllocator& allocator : allocators) {
    try {
      report.results.push_back(
          mrta::simulate(scenario, trace, allocator, scenario.seed, run_options));
    } catch (const mrta::SimulationError& error) {
      report.errors[allocator.spec.name] = error.what();
      std::cerr << "mrtasim: " << error.what() << "\n";
    }
  }
  mrta::write_atomically(dir / "summary.json", mrta::summary_json(report));
  mrta::write_atomically(dir / "cycles.csv", mrta::cycles_csv(report));
  if (!quiet) {
    std::cout << mrta::results_table(report);
    for (const auto& result : report.results) {
      if (result.summary.invalid_actions > 0) {
        std::cout << fmt::format("warning: allocator '{}' made {} requests the host refused\n",
                                 result.name, result.summary.invalid_actions);
      }
    }
    std::cout << fmt::format("wrote {} and {}\n", (dir / "summary.json").string(),
                             (dir / "cycles.csv").string());
  }
  return report.errors.empty() ? kExitOk : kExitRunFailed;
}

int command_check(const std::vector<std::string>& argv) {
  ScenarioArgs args;
  po::options_description options("check options");
  options.add_options()("scenario", po::value(&args.file)->required(), "scenario file (TOML)");
  add_scenario_options(options, args);
  po::positional_options_description positional;
  positional.add("scenario", 1);
  po::variables_map vm;
  if (!parse(argv, "usage: mrtasim check SCENARIO [--set K=V]... [--allocators a,b]", options,
             positional, vm)) {
    return kExitOk;
  }
  if (vm.count("seed") != 0) {
    args.seed = vm["seed"].as<std::uint64_t>();
  }
  const mrta::Scenario scenario = load(args);
  for (const mrta::AllocatorSpec& spec : scenario.allocators) {
    mrta::prepare_allocator(spec);
  }
  if (scenario.trace_file) {
    mrta::read_trace(*scenario.trace_file, scenario);
  }
  std::cout << fmt::format("{}: ok ({} robots, {} areas, {} cycles, allocators: ", args.file,
                           scenario.robots.size(), scenario.n_areas, scenario.cycles);
  for (std::size_t i = 0; i < scenario.allocators.size(); ++i) {
    std::cout << (i == 0 ? "" : ", ") << scenario.allocators[i].name;
  }
  std::cout << ")\n";
  return kExitOk;
}

int command_trace(const std::vector<std::string>& argv) {
  ScenarioArgs args;
  std::string out;
  po::options_description options("trace options");
  options.add_options()("scenario", po::value(&args.file)->required(), "scenario file (TOML)")(
      "out,o", po::value(&out), "trace file to write (default: standard output)");
  add_scenario_options(options, args);
  po::positional_options_description positional;
  positional.add("scenario", 1);
  po::variables_map vm;
  if (!parse(argv, "usage: mrtasim trace SCENARIO [--set K=V]... [--seed N] [--out FILE]", options,
             positional, vm)) {
    return kExitOk;
  }
  if (vm.count("seed") != 0) {
    args.seed = vm["seed"].as<std::uint64_t>();
  }
  const mrta::Scenario scenario = load(args);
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
          t.coordinator_turn ? ", coordinator" : "", t.on_event ? ", events" : "",
          t.save_state ? ", save/load state" : "");
      for (std::size_t i = 0; i < t.n_params; ++i) {
        const mrta_param_spec& p = t.params[i];
        std::cout << fmt::format("  {} ({}, default {}): {}\n", p.name, type_name(p.type),
                                 p.default_value != nullptr ? p.default_value : "-",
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
    if (command == "check") {
      return command_check(args);
    }
    if (command == "trace") {
      return command_trace(args);
    }
    if (command == "plugins") {
      return command_plugins(args);
    }
    std::cerr << fmt::format("mrtasim: unknown command '{}'\n\n{}", command, kUsage);
    return kExitBadInput;
  } catch (const po::error& error) {
    std::cerr << fmt::format("mrtasim {}: {} (see 'mrtasim {} --help')\n", command, error.what(),
                             command);
  } catch (const mrta::ScenarioError& error) {
    std::cerr << "mrtasim: " << error.what() << "\n";
  } catch (const mrta::PluginError& error) {
    std::cerr << "mrtasim: " << error.what() << "\n";
  } catch (const std::exception& error) {
    std::cerr << "mrtasim: " << error.what() << "\n";
  }
  return kExitBadInput;
}
