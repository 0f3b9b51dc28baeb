// check_scenario: a Scenario changed after loading is held to the loader's
// rules. Every scenario the loader accepts passes; each field changed to a
// bad value is refused naming the key; and over random values, the check,
// the loader (the same value given with --set) and the documented range
// agree on what is accepted.
#include <doctest/doctest.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "scenario.hpp"

using namespace mrta;

namespace {

const std::filesystem::path kSource = MRTASIM_SOURCE_DIR;

std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  REQUIRE(in);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

Scenario baseline() {
  return load_scenario(kSource / "scenarios" / "baseline.toml");
}

// What check_scenario says about `scenario`: refused or not, the key its
// error's location names and the message.
struct Verdict {
  bool refused = false;
  std::string key;
  std::string message;
};

Verdict verdict_of(const Scenario& scenario) {
  try {
    check_scenario(scenario);
  } catch (const ScenarioError& error) {
    CHECK(error.code() == ErrorCode::BadInput);
    return {true, error.location().key, error.what()};
  }
  return {};
}

bool loader_accepts(const std::vector<std::string>& overrides) {
  ScenarioOptions options;
  options.overrides = overrides;
  try {
    parse_scenario("", "prop.toml", options);
  } catch (const ScenarioError&) {
    return false;
  }
  return true;
}

Param param(std::string key, Param::Type type, std::int64_t as_int = 0, double as_double = 0,
            std::string as_string = "") {
  Param p;
  p.key = std::move(key);
  p.type = type;
  p.as_int = as_int;
  p.as_double = as_double;
  p.as_string = std::move(as_string);
  return p;
}

// The in-tree plugins, as the tool would find them on its search path.
bool in_tree_allocator(std::string_view name) {
  return name == "local" || name == "auction" || name == "pauction" || name == "central" ||
         name == "dqn";
}

}  // namespace

// ------------------------------------------------ what the loader accepts --

TEST_CASE("scenario check: every shipped scenario passes") {
  int checked = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kSource / "scenarios")) {
    if (entry.path().extension() != ".toml") {
      continue;
    }
    CAPTURE(entry.path().filename().string());
    ScenarioOptions options;
    options.is_allocator = in_tree_allocator;
    const Scenario scenario = load_scenario(entry.path(), options);
    CHECK_NOTHROW(check_scenario(scenario));
    ++checked;
  }
  CHECK(checked >= 4);  // baseline, range, scale, imbalance
}

TEST_CASE("scenario check: every fuzz-corpus scenario the loader accepts passes") {
  // The corpus covers every section and key (full.toml) and --set
  // overrides after a `#--set` line (tests/fuzz/scenario.cpp).
  int accepted = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(kSource / "tests" / "fuzz" / "corpus" / "scenario")) {
    CAPTURE(entry.path().filename().string());
    std::string document = read_text(entry.path());
    ScenarioOptions options;
    options.is_allocator = in_tree_allocator;
    const std::string mark = "#--set\n";
    const auto at = document.starts_with(mark) ? 0 : document.find("\n" + mark);
    if (at != std::string::npos) {
      std::string rest = document.substr(at == 0 ? mark.size() : at + 1 + mark.size());
      document.resize(at == 0 ? 0 : at + 1);
      for (std::size_t start = 0; start < rest.size();) {
        const auto newline = std::min(rest.find('\n', start), rest.size());
        options.overrides.push_back(rest.substr(start, newline - start));
        start = newline + 1;
      }
    }
    Scenario scenario;
    try {
      scenario = parse_scenario(document, entry.path().filename().string(), options);
    } catch (const ScenarioError&) {
      continue;  // refused by the loader: nothing to check
    }
    CHECK_NOTHROW(check_scenario(scenario));
    ++accepted;
  }
  CHECK(accepted >= 5);
}

