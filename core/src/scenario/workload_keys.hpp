// The `[workload]` section (docs/scenarios.md, "Workload files"): its keys
// read from TOML, and the rules a WorkloadSpec obeys, for the loader and for
// check_scenario alike. The file itself is read by the kernel (workload.hpp).
#ifndef MRTA_WORKLOAD_KEYS_HPP
#define MRTA_WORKLOAD_KEYS_HPP

#include <filesystem>
#include <string>

#include <mrta/scenario.hpp>

#include "toml.hpp"

namespace mrta {

// A broken rule: the dotted key ("workload.columns.cpu", with [i] for an
// entry of workload.priorities' ranges) and what is wrong; key empty when
// nothing is.
struct WorkloadProblem {
  std::string key;
  std::string what;
};

// The first rule `scenario.workload` breaks: units and scales finite and
// > 0, an offset finite, a known rounding, column names not empty and
// distinct, priority ranges low <= high within 1..3 and not overlapping,
// and no `trace` beside it.
WorkloadProblem workload_problem(const Scenario& scenario);

// Reads `[workload]` of `root` into scenario.workload (relative paths from
// `base`), then checks it; throws ScenarioError at "source:line:col: key".
void read_workload_keys(const toml::table& root, const std::string& source,
                        const std::filesystem::path& base, Scenario& scenario);

}  // namespace mrta

#endif  // MRTA_WORKLOAD_KEYS_HPP
