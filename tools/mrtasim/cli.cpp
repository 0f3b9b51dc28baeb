#include "cli.hpp"

#include <mrta/engine.hpp>
#include <mrta/error.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <new>
#include <optional>
#include <sstream>
#include <string_view>
#include <thread>

#include <unistd.h>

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

void bad_input(const std::string& message) {
  throw mrta::Error(mrta::ErrorCode::BadInput, message);
}

void add_scenario_options(po::options_description& options, ScenarioArgs& args) {
  options.add_options()(
      "set", po::value(&args.sets)->composing(),
      "override a scenario key: --set key.path=value (repeatable; the value is TOML, or a bare "
      "string)")("seed", po::value<std::string>()->notifier([&args](const std::string& text) {
    // Read here, not by program_options, which takes "-1" for 2^64 - 1.
    args.seed = mrta::parse_seed(text);
    if (!args.seed) {
      bad_input(fmt::format("--seed {}: expected an integer 0..18446744073709551615", text));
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
        bad_input(fmt::format("--allocators {}: empty name", args.allocators));
      }
      // As a TOML basic string, so that any name
      // (even one with a quote) reaches the scenario unchanged.
      list += fmt::format("{}{}", list.empty() ? "" : ", ", toml_string(name));
    }
    overrides.push_back(fmt::format("allocators=[{}]", list));
  }
  return overrides;
}

mrta::Scenario load(const ScenarioArgs& args, const mrta::PluginRegistry& plugins) {
  return mrta::load_scenario(args.file, mrta::scenario_options(plugins, scenario_overrides(args)));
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
    bad_input(fmt::format("--jobs: {} is out of range (must be >= 1)", value));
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
    bad_input(fmt::format("--replications: {} is out of range (must be >= 1)", value));
  }
  return value;
}

void add_memory_option(po::options_description& options) {
  options.add_options()(
      "max-memory", po::value<std::string>(),
      "refuse a run whose estimated memory is above SIZE, e.g. 8G, 512M (binary units; default: "
      "half the physical memory)");
}

std::uint64_t memory_limit(const po::variables_map& vm) {
  if (vm.count("max-memory") == 0) {
    return mrta::default_memory_limit();
  }
  const auto& text = vm["max-memory"].as<std::string>();
  const auto limit = mrta::parse_memory_size(text);
  if (!limit) {
    bad_input(
        fmt::format("--max-memory {}: expected a size such as 8G, 512M or 1048576 (bytes)", text));
  }
  return *limit;
}

namespace {
std::optional<mrta::CancellationToken> stop_token;

extern "C" void on_stop_signal(int signal) {
  stop_token->stop_starting();  // one atomic store: async-signal-safe
  std::signal(signal, SIG_DFL);
  constexpr std::string_view kMessage =
      "\nmrtasim: stopping after the runs in progress (again to stop at once; finished runs are "
      "kept)\n";
  [[maybe_unused]] const auto written = ::write(STDERR_FILENO, kMessage.data(), kMessage.size());
}
}  // namespace

void catch_stop_signals(const mrta::CancellationToken& token) {
  stop_token = token;
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
}

void release_stop_signals() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

}  // namespace mrtasim