TEST_CASE("scenario check: valid changes to a loaded scenario pass") {
  Scenario s = baseline();
  s.robots.assign(20, RobotSpec{40, 40});  // exactly the largest balanced task
  s.n_areas = 4;
  s.area_probabilities = {0.25, 0.25, 0.25, 0.25};
  s.area_edges = {{0, 1}, {1, 2}, {2, 3}, {3, 3}};
  s.start_area = 3;
  s.range_hops = kUnboundedRange;
  s.move_period = 0;
  s.cycles = 1;
  s.warmup = 0;
  s.min_per_cycle = 0;
  s.max_per_cycle = 0;
  s.laxity = 0;
  s.execution_time = 1;
  s.task_set = "cpu_heavy";
  s.task_types = cpu_heavy_task_set();
  CHECK_NOTHROW(check_scenario(s));
  s.task_set = "custom";
  s.task_types = {{"", 1e-9, 40}};  // the loader takes an empty id too
  s.allocators.resize(1);
  s.allocators[0].params = {param("rate", Param::Type::Int, 3, 3.0),
                            param("mode", Param::Type::String, 0, 0, "fast")};
  CHECK_NOTHROW(check_scenario(s));
}

// -------------------------------------------------- each field refused --

TEST_CASE("scenario check: each field changed to a bad value is refused naming the key") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    std::string key;
    std::function<void(Scenario&)> change;
    std::string what;  // the message after "scenario baseline: KEY: "
  };
  const auto custom = [](Scenario& s, TaskType type) {
    s.task_set = "custom";
    s.task_types = {type};
  };
  const std::vector<Case> cases = {
      {"name", [](Scenario& s) { s.name = ""; }, "'' is empty"},
      {"name", [](Scenario& s) { s.name = ".."; }, "'..' is not a directory name"},
      {"name", [](Scenario& s) { s.name = "a/b"; }, "'a/b' contains a path separator"},
      {"name", [](Scenario& s) { s.name = "a\x01"; },
       "'a\\x01' contains a control character (U+0001)"},
      {"name", [](Scenario& s) { s.name = "a\xff"; }, "'a\\xFF' is not valid UTF-8"},
      {"cycles", [](Scenario& s) { s.cycles = 0; }, "0 is out of range (must be 1..1099511627776)"},
      {"cycles", [](Scenario& s) { s.cycles = (std::int64_t{1} << 40) + 1; },
       "1099511627777 is out of range (must be 1..1099511627776)"},
      {"warmup", [](Scenario& s) { s.warmup = -1; }, "-1 is out of range (must be 0..799)"},
      {"warmup", [](Scenario& s) { s.warmup = 800; }, "800 is out of range (must be 0..799)"},
      {"warmup", [](Scenario& s) { s.cycles = 300; }, "300 is out of range (must be 0..299)"},
      {"replications", [](Scenario& s) { s.replications = 0; }, "0 is out of range (must be >= 1)"},
      {"robots", [](Scenario& s) { s.robots.clear(); }, "0 is out of range (must be 1..100000)"},
      {"robots", [](Scenario& s) { s.robots.resize(100001); },
       "100001 is out of range (must be 1..100000)"},
      {"robots.start_area", [](Scenario& s) { s.start_area = -1; },
       "-1 is out of range (must be 0..1048576)"},
      {"robots.start_area", [](Scenario& s) { s.start_area = 3; },
       "3 is out of range (must be 0..2)"},
      {"robots.cpu[2]", [&](Scenario& s) { s.robots[2].cpu_capacity = nan; },
       "nan is out of range (must be a finite number > 0)"},
      {"robots.cpu[0]", [&](Scenario& s) { s.robots[0].cpu_capacity = inf; },
       "inf is out of range (must be a finite number > 0)"},
      {"robots.mem[6]", [](Scenario& s) { s.robots[6].mem_capacity = 0; },
       "0 is out of range (must be a finite number > 0)"},
      {"robots.mem[1]", [](Scenario& s) { s.robots[1].mem_capacity = -5; },
       "-5 is out of range (must be a finite number > 0)"},
      {"areas.count", [](Scenario& s) { s.n_areas = 0; }, "0 is out of range (must be 1..100000)"},
      {"areas.count",
       [](Scenario& s) {
         s.n_areas = 100001;
         s.area_probabilities.assign(100001, 1.0 / 100001);
       },
       "100001 is out of range (must be 1..100000)"},
      {"areas.probabilities", [](Scenario& s) { s.n_areas = 4; },
       "has 3 entries but areas.count is 4"},
      {"areas.probabilities", [&](Scenario& s) { s.area_probabilities[1] = nan; },
       "probabilities must be finite numbers"},
      {"areas.probabilities",
       [](Scenario& s) {
         s.area_probabilities = {1.5, -0.5, 0};
       },
       "probabilities must be >= 0"},
      {"areas.probabilities",
       [](Scenario& s) {
         s.area_probabilities = {0.5, 0.3, 0.1};
       },
       "must sum to 1, they sum to 0.9"},
      {"areas.move_period", [](Scenario& s) { s.move_period = -1; },
       "-1 is out of range (must be 0..1073741824)"},
      {"areas.edges[1]",
       [](Scenario& s) {
         s.area_edges = {{0, 1}, {1, 3}};
       },
       "[1, 3] is out of range (must be area indices 0..2)"},
      {"areas.edges[0]",
       [](Scenario& s) {
         s.area_edges = {{-1, 0}};
       },
       "[-1, 0] is out of range (must be area indices 0..2)"},
      {"transfer.range", [](Scenario& s) { s.range_hops = -2; },
       "-2 is out of range (must be -1 for \"all\", or 0..1048576)"},
      {"transfer.range", [](Scenario& s) { s.range_hops = (1 << 20) + 1; },
       "1048577 is out of range (must be -1 for \"all\", or 0..1048576)"},
      {"tasks.min_per_cycle", [](Scenario& s) { s.min_per_cycle = -1; },
       "-1 is out of range (must be 0..1048576)"},
      {"tasks.max_per_cycle", [](Scenario& s) { s.max_per_cycle = 1; },
       "1 is out of range (must be 2..1048576)"},
      {"tasks.max_per_cycle", [](Scenario& s) { s.max_per_cycle = (1 << 20) + 1; },
       "1048577 is out of range (must be 2..1048576)"},
      {"tasks.execution_time", [](Scenario& s) { s.execution_time = 0; },
       "0 is out of range (must be 1..1048576)"},
      {"tasks.laxity", [](Scenario& s) { s.laxity = -1; },
       "-1 is out of range (must be 0..1048576)"},
      {"tasks.set", [](Scenario& s) { s.task_set = "mixed"; },
       "'mixed' is not \"balanced\", \"cpu_heavy\" or \"custom\""},
      {"tasks.set", [](Scenario& s) { s.task_set = "cpu_heavy"; },
       "the task types are not the cpu_heavy set (set task_set to \"custom\" for other types)"},
      {"tasks.set", [](Scenario& s) { s.task_types.pop_back(); },
       "the task types are not the balanced set (set task_set to \"custom\" for other types)"},
      {"tasks.set",
       [](Scenario& s) {
         s.task_set = "custom";
         s.task_types.clear();
       },
       "needs at least one task type"},
      {"tasks.set[0].id",
       [&](Scenario& s) {
         custom(s, {"a\tb", 1, 1});
       },
       "'a\\x09b' contains a control character (U+0009)"},
      {"tasks.set[0].cpu",
       [&](Scenario& s) {
         custom(s, {"a", nan, 1});
       },
       "nan is out of range (must be a finite number > 0)"},
      {"tasks.set[0].mem",
       [&](Scenario& s) {
         custom(s, {"a", 1, 0});
       },
       "0 is out of range (must be a finite number > 0)"},
      {"tasks.set",
       [&](Scenario& s) {
         custom(s, {"big", 100.5, 1});
       },
       "task type big (100.5 cpu, 1 mem) is larger than every robot"},
      {"tasks.set",
       [](Scenario& s) {
         s.robots.assign(7, RobotSpec{39, 100});
       },
       "task type T21 (40 cpu, 10 mem) is larger than every robot"},
      {"allocators", [](Scenario& s) { s.allocators.clear(); }, "needs at least one allocator"},
      {"allocators[1]", [](Scenario& s) { s.allocators[1].name = ""; },
       "an allocator name is empty"},
      {"allocators[2]", [](Scenario& s) { s.allocators[2].name = "local"; },
       "'local' is listed twice"},
      {"allocators[0]", [](Scenario& s) { s.allocators[0].name = "tasks"; },
       "'tasks' is a key of the scenario, not an allocator name"},
      {"allocators[0]", [](Scenario& s) { s.allocators[0].name = "a\nb"; },
       "'a\\x0Ab' contains a control character (U+000A)"},
      {"dqn", [](Scenario& s) { s.unlisted_allocators = {s.allocators.back()}; },
       "'dqn' is listed in allocators and unlisted"},
      {"robots",
       [](Scenario& s) {
         s.unlisted_allocators = {AllocatorSpec{}};
         s.unlisted_allocators[0].name = "robots";
       },
       "'robots' is a key of the scenario, not an allocator name"},
      {"x",
       [](Scenario& s) {
         s.unlisted_allocators = {AllocatorSpec{}, AllocatorSpec{}};
         s.unlisted_allocators[0].name = s.unlisted_allocators[1].name = "x";
       },
       "unlisted allocator 'x' is given twice"},
      {"local.plugin",
       [](Scenario& s) { s.allocators[0].params = {param("plugin", Param::Type::String)}; },
       "is read by the host (AllocatorSpec's plugin, load_state, save_state), not a plugin "
       "parameter"},
      {"auction.rate",
       [](Scenario& s) {
         s.allocators[1].params = {param("rate", Param::Type::Int),
                                   param("rate", Param::Type::Double)};
       },
       "is given twice"},
      {"auction.rate",
       [](Scenario& s) { s.allocators[1].params = {param("rate", Param::Type::Int, 5, 3.0)}; },
       "an integer parameter's as_double (3) is not its as_int (5)"},
      {"dqn.bad",
       [](Scenario& s) { s.allocators[4].params = {param("bad", static_cast<Param::Type>(7))}; },
       "has no parameter type (bool, int, double or string)"},
  };
  for (const Case& c : cases) {
    Scenario s = baseline();
    c.change(s);
    const Verdict verdict = verdict_of(s);
    CAPTURE(c.key);
    CAPTURE(c.what);
    REQUIRE(verdict.refused);
    CHECK(verdict.key == c.key);
    if (c.key != "name") {
      CHECK(verdict.message == fmt::format("scenario baseline: {}: {}", c.key, c.what));
    } else {
      CHECK(verdict.message.ends_with(fmt::format(": name: {}", c.what)));
    }
  }
}

