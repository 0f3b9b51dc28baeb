#include "cli.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <new>
#include <sstream>
#include <string_view>
#include <thread>

#include "input_file.hpp"
#include "output.hpp"
#include "plugin.hpp"

namespace mrtasim {

namespace {

// `text` as a TOML basic string.
std::string toml_string(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      out += fmt::format("\\u{:04X}", static_cast<unsigned>(static_cast<unsigned char>(c)));
    } else {
      out += c;
    }
  }
  return out + "\"";
}

}  // namespace

void add_scenario_options(po::options_description& options, ScenarioArgs& args) {
  options.add_options()(
      "set", po::value(&args.sets)->composing(),
      "override a scenario key: --set key.path=value (repeatable; the value is TOML, or a bare "
      "string)")("seed", po::value<std::string>()->notifier([&args](const std::string& text) {
    // Read here, not by program_options, which takes "-1" for 2^64 - 1.
    args.seed = mrta::parse_seed(text);
    if (!args.seed) {
      throw mrta::ScenarioError(
          fmt::format("--seed {}: expected an integer 0..18446744073709551615", text));
    }
  }),
                 "the run's seed, 0..2^64-1 (overrides the scenario's `seed`)")(
      "allocators", po::value(&args.allocators),
      "comma-separated allocators to run (overrides the scenario's `allocators`)");
}

std::vector<std::string> scenario_overrides(const ScenarioArgs& args) {
  std::vector<std::string> overrides = args.sets;
  if (args.seed) {
    // A TOML integer when it is one (so the override reads as before), else
    // the decimal string the `seed` key takes for seeds from 2^63 up.
    overrides.push_back(*args.seed <=
                                static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())
                            ? fmt::format("seed={}", *args.seed)
                            : fmt::format("seed=\"{}\"", *args.seed));
  }
  if (!args.allocators.empty()) {
    std::string list;
    std::stringstream stream(args.allocators);
    std::string name;
    while (std::getline(stream, name, ',')) {
      if (name.empty()) {
        throw mrta::ScenarioError(fmt::format("--allocators {}: empty name", args.allocators));
      }
      // As a TOML basic string, so that any name
      // (even one with a quote) reaches the scenario unchanged.
      list += fmt::format("{}{}", list.empty() ? "" : ", ", toml_string(name));
    }
    overrides.push_back(fmt::format("allocators=[{}]", list));
  }
  return overrides;
}

mrta::ScenarioOptions scenario_options(std::vector<std::string> overrides) {
  mrta::ScenarioOptions options;
  options.overrides = std::move(overrides);
  options.is_allocator = [](std::string_view name) {
    try {
      mrta::find_plugin(std::string(name));
      return true;
    } catch (const mrta::PluginError&) {
      return false;
    }
  };
  return options;
}

mrta::Scenario load(const ScenarioArgs& args) {
  return mrta::load_scenario(args.file, scenario_options(scenario_overrides(args)));
}

void check_unlisted(const mrta::Scenario& scenario, mrta::PluginCache* cache) {
  for (const mrta::AllocatorSpec& spec : scenario.unlisted_allocators) {
    mrta::prepare_allocator(spec, cache);
  }
}

std::string scenario_copy(const ScenarioArgs& args, const char* command) {
  std::ifstream in(args.file, std::ios::binary);
  std::ostringstream text;
  text << "# copied by mrtasim " << command << " from "
       << std::filesystem::path(args.file).filename().string() << "\n";
  for (const std::string& assignment : args.sets) {
    text << "# --set " << assignment << "\n";
  }
  text << in.rdbuf();
  return text.str();
}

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

void add_jobs_option(po::options_description& options, const char* what) {
  options.add_options()("jobs,j", po::value<std::int64_t>(), what);
}

std::size_t jobs_option(const po::variables_map& vm) {
  if (vm.count("jobs") == 0) {
    return std::max(1U, std::thread::hardware_concurrency());
  }
  const auto value = vm["jobs"].as<std::int64_t>();
  if (value < 1) {
    throw mrta::ScenarioError(fmt::format("--jobs: {} is out of range (must be >= 1)", value));
  }
  return static_cast<std::size_t>(value);
}

void add_replications_option(po::options_description& options) {
  options.add_options()("replications,r", po::value<std::int64_t>(),
                        "independent replications, each on its own trace (overrides the scenario's "
                        "`replications`, default 1)");
}

std::optional<std::int64_t> replications_option(const po::variables_map& vm) {
  if (vm.count("replications") == 0) {
    return std::nullopt;
  }
  const auto value = vm["replications"].as<std::int64_t>();
  if (value < 1) {
    throw mrta::ScenarioError(
        fmt::format("--replications: {} is out of range (must be >= 1)", value));
  }
  return value;
}

