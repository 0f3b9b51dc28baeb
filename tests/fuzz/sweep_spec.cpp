// libFuzzer target: the sweep grammar (parse_vary, Condition::parse and
// evaluate, expand).
//
// Input: one command-line argument per line, as `mrtasim sweep` takes them:
//
//   --vary robots=7,14,20
//   --vary tasks.max_per_cycle=8..20:4
//   --zip robots,tasks.max_per_cycle
//   --where tasks.max_per_cycle >= robots
//
// (a line without a prefix is a --vary). SpecError is a refused input. The
// points of an accepted campaign assign every varied key once, in axis
// order, and the first point's values are handed to the scenario parser as
// `--set` overrides, as the sweep does (ScenarioError is fine there).
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "harness.hpp"
#include "scenario.hpp"
#include "sweep_spec.hpp"

namespace {

namespace sw = mrta::sweep;

// Campaigns up to this many points are expanded; larger ones within the
// limit of kMaxPoints are skipped because each takes seconds under the
// sanitizers (the limit itself is still checked: beyond it expand refuses
// before building anything).
constexpr std::size_t kExpandAtMost = 20000;

bool take(std::string_view& line, std::string_view prefix) {
  if (!line.starts_with(prefix)) {
    return false;
  }
  line.remove_prefix(prefix.size());
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> varies;
  std::vector<std::string> zips;
  std::optional<std::string> where;
  std::string_view rest = mrta::fuzz::text_of(data, size);
  while (!rest.empty()) {
    const auto newline = rest.find('\n');
    std::string_view line = rest.substr(0, newline);
    rest = newline == std::string_view::npos ? std::string_view() : rest.substr(newline + 1);
    if (take(line, "--zip ")) {
      zips.emplace_back(line);
    } else if (take(line, "--where ")) {
      where = std::string(line);
    } else {
      take(line, "--vary ");
      varies.emplace_back(line);
    }
  }
  mrta::fuzz::run<sw::SpecError>([&] {
    std::vector<sw::Axis> axes;
    std::vector<std::string> keys;
    std::size_t product = 1;
    bool overflow = false;
    for (const std::string& vary : varies) {
      axes.push_back(sw::parse_vary(vary));
      MRTA_FUZZ_CHECK(!axes.back().key.empty());
      MRTA_FUZZ_CHECK(axes.back().values.size() <= sw::kMaxPoints);
      keys.push_back(axes.back().key);
      overflow = overflow || __builtin_mul_overflow(product, axes.back().values.size(), &product);
    }
    std::optional<sw::Condition> condition;
    if (where) {
      condition = sw::Condition::parse(*where, keys);
    }
    if (!overflow && product > kExpandAtMost && product <= sw::kMaxPoints) {
      return;
    }
    const std::vector<sw::Point> points = sw::expand(axes, zips, condition);
    MRTA_FUZZ_CHECK(!points.empty() && points.size() <= sw::kMaxPoints);
    for (const sw::Point& point : points) {
      MRTA_FUZZ_CHECK(point.assignments.size() == axes.size());
      for (std::size_t i = 0; i < axes.size(); ++i) {
        MRTA_FUZZ_CHECK(point.assignments[i].first == keys[i]);
      }
    }
    mrta::ScenarioOptions options;
    for (const auto& [key, value] : points.front().assignments) {
      options.overrides.push_back(key + "=" + value.toml);
    }
    try {
      mrta::parse_scenario("", "sweep.toml", options);
    } catch (const mrta::ScenarioError&) {
      // A value the scenario refuses: the sweep reports it the same way.
    }
  });
  return 0;
}