// --------------------------------------- random values, three referees --

namespace {

// A numeric key of docs/scenarios.md with its documented range, given the
// defaults of the other keys (cycles 800, warmup 300, 3 areas, 2..12 tasks
// per cycle). The ranges are written here from the documentation, not
// taken from the code under test.
struct IntKey {
  std::string key;       // as given to --set
  std::string doc;       // its row in docs/scenarios.md
  std::int64_t low = 0;  // documented: accepted iff low <= v <= high
  std::int64_t high = 0;
  std::int64_t type_low = 0;  // what the Scenario field can hold
  std::int64_t type_high = 0;
  std::function<void(Scenario&, std::int64_t)> set;
  std::vector<std::string> refused_by;  // the keys a refusal may name
  // One more accepted value outside [low, high] and its TOML text (-1,
  // "all" for transfer.range).
  std::int64_t also_valid = std::numeric_limits<std::int64_t>::min();
  std::string also_valid_toml;
};

constexpr std::int64_t kInt64Max = std::numeric_limits<std::int64_t>::max();
constexpr std::int64_t kInt64Min = std::numeric_limits<std::int64_t>::min();
constexpr std::int64_t kIntMax = std::numeric_limits<int>::max();
constexpr std::int64_t kIntMin = std::numeric_limits<int>::min();

IntKey int_key(std::string key, std::string doc, std::int64_t low, std::int64_t high,
               std::int64_t type_low, std::int64_t type_high,
               std::function<void(Scenario&, std::int64_t)> set,
               std::vector<std::string> also_refused_by = {}) {
  IntKey out;
  out.refused_by = std::move(also_refused_by);
  out.refused_by.push_back(key);
  out.key = std::move(key);
  out.doc = std::move(doc);
  out.low = low;
  out.high = high;
  out.type_low = type_low;
  out.type_high = type_high;
  out.set = std::move(set);
  return out;
}

std::vector<IntKey> int_keys() {
  const auto as_int = [](int Scenario::*field) {
    return [field](Scenario& s, std::int64_t v) { s.*field = static_cast<int>(v); };
  };
  std::vector<IntKey> keys = {
      int_key("cycles", "| `cycles` | integer 1..2^40 |", 301, std::int64_t{1} << 40, kInt64Min,
              kInt64Max, [](Scenario& s, std::int64_t v) { s.cycles = v; }, {"warmup"}),
      int_key("warmup", "| `warmup` | integer, `0 <= warmup < cycles` |", 0, 799, kInt64Min,
              kInt64Max, [](Scenario& s, std::int64_t v) { s.warmup = v; }),
      int_key("replications", "| `replications` | integer >= 1 |", 1, kInt64Max, kInt64Min,
              kInt64Max, [](Scenario& s, std::int64_t v) { s.replications = v; }),
      // A fleet of v robots is allocated: keep v small enough to hold.
      int_key("robots", "| `robots` | integer 1..100000, or table |", 1, 100000, 0, 1000000,
              [](Scenario& s, std::int64_t v) {
                s.robots.assign(static_cast<std::size_t>(v), RobotSpec{});
              }),
      int_key("robots.start_area", "| `robots.start_area` | integer 0..`areas.count` - 1 |", 0, 2,
              kIntMin, kIntMax, as_int(&Scenario::start_area)),
      int_key("areas.count", "| `areas.count` | integer 1..100000 |", 1, 100000, kIntMin, kIntMax,
              [](Scenario& s, std::int64_t v) {
                s.n_areas = static_cast<int>(v);
                // As the loader defaults them; past 10^5 they stay 3, and
                // the count is refused first.
                if (v >= 1 && v <= 100000) {
                  s.area_probabilities.assign(static_cast<std::size_t>(v),
                                              1.0 / static_cast<double>(v));
                }
              }),
      int_key("areas.move_period", "| `areas.move_period` | integer 0..2^30 |", 0, 1 << 30, kIntMin,
              kIntMax, as_int(&Scenario::move_period)),
      int_key("transfer.range",
              "| `transfer.range` | `\"area\"`, `\"all\"`, or integer hops 0..2^20 |", 0, 1 << 20,
              kIntMin, kIntMax, as_int(&Scenario::range_hops)),
      int_key("tasks.min_per_cycle", "| `tasks.min_per_cycle` | integer 0..2^20 |", 0, 12, kIntMin,
              kIntMax, as_int(&Scenario::min_per_cycle), {"tasks.max_per_cycle"}),
      int_key("tasks.max_per_cycle", "| `tasks.max_per_cycle` | integer `min_per_cycle`..2^20 |", 2,
              1 << 20, kIntMin, kIntMax, as_int(&Scenario::max_per_cycle)),
      int_key("tasks.execution_time", "| `tasks.execution_time` | integer 1..2^20 |", 1, 1 << 20,
              kIntMin, kIntMax, as_int(&Scenario::execution_time)),
      int_key("tasks.laxity", "| `tasks.laxity` | integer 0..2^20 |", 0, 1 << 20, kIntMin, kIntMax,
              as_int(&Scenario::laxity)),
  };
  for (IntKey& key : keys) {
    if (key.key == "transfer.range") {
      key.also_valid = kUnboundedRange;
      key.also_valid_toml = "all";
    }
  }
  return keys;
}

std::int64_t draw(std::mt19937_64& rng, std::int64_t low, std::int64_t high) {
  return std::uniform_int_distribution<std::int64_t>(low, high)(rng);
}

// A value inside the documented range, at or just past one of its ends, or
// anywhere the field can hold.
std::int64_t draw_value(std::mt19937_64& rng, const IntKey& key) {
  switch (draw(rng, 0, 3)) {
    case 0:
    case 1: return draw(rng, key.low, key.high);
    case 2: {
      std::vector<std::int64_t> ends = {key.low, key.high};
      if (key.low > key.type_low) {
        ends.push_back(key.low - 1);
      }
      if (key.high < key.type_high) {
        ends.push_back(key.high + 1);
      }
      return ends[static_cast<std::size_t>(
          draw(rng, 0, static_cast<std::int64_t>(ends.size()) - 1))];
    }
    default: return draw(rng, key.type_low, key.type_high);
  }
}

}  // namespace

