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
#include <memory>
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

// Robot failures and repairs (`[faults]`, docs/model.md "Robot failures").
// Off unless some robot has a mean time between failures.
struct FaultSpec {
  enum class Times { Exponential, Fixed };
  // What happens to a failed robot's running tasks and incoming transfers.
  enum class Running { Fail, Return };
  // What happens to its queue (and to tasks arriving while it is down).
  enum class Queue { Held, Lost };
  // Per robot (robots.count entries, or empty: off): mean cycles up
  // between failures; 0 for a robot that never fails.
  std::vector<double> mtbf;
  // Per robot: mean cycles down until the repair (> 0).
  std::vector<double> mttr;
  Times time_to_failure = Times::Exponential;
  Times time_to_repair = Times::Exponential;
  Running running = Running::Fail;
  Queue queue = Queue::Held;

  [[nodiscard]] bool enabled() const {
    for (const double m : mtbf) {
      if (m > 0) {
        return true;
      }
    }
    return false;
  }
};

// Lossy and late messages (`[messages]`, docs/model.md "Lossy messages").
// Off when both probabilities are 0.
struct MessageSpec {
  double loss = 0;               // each message is lost with this probability
  double delay_probability = 0;  // else late by `delay` cycles with this one
  int delay = 1;

  [[nodiscard]] bool enabled() const { return loss > 0 || delay_probability > 0; }
};

// What an eviction does to the work an evicted task has done (`[preemption]`,
// docs/scenarios.md). Model 5.4: it restarts from scratch (the default).
struct PreemptionSpec {
  enum class Evicted {
    Restart,  // runs its whole execution time again when it starts again
    Resume,   // runs only what is left of it (at least one cycle)
  };
  Evicted evicted = Evicted::Restart;
};

// The tasks of a workload file as the engine read them (core/src/kernel/
// workload.hpp): opaque here.
struct WorkloadTasks;

// `[workload]`: tasks read from a CSV of real tasks instead of drawn
// (docs/scenarios.md, "Workload files"; docs/model.md, "Tasks from a
// workload file"). Off while `file` is unset.
struct WorkloadSpec {
  // Source values [low, high] (inclusive) that become `priority` (1..3).
  struct PriorityRange {
    double low = 0;
    double high = 0;
    int priority = 1;
  };
  std::optional<std::filesystem::path> file;
  // The header names of the CSV columns; robot and type are optional.
  std::string arrival_column = "arrival";
  std::string cpu_column = "cpu";
  std::string mem_column = "mem";
  std::string duration_column = "duration";
  std::string priority_column = "priority";
  std::optional<std::string> robot_column;
  std::optional<std::string> type_column;
  double arrival_offset = 0;               // subtracted from every arrival first
  double arrival_unit = 1;                 // source time units per cycle
  double duration_unit = 1;                // source time units per cycle of execution
  std::string duration_rounding = "ceil";  // "ceil", "round" or "floor"
  double cpu_scale = 1;                    // capacity % per source CPU unit
  double mem_scale = 1;
  // Empty: the source priority must be 1, 2 or 3 as it is.
  std::vector<PriorityRange> priorities;
  std::string where;  // "file:line:col" of `workload.file`, for messages
  // What the engine read from `file` (set before anything runs; a program
  // need not set it: it is read again when it does not match the spec).
  std::shared_ptr<const WorkloadTasks> tasks;
};

// Robots moving in a rectangle by random waypoint (section `[mobility]`,
// docs/model.md "Movement"). Off by default: then none of it is read.
struct MobilitySpec {
  bool enabled = false;
  double width = 100;    // metres
  double height = 100;   // metres
  double speed_min = 1;  // metres per cycle, > 0
  double speed_max = 1;  // metres per cycle, >= speed_min
  int pause = 0;         // cycles spent at a reached waypoint
  int grid_cols = 1;     // the areas: a grid_cols x grid_rows grid of cells
  int grid_rows = 1;
  // The transfer range in metres (transfer.range); ignored when the range
  // is "all" (Scenario::range_hops == kUnboundedRange).
  double range = 25;
  // A transfer also needs both robots in range when it lands (the end of
  // its one-cycle reservation), else it fails (mobility.hold_range).
  bool hold_range = false;
};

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
  PreemptionSpec preemption;

  std::string task_set = "balanced";
  std::vector<TaskType> task_types;
  int min_per_cycle = 2;
  int max_per_cycle = 12;
  int execution_time = 4;
  int laxity = 5;

  std::optional<std::filesystem::path> trace_file;

  FaultSpec faults;
  MessageSpec messages;
  WorkloadSpec workload;

  std::vector<AllocatorSpec> allocators;
  // Tables of allocators that are not listed in `allocators` (e.g. after
  // `--allocators local`): not run, but checked like the listed ones, so a
  // bad parameter is found before it is listed again.
  std::vector<AllocatorSpec> unlisted_allocators;
  // Where the sizes that drive a run's memory were given ("file:line:col",
  // "--set", or the file when defaulted), by key: cycles, replications,
  // robots, tasks.max_per_cycle, areas.count.
  std::map<std::string, std::string, std::less<>> locations;
  MobilitySpec mobility;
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

// The optional parts of the model a scenario turns on, as bits: the result
// files show the metrics of an extension only when it is on, so that a
// scenario without any keeps the published files byte for byte.
enum Extension : std::uint32_t {
  kExtensionFaults = 1U,
  kExtensionMessages = 2U,
};
MRTA_API std::uint32_t active_extensions(const Scenario& scenario);
// Their names, as a sweep's sweep.toml lists them.
inline constexpr std::pair<std::uint32_t, std::string_view> kExtensionNames[] = {
    {kExtensionFaults, "faults"},
    {kExtensionMessages, "messages"},
};

// A seed written in decimal: digits only (no sign, no blanks), at most
// 2^64 - 1. TOML integers are signed 64-bit, so seeds from 2^63 up are
// given as strings (`seed = "18446744073709551615"`); nullopt otherwise.
MRTA_API std::optional<std::uint64_t> parse_seed(std::string_view text);

// The seed of replication r: the scenario's seed for r = 0 (so a single
// replication is the plain run), else derived from it and r.
MRTA_API std::uint64_t replication_seed(std::uint64_t seed, std::size_t replication);

}  // namespace mrta

#endif  // MRTA_PUBLIC_SCENARIO_HPP
