// Scenarios as values: what one experiment simulates (the fleet, the areas,
// the task sets, the transfers, the allocators and their parameters), read
// from TOML with the same file:line:col errors as the tool. Every key, its
// type and default is documented in docs/scenarios.md. A Scenario is a
// plain value: copy it, change a field, run it; mrta::Experiment checks it
// again before anything runs.
#ifndef MRTA_PUBLIC_SCENARIO_HPP
#define MRTA_PUBLIC_SCENARIO_HPP

#include <mrta/export.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace mrta {

struct TaskType {
  std::string id;
  double cpu = 0;
  double mem = 0;
  // GPU needs (docs/model.md, "Heterogeneous processors"): gpu > 0 makes
  // the type GPU-capable; the defaults need no GPU.
  double gpu = 0;          // GPU share on a GPU (% of a reference GPU)
  double gpu_mem = 0;      // GPU memory on a GPU (%)
  double gpu_speedup = 1;  // execution time on a GPU: ceil(time / speed-up), >= 1
  bool gpu_only = false;   // runs on a GPU or not at all
};

struct RobotSpec {
  double cpu_capacity = 100;
  double mem_capacity = 100;
  double gpu_capacity = 0;  // 0: no GPU (keys robots.gpu, robots.gpu_mem)
  double gpu_mem_capacity = 0;
};

// One plugin parameter from the allocator's table, typed as TOML typed it.
struct Param {
  enum class Type { Bool, Int, Double, String };
  std::string key;
  Type type = Type::Int;
  bool as_bool = false;
  std::int64_t as_int = 0;
  double as_double = 0;
  std::string as_string;
  std::string where;  // "file:line:col" or "--set", for error messages
};

struct AllocatorSpec {
  std::string name;    // as listed in `allocators`
  std::string plugin;  // plugin name or path (key `plugin`, default: name)
  std::vector<Param> params;
  std::optional<std::filesystem::path> load_state;  // key `load`
  std::optional<std::filesystem::path> save_state;  // key `save`
  std::string where;
  std::string load_where;  // file:line:col of `load` and `save`, for messages
  std::string save_where;
};

inline constexpr int kUnboundedRange = -1;

struct Scenario {
  std::string name;
  std::string description;
  std::filesystem::path file;  // empty when parsed from text
  std::uint64_t seed = 1;
  std::int64_t cycles = 800;
  std::int64_t warmup = 300;
  // Independent replications of the whole comparison (key `replications`).
  std::int64_t replications = 1;

  std::vector<RobotSpec> robots;
  int start_area = 0;

  int n_areas = 3;
  std::vector<double> area_probabilities;
  std::vector<std::pair<int, int>> area_edges;
  int move_period = 10;

  int range_hops = 0;  // kUnboundedRange for "all"
  bool transfer_at_deadline = true;

  std::string task_set = "balanced";
  std::vector<TaskType> task_types;
  int min_per_cycle = 2;
  int max_per_cycle = 12;
  int execution_time = 4;
  int laxity = 5;

  std::optional<std::filesystem::path> trace_file;
  std::vector<AllocatorSpec> allocators;
  // Tables of allocators that are not listed in `allocators` (e.g. after
  // `--allocators local`): not run, but checked like the listed ones, so a
  // bad parameter is found before it is listed again.
  std::vector<AllocatorSpec> unlisted_allocators;
  // Where the sizes that drive a run's memory were given ("file:line:col",
  // "--set", or the file when defaulted), by key: cycles, replications,
  // robots, tasks.max_per_cycle, areas.count.
  std::map<std::string, std::string, std::less<>> locations;
};

struct ScenarioOptions {
  // `--set key.path=value` overrides, applied before validation.
  std::vector<std::string> overrides;
  // Tells whether a top-level table that is no section names an allocator
  // plugin (so a misspelt section is an error, not a silent table).
  std::function<bool(std::string_view)> is_allocator;
};

// Reads and validates a scenario file (docs/scenarios.md), applying
// `options.overrides` first. Throws mrta::Error (ErrorCode::BadInput) on any
// bad input, its message and location naming the file, line, column and
// key ("baseline.toml:12:9: tasks.max_per_cycle: ..."); an override's
// location is "--set".
MRTA_API Scenario load_scenario(const std::filesystem::path& file,
                                const ScenarioOptions& options = {});
// The same from TOML text; `source_name` stands for the file in messages.
// A relative trace or state file is then relative to the working directory.
MRTA_API Scenario parse_scenario(std::string_view text, std::string_view source_name,
                                 const ScenarioOptions& options = {});

// A seed written in decimal: digits only (no sign, no blanks), at most
// 2^64 - 1. TOML integers are signed 64-bit, so seeds from 2^63 up are
// given as strings (`seed = "18446744073709551615"`); nullopt otherwise.
MRTA_API std::optional<std::uint64_t> parse_seed(std::string_view text);

// The seed of replication r: the scenario's seed for r = 0 (so a single
// replication is the plain run), else derived from it and r.
MRTA_API std::uint64_t replication_seed(std::uint64_t seed, std::size_t replication);

}  // namespace mrta

#endif  // MRTA_PUBLIC_SCENARIO_HPP
