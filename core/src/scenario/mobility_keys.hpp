// The `[mobility]` section and what it changes in the other sections
// (docs/scenarios.md, "Movement"): read by the loader (scenario.cpp), which
// gives these a way to name the file, line and column of a bad value.
#ifndef MRTA_MOBILITY_KEYS_HPP
#define MRTA_MOBILITY_KEYS_HPP

#include <functional>
#include <string_view>

#include <mrta/scenario.hpp>

#include "errors.hpp"
#include "toml.hpp"

namespace mrta {

// The error for `key` at `node` (null: the file), as the loader words it.
using ErrorAt = std::function<ScenarioError(const toml::node* node, std::string_view key,
                                            std::string_view what)>;

// Reads `[mobility]` into scenario.mobility (before the areas and the
// transfer range, which depend on it).
void read_mobility(const toml::table& root, Scenario& scenario, const ErrorAt& error);

// With mobility on: refuses the `[areas]` keys and robots.start_area (the
// areas are the cells of mobility.area_grid), and sets the area fields to
// the grid's (its cell count, no area moves). Nothing with mobility off.
void apply_mobility_areas(const toml::table& root, Scenario& scenario, const ErrorAt& error);

// transfer.range with mobility on: a distance in metres (a number > 0, or a
// string "25m" / "25 m"), or "all"; `node` null when the key is missing.
void read_mobility_range(const toml::node* node, Scenario& scenario, const ErrorAt& error);

// check_scenario's rules for scenario.mobility; `fail(key, what)` throws.
void check_mobility(const Scenario& scenario,
                    const std::function<void(std::string_view, std::string_view)>& fail);

}  // namespace mrta

#endif  // MRTA_MOBILITY_KEYS_HPP
