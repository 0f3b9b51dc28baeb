// The scenario loader's internals beyond the public mrta/scenario.hpp.
#ifndef MRTA_SCENARIO_HPP
#define MRTA_SCENARIO_HPP

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <mrta/scenario.hpp>

#include "errors.hpp"

namespace mrta {

// The top-level keys and sections of a scenario file (every other top-level
// table is an allocator's).
const std::set<std::string, std::less<>>& scenario_keys();

// The published task sets (model section 4).
const std::vector<TaskType>& balanced_task_set();
const std::vector<TaskType>& cpu_heavy_task_set();

// Checks a Scenario that may have been changed after loading against every
// rule the loader enforces (docs/scenarios.md): each range, the fields that
// must agree (warmup below cycles, areas.probabilities of areas.count
// entries, ...), the size limits, finite numbers and the names. A scenario
// the loader returned passes. Throws ScenarioError naming the scenario and
// the key ("scenario baseline: tasks.laxity: -1 is out of range (must be
// 0..1048576)"), its location's key that key. The allocators' parameters are
// checked against their plugins elsewhere (host).
void check_scenario(const Scenario& scenario);

// Sawtooth arrival count at cycle t (model sections 4 and 10).
int arrivals_at(const Scenario& scenario, std::int64_t t);

}  // namespace mrta

#endif  // MRTA_SCENARIO_HPP