TEST_CASE("scenario check: the property test's ranges are the documented ones") {
  const std::string docs = read_text(kSource / "docs" / "scenarios.md");
  for (const IntKey& key : int_keys()) {
    CAPTURE(key.key);
    CHECK(docs.find(key.doc) != std::string::npos);
  }
  CHECK(docs.find("| `robots.cpu` | number > 0, or array of `count` numbers |") !=
        std::string::npos);
  CHECK(docs.find("A task type larger than every robot is an error.") != std::string::npos);
}

TEST_CASE("scenario check: random integer values are accepted iff documented, as by the loader") {
  std::mt19937_64 rng(0x5ce7a110);
  const std::vector<IntKey> keys = int_keys();
  const Scenario defaults = parse_scenario("", "prop.toml");
  REQUIRE_NOTHROW(check_scenario(defaults));
  int inside = 0;
  int outside = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const IntKey& key = keys[static_cast<std::size_t>(draw(rng, 0, std::int64_t(keys.size()) - 1))];
    const std::int64_t value = draw_value(rng, key);
    const bool documented = (value >= key.low && value <= key.high) || value == key.also_valid;
    (documented ? inside : outside) += 1;
    CAPTURE(key.key);
    CAPTURE(value);
    Scenario s = defaults;
    key.set(s, value);
    const Verdict verdict = verdict_of(s);
    CHECK(verdict.refused == !documented);
    if (verdict.refused) {
      CHECK(std::find(key.refused_by.begin(), key.refused_by.end(), verdict.key) !=
            key.refused_by.end());
    }
    const std::string text = value == key.also_valid ? key.also_valid_toml : std::to_string(value);
    CHECK(loader_accepts({fmt::format("{}={}", key.key, text)}) == documented);
  }
  // Both sides of every range were tried often enough to mean something.
  CHECK(inside >= 100);
  CHECK(outside >= 50);
}

