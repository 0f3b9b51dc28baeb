#include "mobility_keys.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <string>

#include "scenario_rules.hpp"

namespace mrta {
namespace {

// A side of the rectangle, a speed or a range: finite and > 0, and below a
// bound that keeps squared distances far from overflow.
constexpr double kMaxMetres = 1e9;
constexpr IntRange kPauseRange{0, 1 << 30};
constexpr IntRange kGridRange{1, 100000};  // each side; and cols * rows <= areas.count's limit

std::string metres_problem(double value) {
  if (!std::isfinite(value) || value <= 0 || value > kMaxMetres) {
    return fmt::format("{} is out of range (must be a number > 0 and <= 1e9)", value);
  }
  return {};
}

double number(const toml::node& node, std::string_view key, const ErrorAt& error) {
  if (const auto i = node.value_exact<std::int64_t>()) {
    return static_cast<double>(*i);
  }
  if (const auto d = node.value_exact<double>()) {
    return *d;
  }
  throw error(&node, key, "expected a number");
}

double metres(const toml::node& node, std::string_view key, const ErrorAt& error) {
  const double value = number(node, key, error);
  if (const std::string problem = metres_problem(value); !problem.empty()) {
    throw error(&node, key, problem);
  }
  return value;
}

}  // namespace

void read_mobility(const toml::table& root, Scenario& scenario, const ErrorAt& error) {
  const toml::node* section = root.get("mobility");
  if (section == nullptr) {
    return;
  }
  const toml::table* table = section->as_table();
  if (table == nullptr) {
    throw error(section, "mobility", "expected a table");
  }
  MobilitySpec& m = scenario.mobility;
  for (const auto& [key, node] : *table) {
    const std::string name = fmt::format("mobility.{}", key.str());
    const std::string_view k = key.str();
    if (k == "enabled" || k == "hold_range") {
      const auto value = node.value_exact<bool>();
      if (!value) {
        throw error(&node, name, "expected true or false");
      }
      (k == "enabled" ? m.enabled : m.hold_range) = *value;
    } else if (k == "width") {
      m.width = metres(node, name, error);
    } else if (k == "height") {
      m.height = metres(node, name, error);
    } else if (k == "speed") {
      // One speed, or the range [min, max] each leg's speed is drawn from.
      if (const toml::array* pair = node.as_array()) {
        if (pair->size() != 2) {
          throw error(&node, name, "expected a speed or [min, max] in metres per cycle");
        }
        m.speed_min = metres((*pair)[0], name, error);
        m.speed_max = metres((*pair)[1], name, error);
        if (m.speed_max < m.speed_min) {
          throw error(
              &node, name,
              fmt::format("[{}, {}]: the maximum is below the minimum", m.speed_min, m.speed_max));
        }
      } else {
        m.speed_min = m.speed_max = metres(node, name, error);
      }
    } else if (k == "pause") {
      const auto value = node.value_exact<std::int64_t>();
      if (!value) {
        throw error(&node, name, "expected an integer (cycles)");
      }
      if (!kPauseRange.contains(*value)) {
        throw error(&node, name, range_text(*value, kPauseRange));
      }
      m.pause = static_cast<int>(*value);
    } else if (k == "area_grid") {
      const toml::array* pair = node.as_array();
      if (pair == nullptr || pair->size() != 2 || !(*pair)[0].is_integer() ||
          !(*pair)[1].is_integer()) {
        throw error(&node, name, "expected [cols, rows], two integers");
      }
      const auto cols = *(*pair)[0].value<std::int64_t>();
      const auto rows = *(*pair)[1].value<std::int64_t>();
      if (!kGridRange.contains(cols) || !kGridRange.contains(rows) ||
          !kAreasRange.contains(cols * rows)) {
        throw error(&node, name,
                    fmt::format("[{}, {}] is out of range (each >= 1, cols * rows <= {})", cols,
                                rows, kAreasRange.max));
      }
      m.grid_cols = static_cast<int>(cols);
      m.grid_rows = static_cast<int>(rows);
    } else {
      throw error(&node, name, "unknown key");
    }
  }
}

void apply_mobility_areas(const toml::table& root, Scenario& scenario, const ErrorAt& error) {
  if (!scenario.mobility.enabled) {
    return;
  }
  // The areas are the grid's cells and follow the positions: the area
  // moves, their probabilities and graph, and a start area mean nothing.
  if (const toml::table* areas =
          root.get("areas") != nullptr ? root.get("areas")->as_table() : nullptr) {
    for (const auto& [key, node] : *areas) {
      throw error(&node, fmt::format("areas.{}", key.str()),
                  "not used with mobility on (the areas are the cells of mobility.area_grid)");
    }
  }
  if (const toml::table* robots =
          root.get("robots") != nullptr ? root.get("robots")->as_table() : nullptr) {
    if (const toml::node* node = robots->get("start_area")) {
      throw error(node, "robots.start_area",
                  "not used with mobility on (robots start at random positions)");
    }
  }
  if (const toml::node* node = root.get("trace")) {
    throw error(node, "trace",
                "a trace file carries no positions: it cannot be used with mobility on");
  }
  const MobilitySpec& m = scenario.mobility;
  scenario.n_areas = m.grid_cols * m.grid_rows;
  scenario.area_probabilities.assign(static_cast<std::size_t>(scenario.n_areas),
                                     1.0 / scenario.n_areas);
  scenario.area_edges.clear();
  scenario.move_period = 0;
  scenario.start_area = 0;
}

void read_mobility_range(const toml::node* node, Scenario& scenario, const ErrorAt& error) {
  constexpr std::string_view kKey = "transfer.range";
  if (node == nullptr) {
    throw error(nullptr, kKey, "required with mobility on: a distance in metres, or \"all\"");
  }
  if (const auto text = node->value_exact<std::string>()) {
    if (*text == "all") {
      scenario.range_hops = kUnboundedRange;
      return;
    }
    // "25m", "25 m", "2.5e1m": a number, then the unit.
    double value = 0;
    const char* const begin = text->data();
    const char* const end = begin + text->size();
    const auto [ptr, ec] = std::from_chars(begin, end, value);
    std::string_view rest(ptr, static_cast<std::size_t>(end - ptr));
    while (!rest.empty() && rest.front() == ' ') {
      rest.remove_prefix(1);
    }
    if (ec != std::errc{} || ptr == begin || rest != "m") {
      throw error(node, kKey,
                  fmt::format("'{}' is not a distance in metres (\"25m\", or a number) or "
                              "\"all\": with mobility on, areas and hop counts are no range",
                              printable(*text)));
    }
    if (const std::string problem = metres_problem(value); !problem.empty()) {
      throw error(node, kKey, problem);
    }
    scenario.mobility.range = value;
    scenario.range_hops = 0;
    return;
  }
  scenario.mobility.range = metres(*node, kKey, error);
  scenario.range_hops = 0;
}

void check_mobility(const Scenario& scenario,
                    const std::function<void(std::string_view, std::string_view)>& fail) {
  const MobilitySpec& m = scenario.mobility;
  if (!m.enabled) {
    return;
  }
  for (const auto& [key, value] : {std::pair<std::string_view, double>{"mobility.width", m.width},
                                   {"mobility.height", m.height},
                                   {"mobility.speed", m.speed_min},
                                   {"mobility.speed", m.speed_max}}) {
    if (const std::string problem = metres_problem(value); !problem.empty()) {
      fail(key, problem);
    }
  }
  if (m.speed_max < m.speed_min) {
    fail("mobility.speed", "the maximum is below the minimum");
  }
  if (!kPauseRange.contains(m.pause)) {
    fail("mobility.pause", range_text(m.pause, kPauseRange));
  }
  if (!kGridRange.contains(m.grid_cols) || !kGridRange.contains(m.grid_rows) ||
      !kAreasRange.contains(std::int64_t{m.grid_cols} * m.grid_rows)) {
    fail("mobility.area_grid", "out of range (each >= 1, cols * rows <= 100000)");
  }
  if (scenario.n_areas != m.grid_cols * m.grid_rows) {
    fail("areas.count", fmt::format("{} is not the mobility.area_grid's {} cells", scenario.n_areas,
                                    m.grid_cols * m.grid_rows));
  }
  if (scenario.move_period != 0) {
    fail("areas.move_period", "must be 0 with mobility on (robots move by waypoint)");
  }
  if (!scenario.area_edges.empty()) {
    fail("areas.edges", "not used with mobility on");
  }
  if (scenario.trace_file) {
    fail("trace", "a trace file carries no positions: it cannot be used with mobility on");
  }
  if (scenario.range_hops != kUnboundedRange) {
    if (scenario.range_hops != 0) {
      fail("transfer.range", "a hop count is no range with mobility on (a distance in metres)");
    }
    if (const std::string problem = metres_problem(m.range); !problem.empty()) {
      fail("transfer.range", problem);
    }
  }
}

}  // namespace mrta
