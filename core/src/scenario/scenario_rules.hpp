// The limits and rules a scenario's values obey (docs/scenarios.md), in one
// place for the two that enforce them: the TOML loader (scenario.cpp), which
// names the file, line and column, and check_scenario (scenario_check.cpp),
// which checks a Scenario changed after loading.
#ifndef MRTA_SCENARIO_RULES_HPP
#define MRTA_SCENARIO_RULES_HPP

#include <cstdint>
#include <limits>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <mrta/scenario.hpp>

namespace mrta {

// An integer key's inclusive range; `max` at the int64 maximum means "no
// upper limit" (the message then says ">= min").
struct IntRange {
  std::int64_t min = 0;
  std::int64_t max = std::numeric_limits<std::int64_t>::max();

  [[nodiscard]] constexpr bool contains(std::int64_t value) const {
    return value >= min && value <= max;
  }
};

// The upper limits keep every size the run allocates from (per-cycle
// records, per-robot and per-area lists, int fields of the Scenario) far
// from overflow; the memory check then bounds what they add up to.
inline constexpr IntRange kSeedRange{0};  // as a TOML integer; strings reach 2^64 - 1
inline constexpr IntRange kCyclesRange{1, std::int64_t{1} << 40};
inline constexpr IntRange kWarmupRange{0};  // and below cycles
inline constexpr IntRange kReplicationsRange{1};
inline constexpr IntRange kRobotsRange{1, 100000};
inline constexpr IntRange kStartAreaRange{0, 1 << 20};  // and below areas.count
// Up to as many areas as robots: what a run keeps per area is linear in the
// count (no count x count structure).
inline constexpr IntRange kAreasRange{1, 100000};
inline constexpr IntRange kMovePeriodRange{0, 1 << 30};
inline constexpr IntRange kRangeHopsRange{0, 1 << 20};  // or kUnboundedRange ("all")
inline constexpr IntRange kPerCycleRange{0, 1 << 20};   // min_per_cycle and max_per_cycle
inline constexpr IntRange kExecutionTimeRange{1, 1 << 20};
inline constexpr IntRange kLaxityRange{0, 1 << 20};
inline constexpr IntRange kMessageDelayRange{1, 1 << 20};
// faults.mttr when not given: a repair takes 20 cycles on average.
inline constexpr double kDefaultMttr = 20;
// How far the area probabilities may sum from 1.
inline constexpr double kProbabilitySumTolerance = 1e-6;

// The task set names a Scenario's `task_set` holds: the two published sets,
// and "custom" for an array of task types.
inline constexpr std::string_view kCustomTaskSet = "custom";

// "V is out of range (must be >= MIN)" or "(must be MIN..MAX)".
std::string range_text(std::int64_t value, IntRange range);

// What makes `text` unfit as a name written into result files and
// terminals: invalid UTF-8 or a control character; "" when it is fit.
std::string text_problem(std::string_view text);

// `text` for a message: control characters as \xNN, and every byte past
// ASCII too when the text is not valid UTF-8.
std::string printable(std::string_view text);

// What makes `name` unfit as a scenario name, which is the default result
// directory (results/<name>) and a field of every result file: empty, "."
// or "..", a path separator, or a text_problem; "" when it is fit.
std::string scenario_name_problem(std::string_view name);

// What is wrong with `probabilities` as the mobility of `n_areas` areas
// ("has 2 entries but areas.count is 3", "must sum to 1, ..."); "" when
// nothing is.
std::string probabilities_problem(const std::vector<double>& probabilities, int n_areas);

// The first task type that no robot could ever hold (a task of that type
// would fail by construction), or nullptr.
const TaskType* task_larger_than_every_robot(const Scenario& scenario);
// Its message: "task type T1 (5 cpu, 30 mem) is larger than every robot".
std::string task_too_large_text(const TaskType& type);

// Keys of an allocator's table that the host reads itself (`plugin`,
// `load`, `save`): never a plugin parameter.
const std::set<std::string, std::less<>>& host_allocator_keys();

}  // namespace mrta

#endif  // MRTA_SCENARIO_RULES_HPP