TEST_CASE("scenario check: random capacities are accepted iff finite and large enough") {
  std::mt19937_64 rng(0xca9ac17e);
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<double> special = {std::numeric_limits<double>::quiet_NaN(),
                                       inf,
                                       -inf,
                                       0.0,
                                       -0.0,
                                       -1.0,
                                       std::numeric_limits<double>::denorm_min(),
                                       39.999999,
                                       40.0,
                                       std::numeric_limits<double>::max()};
  const Scenario defaults = parse_scenario("", "prop.toml");
  int inside = 0;
  for (int trial = 0; trial < 120; ++trial) {
    const bool cpu = draw(rng, 0, 1) == 0;
    double value = 0;
    switch (draw(rng, 0, 2)) {
      case 0:
        value = special[static_cast<std::size_t>(
            draw(rng, 0, static_cast<std::int64_t>(special.size()) - 1))];
        break;
      case 1: value = std::uniform_real_distribution<double>(-50, 150)(rng); break;
      default: value = std::ldexp(1.0, static_cast<int>(draw(rng, -60, 60))); break;
    }
    // docs/scenarios.md: a number > 0 (finite: TOML's nan and inf are no
    // capacity), and no task type larger than every robot; the balanced
    // set's largest demand is 40 cpu and 40 mem (model section 4).
    const bool documented = std::isfinite(value) && value > 0 && value >= 40;
    inside += documented ? 1 : 0;
    CAPTURE(cpu);
    CAPTURE(value);
    Scenario s = defaults;
    for (RobotSpec& robot : s.robots) {
      (cpu ? robot.cpu_capacity : robot.mem_capacity) = value;
    }
    const Verdict verdict = verdict_of(s);
    CHECK(verdict.refused == !documented);
    if (verdict.refused) {
      CHECK(
          (verdict.key == "tasks.set" || verdict.key == (cpu ? "robots.cpu[0]" : "robots.mem[0]")));
    }
    CHECK(loader_accepts({fmt::format("robots.{}={}", cpu ? "cpu" : "mem", value)}) == documented);
  }
  CHECK(inside >= 20);
}