Failure describe_failure(const std::string& command, const std::exception_ptr& failure) {
  try {
    std::rethrow_exception(failure);
  } catch (const po::error& error) {
    return {kExitBadInput, fmt::format("mrtasim {}: {} (see 'mrtasim {} --help')", command,
                                       error.what(), command)};
  } catch (const mrta::ScenarioError& error) {
    return {kExitBadInput, fmt::format("mrtasim: {}", error.what())};
  } catch (const mrta::PluginError& error) {
    return {kExitBadInput, fmt::format("mrtasim: {}", error.what())};
  } catch (const mrta::IoError& error) {
    return {kExitIoError, fmt::format("mrtasim: {}", error.what())};
  } catch (const std::filesystem::filesystem_error& error) {
    return {kExitIoError, fmt::format("mrtasim: {}", error.what())};
  } catch (const std::bad_alloc&) {
    // The estimate that --max-memory checks is only an estimate (and leaves
    // out the allocators' own memory).
    return {kExitIoError,
            "mrtasim: out of memory (the run needed more than the estimate that --max-memory "
            "checks; see docs/scenarios.md, \"Memory\")"};
  } catch (const std::exception& error) {
    return {kExitIoError, fmt::format("mrtasim: internal error: {}", error.what())};
  } catch (...) {
    return {kExitIoError, "mrtasim: internal error"};
  }
}

int report_failure(const std::string& command, const std::exception_ptr& failure) {
  const Failure described = describe_failure(command, failure);
  std::cerr << described.message << "\n";
  return described.status;
}

}  // namespace mrtasim

namespace mrtasim {

void add_memory_option(po::options_description& options) {
  options.add_options()(
      "max-memory", po::value<std::string>(),
      "refuse a run whose estimated memory is above SIZE, e.g. 8G, 512M (binary units; default: "
      "half the physical memory)");
}

std::uint64_t memory_limit(const po::variables_map& vm) {
  if (vm.count("max-memory") == 0) {
    return mrta::default_memory_limit().value_or(std::numeric_limits<std::uint64_t>::max());
  }
  const auto& text = vm["max-memory"].as<std::string>();
  const auto limit = mrta::parse_memory_size(text);
  if (!limit) {
    throw mrta::ScenarioError(
        fmt::format("--max-memory {}: expected a size such as 8G, 512M or 1048576 (bytes)", text));
  }
  return *limit;
}

mrta::MemoryPlan run_plan(const mrta::Scenario& scenario, std::int64_t replications,
                          std::size_t jobs) {
  mrta::MemoryPlan plan;
  plan.command = mrta::MemoryPlan::Command::Run;
  plan.replications = static_cast<std::uint64_t>(replications);
  plan.allocators = scenario.allocators.size();
  plan.concurrent = jobs;
  if (scenario.trace_file) {
    // A missing file is reported when it is read.
    std::error_code error;
    const auto size = std::filesystem::file_size(*scenario.trace_file, error);
    plan.trace_file_bytes = error ? 0 : std::min<std::uint64_t>(size, mrta::kMaxTraceBytes);
  }
  return plan;
}

void check_memory(const mrta::Scenario& scenario, mrta::MemoryPlan plan, std::uint64_t limit,
                  const std::string& replications_where) {
  const std::uint64_t need = mrta::estimate_memory(scenario, plan);
  if (need <= limit) {
    return;
  }
  const std::string key = mrta::memory_key(scenario, plan);
  std::string where = scenario.locations.contains(key) ? scenario.locations.at(key) : "";
  if (key == "replications" && !replications_where.empty()) {
    where = replications_where;
  }
  const std::uint64_t value = key == "cycles"         ? static_cast<std::uint64_t>(scenario.cycles)
                              : key == "replications" ? plan.replications
                              : key == "robots"       ? scenario.robots.size()
                              : key == "areas.count"
                                  ? static_cast<std::uint64_t>(scenario.n_areas)
                                  : static_cast<std::uint64_t>(scenario.max_per_cycle);
  throw mrta::ScenarioError(fmt::format(
      "{}{}: {} would make the {} need about {} of memory, more than the limit of {} "
      "(--max-memory)",
      where.empty() ? "" : where + ": ", key, value,
      plan.command == mrta::MemoryPlan::Command::Sweep   ? "sweep"
      : plan.command == mrta::MemoryPlan::Command::Trace ? "trace"
                                                         : "run",
      need == std::numeric_limits<std::uint64_t>::max() ? std::string("more than 16 EiB")
                                                        : mrta::size_text(need),
      mrta::size_text(limit)));
}

}  // namespace mrtasim
