// Scenario files (TOML): defaults of model sections 1-4 and 9, the task
// sets, validation errors with file:line:col and key, and --set overrides.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <sys/stat.h>
#include <unistd.h>

#include "input_file.hpp"
#include "scenario.hpp"
#include "support.hpp"

using namespace mrta;

namespace {

Scenario parse(const std::string& text, std::vector<std::string> overrides = {}) {
  ScenarioOptions options;
  options.overrides = std::move(overrides);
  return parse_scenario(text, "test.toml", options);
}

// The ScenarioError message of parsing `text`, or "no error".
std::string error_of(const std::string& text, std::vector<std::string> overrides = {}) {
  try {
    parse(text, std::move(overrides));
  } catch (const ScenarioError& error) {
    return error.what();
  }
  return "no error";
}

bool contains(const std::string& text, const std::string& fragment) {
  return text.find(fragment) != std::string::npos;
}

}  // namespace

// ------------------------------------------------------------- defaults --

TEST_CASE("scenario: an empty file gives the published baseline (model 1-4, 9)") {
  const Scenario s = parse("");
  CHECK(s.name == "scenario");
  CHECK(s.seed == 1);
  CHECK(s.cycles == 800);
  CHECK(s.warmup == 300);
  REQUIRE(s.robots.size() == 7);
  for (const RobotSpec& r : s.robots) {
    CHECK(r.cpu_capacity == 100);
    CHECK(r.mem_capacity == 100);
  }
  CHECK(s.start_area == 0);  // "all robots start in area 1"
  CHECK(s.n_areas == 3);
  REQUIRE(s.area_probabilities.size() == 3);
  CHECK(s.area_probabilities[0] == doctest::Approx(1.0 / 2.0));
  CHECK(s.area_probabilities[1] == doctest::Approx(1.0 / 3.0));
  CHECK(s.area_probabilities[2] == doctest::Approx(1.0 / 6.0));
  CHECK(s.area_edges.empty());
  CHECK(s.move_period == 10);
  CHECK(s.range_hops == 0);  // "area"
  CHECK(s.transfer_at_deadline);
  CHECK(s.task_set == "balanced");
  CHECK(s.task_types.size() == 22);
  CHECK(s.min_per_cycle == 2);
  CHECK(s.max_per_cycle == 12);
  CHECK(s.execution_time == 4);
  CHECK(s.laxity == 5);
  CHECK_FALSE(s.trace_file.has_value());
  REQUIRE(s.allocators.size() == 1);
  CHECK(s.allocators[0].name == "local");
  CHECK(s.allocators[0].plugin == "local");
  CHECK(s.allocators[0].params.empty());
}

TEST_CASE("scenario: the balanced set is the published table, closed under mirroring") {
  const std::vector<TaskType>& set = balanced_task_set();
  REQUIRE(set.size() == 22);
  const std::vector<std::pair<double, double>> published = {
      {5, 30},  {5, 5},   {10, 15}, {10, 40}, {10, 10}, {15, 10}, {15, 25}, {15, 15},
      {20, 35}, {20, 30}, {20, 20}, {25, 15}, {25, 35}, {25, 25}, {30, 5},  {30, 20},
      {30, 30}, {35, 20}, {35, 25}, {35, 35}, {40, 10}, {40, 40}};
  for (std::size_t i = 0; i < set.size(); ++i) {
    CAPTURE(i);
    CHECK(set[i].id == "T" + std::to_string(i + 1));
    CHECK(set[i].cpu == published[i].first);
    CHECK(set[i].mem == published[i].second);
  }
  // Total CPU equals total memory: the set is balanced overall.
  double cpu = 0;
  double mem = 0;
  for (const TaskType& t : set) {
    cpu += t.cpu;
    mem += t.mem;
  }
  CHECK(cpu == mem);
}

TEST_CASE("scenario: the CPU-heavy set is the published table with T11 = (30, 25)") {
  const std::vector<TaskType>& set = cpu_heavy_task_set();
  REQUIRE(set.size() == 15);
  const std::vector<std::pair<double, double>> published = {
      {5, 5},   {10, 10}, {15, 10}, {15, 15}, {20, 20}, {25, 15}, {25, 25}, {30, 5},
      {30, 20}, {30, 30}, {30, 25}, {35, 25}, {35, 35}, {40, 10}, {40, 40}};
  for (std::size_t i = 0; i < set.size(); ++i) {
    CAPTURE(i);
    CHECK(set[i].id == "T" + std::to_string(i + 1));
    CHECK(set[i].cpu == published[i].first);
    CHECK(set[i].mem == published[i].second);
  }
  CHECK(set[10].id == "T11");
  CHECK(set[10].cpu == 30);
  CHECK(set[10].mem == 25);
  const Scenario s = parse("[tasks]\nset = \"cpu_heavy\"\n");
  CHECK(s.task_set == "cpu_heavy");
  CHECK(s.task_types.size() == 15);
}

TEST_CASE("scenario: every section read back") {
  const Scenario s = parse(R"(
name = "mine"
description = "a test"
seed = 77
cycles = 120
warmup = 20
trace = "t.csv"
allocators = ["local"]
[robots]
count = 4
start_area = 1
[areas]
count = 2
probabilities = [0.25, 0.75]
move_period = 5
edges = [[0, 1]]
[transfer]
range = 2
at_deadline = false
[tasks]
min_per_cycle = 6
max_per_cycle = 34
execution_time = 3
laxity = 0
)");
  CHECK(s.name == "mine");
  CHECK(s.description == "a test");
  CHECK(s.seed == 77);
  CHECK(s.cycles == 120);
  CHECK(s.warmup == 20);
  REQUIRE(s.trace_file.has_value());
  CHECK(s.trace_file->filename() == "t.csv");
  CHECK(s.robots.size() == 4);
  CHECK(s.start_area == 1);
  CHECK(s.n_areas == 2);
  CHECK(s.area_probabilities == std::vector<double>{0.25, 0.75});
  CHECK(s.move_period == 5);
  CHECK(s.area_edges == std::vector<std::pair<int, int>>{{0, 1}});
  CHECK(s.range_hops == 2);
  CHECK_FALSE(s.transfer_at_deadline);
  CHECK(s.min_per_cycle == 6);
  CHECK(s.max_per_cycle == 34);
  CHECK(s.execution_time == 3);
  CHECK(s.laxity == 0);
}

TEST_CASE("scenario: other area counts default to uniform probabilities") {
  const Scenario s = parse("[areas]\ncount = 4\n");
  CHECK(s.area_probabilities == std::vector<double>{0.25, 0.25, 0.25, 0.25});
  CHECK(parse("[transfer]\nrange = \"all\"\n").range_hops == kUnboundedRange);
  CHECK(parse("[transfer]\nrange = \"area\"\n").range_hops == 0);
}

TEST_CASE("scenario: heterogeneous robots from arrays or one value for all") {
  const Scenario s = parse("[robots]\ncount = 3\ncpu = [100, 50, 200.5]\nmem = 80\n");
  REQUIRE(s.robots.size() == 3);
  CHECK(s.robots[0].cpu_capacity == 100);
  CHECK(s.robots[1].cpu_capacity == 50);
  CHECK(s.robots[2].cpu_capacity == 200.5);
  for (const RobotSpec& r : s.robots) {
    CHECK(r.mem_capacity == 80);
  }
  // The integer form is the count.
  CHECK(parse("robots = 20\n").robots.size() == 20);
}

TEST_CASE("scenario: a custom task set of {id, cpu, mem} tables") {
  const Scenario s = parse(R"(
[tasks]
set = [{id = "vision", cpu = 30, mem = 12.5}, {id = "slam", cpu = 7, mem = 45}]
)");
  CHECK(s.task_set == "custom");
  REQUIRE(s.task_types.size() == 2);
  CHECK(s.task_types[0].id == "vision");
  CHECK(s.task_types[0].cpu == 30);
  CHECK(s.task_types[0].mem == 12.5);
  CHECK(s.task_types[1].id == "slam");
  CHECK(s.task_types[1].cpu == 7);
  CHECK(s.task_types[1].mem == 45);
}

TEST_CASE("scenario: allocator tables give plugin, typed parameters and state files") {
  const Scenario s = parse(R"(allocators = ["local", "fast"]
[fast]
plugin = "local"
alpha = 0.5
flag = true
n = 3
mode = "greedy"
load = "w.bin"
save = "out.bin"
)");
  REQUIRE(s.allocators.size() == 2);
  CHECK(s.allocators[0].name == "local");
  CHECK(s.allocators[0].params.empty());
  const AllocatorSpec& fast = s.allocators[1];
  CHECK(fast.name == "fast");
  CHECK(fast.plugin == "local");
  REQUIRE(fast.params.size() == 4);  // plugin, load, save are the host's
  for (const Param& p : fast.params) {
    CAPTURE(p.key);
    CHECK(contains(p.where, "test.toml:"));
    if (p.key == "alpha") {
      CHECK(p.type == Param::Type::Double);
      CHECK(p.as_double == 0.5);
      CHECK(p.where == "test.toml:4:9");
    } else if (p.key == "flag") {
      CHECK(p.type == Param::Type::Bool);
      CHECK(p.as_bool);
    } else if (p.key == "n") {
      CHECK(p.type == Param::Type::Int);
      CHECK(p.as_int == 3);
      CHECK(p.as_double == 3);  // an integer also reads as a double
    } else {
      CHECK(p.key == "mode");
      CHECK(p.type == Param::Type::String);
      CHECK(p.as_string == "greedy");
    }
  }
  REQUIRE(fast.load_state.has_value());
  CHECK(fast.load_state->filename() == "w.bin");
  REQUIRE(fast.save_state.has_value());
  CHECK(fast.save_state->filename() == "out.bin");
}

TEST_CASE("scenario: a table of an unlisted allocator is accepted only if it names a plugin") {
  ScenarioOptions options;
  options.is_allocator = [](std::string_view name) { return name == "dqn"; };
  const Scenario s = parse_scenario("[dqn]\nepsilon = 0.1\n", "test.toml", options);
  CHECK(s.allocators.size() == 1);  // still only the default, local
  CHECK(contains(error_of("[dqn]\nepsilon = 0.1\n"), "unknown table"));
  // Kept, so that the commands check it like a listed one.
  REQUIRE(s.unlisted_allocators.size() == 1);
  CHECK(s.unlisted_allocators[0].name == "dqn");
  CHECK(s.unlisted_allocators[0].plugin == "dqn");
  REQUIRE(s.unlisted_allocators[0].params.size() == 1);
  CHECK(s.unlisted_allocators[0].params[0].key == "epsilon");
  CHECK(s.unlisted_allocators[0].params[0].where == "test.toml:2:11");
}

TEST_CASE("scenario: a table left out of `allocators` is kept as an unlisted allocator") {
  // As after --allocators local: the listed table is no longer listed.
  const Scenario s =
      parse("allocators = [\"local\", \"fast\"]\n[fast]\nplugin = \"local\"\nspeed = 2\n",
            {"allocators=[\"local\"]"});
  REQUIRE(s.allocators.size() == 1);
  REQUIRE(s.unlisted_allocators.size() == 1);
  const AllocatorSpec& fast = s.unlisted_allocators[0];
  CHECK(fast.name == "fast");
  CHECK(fast.plugin == "local");
  CHECK(fast.where == "test.toml:3:10");
  REQUIRE(fast.params.size() == 1);
  CHECK(fast.params[0].where == "test.toml:4:9");
  // Listed tables are not repeated as unlisted ones.
  CHECK(parse("allocators = [\"local\", \"fast\"]\n[fast]\nplugin = \"local\"\n")
            .unlisted_allocators.empty());
}

TEST_CASE("scenario: an allocator named like a scenario key or section is refused") {
  // Its table would be that section (or a plain value): `allocators =
  // ["allocators"]` used to crash on the array taken for a table.
  for (const std::string& key : scenario_keys()) {
    CAPTURE(key);
    const std::string text = "cycles = 10\nwarmup = 1\nallocators = [\"local\", \"" + key + "\"]\n";
    CHECK(error_of(text) == "test.toml:3:24: allocators: '" + key +
                                "' is a key of the scenario, not an allocator name");
    CHECK(error_of("", {"allocators=[\"" + key + "\"]"}) ==
          "--set: allocators: '" + key + "' is a key of the scenario, not an allocator name");
  }
  CHECK(error_of("allocators = [\"allocators\"]\n") ==
        "test.toml:1:15: allocators: 'allocators' is a key of the scenario, not an allocator name");
}

TEST_CASE("scenario: names that would leave results/ or break result files are refused") {
  // `name` is the default result directory results/<name>.
  const std::vector<std::pair<std::string, std::string>> names = {
      {"\"../x\"", "'../x' contains a path separator"},
      {"\"a/b\"", "'a/b' contains a path separator"},
      {"'a\\b'", "'a\\b' contains a path separator"},
      {"\"..\"", "'..' is not a directory name"},
      {"\".\"", "'.' is not a directory name"},
      {"\"\"", "'' is empty"},
      {"\"a\\rb\"", "'a\\x0Db' contains a control character (U+000D)"},
      {"\"tab\\there\"", "'tab\\x09here' contains a control character (U+0009)"},
      {"\"del\\u007F\"", "'del\\x7F' contains a control character (U+007F)"},
  };
  for (const auto& [value, message] : names) {
    CAPTURE(value);
    CHECK(error_of("name = " + value + "\n") == "test.toml:1:8: name: " + message);
  }
  CHECK(parse("name = \"baseline-2 (\u00e9t\u00e9)\"\n").name == "baseline-2 (\u00e9t\u00e9)");
  // Not valid UTF-8 (possible through --set, whose bare text is no TOML).
  CHECK(error_of("", {"name=bad\xff"}) == "--set: name: 'bad\\xFF' is not valid UTF-8");
  CHECK(error_of("", {"name=\xc0\xaf"}) == "--set: name: '\\xC0\\xAF' is not valid UTF-8");
  // Allocator names and task ids: no control characters.
  CHECK(error_of("allocators = [\"lo\\rcal\"]\n") ==
        "test.toml:1:15: allocators: 'lo\\x0Dcal' contains a control character (U+000D)");
  CHECK(error_of("[tasks]\nset = [{id = \"T\\n1\", cpu = 1, mem = 1}]\n") ==
        "test.toml:2:14: tasks.set.id: 'T\\x0A1' contains a control character (U+000A)");
  // A name taken from the file name is checked too.
  const auto dir = std::filesystem::temp_directory_path() /
                   ("mrtasim_test_scenario_name_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto file = dir / "odd\rname.toml";
  std::ofstream(file) << "cycles = 10\nwarmup = 0\n";
  CHECK_THROWS_WITH_AS(
      load_scenario(file),
      (file.string() + ": name: 'odd\\x0Dname' contains a control character (U+000D) (the name "
                       "comes from the file name: set `name`)")
          .c_str(),
      ScenarioError);
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
}

TEST_CASE("scenario: load_scenario names the file and resolves paths next to it") {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("mrtasim_test_scenario_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto file = dir / "exp.toml";
  {
    std::ofstream out(file);
    out << "cycles = 50\nwarmup = 5\ntrace = \"env.csv\"\n";
  }
  const Scenario s = load_scenario(file);
  CHECK(s.name == "exp");  // the file's stem
  CHECK(s.cycles == 50);
  CHECK(s.file == file);
  REQUIRE(s.trace_file.has_value());
  CHECK(*s.trace_file == dir / "env.csv");
  {
    std::ofstream out(file);
    out << "cycles = 50\nwarmup = 50\n";
  }
  CHECK_THROWS_WITH_AS(load_scenario(file),
                       doctest::Contains((file.string() + ":2:10: warmup").c_str()), ScenarioError);
  {
    std::ofstream out(file);
    out << "cycles = [\n";
  }
  CHECK_THROWS_WITH_AS(load_scenario(file), doctest::Contains((file.string() + ":").c_str()),
                       ScenarioError);
  CHECK_THROWS_WITH_AS(load_scenario(dir / "missing.toml"),
                       doctest::Contains("cannot open the scenario file"), ScenarioError);
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
}

TEST_CASE("scenario: a scenario file must be a regular file no larger than 64 MiB") {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("mrtasim_test_scenario_files_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  // A directory used to load as an empty scenario; /dev/zero never ended.
  CHECK_THROWS_WITH_AS(
      load_scenario(dir),
      (dir.string() + ": the scenario file is a directory, not a regular file").c_str(),
      ScenarioError);
  CHECK_THROWS_WITH_AS(load_scenario("/dev/zero"),
                       "/dev/zero: the scenario file is a character device, not a regular file",
                       ScenarioError);
  const auto fifo = dir / "fifo.toml";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  CHECK_THROWS_WITH_AS(
      load_scenario(fifo),
      (fifo.string() + ": the scenario file is a FIFO, not a regular file").c_str(), ScenarioError);
  // A sparse file of 64 MiB + 1 byte is refused before it is read.
  const auto big = dir / "big.toml";
  std::ofstream(big).put('#');
  std::filesystem::resize_file(big, kMaxScenarioBytes + 1);
  CHECK_THROWS_WITH_AS(
      load_scenario(big),
      (big.string() + ": the scenario file is 67108865 bytes, more than the limit of 64 MiB")
          .c_str(),
      ScenarioError);
  // Exactly at the limit is still read (a comment and NUL bytes: a TOML error, not a size one).
  std::filesystem::resize_file(big, kMaxScenarioBytes);
  CHECK_THROWS_WITH_AS(load_scenario(big), doctest::Contains((big.string() + ":1:").c_str()),
                       ScenarioError);
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
}

// --------------------------------------------------------------- errors --

TEST_CASE("scenario: every validation error names test.toml:LINE:COL and the key") {
  struct Case {
    const char* what;
    std::string text;
    std::string location;  // "test.toml:LINE:COL: key"
    std::string message;
  };
  const std::vector<Case> cases = {
      // Syntax errors come from the TOML parser, with its position.
      {"TOML syntax", "cycles = 10\nwarmup = = 3\n", "test.toml:2:", ""},
      // Unknown keys, in every section.
      {"unknown top-level key", "cycles = 10\nwarmup = 1\ncolour = 3\n", "test.toml:3:10: colour",
       "unknown key"},
      {"unknown key in areas", "[areas]\ncolour = 3\n", "test.toml:2:10: areas.colour",
       "unknown key"},
      {"unknown key in robots", "[robots]\ncount = 2\nspeed = 3\n", "test.toml:3:9: robots.speed",
       "unknown key"},
      {"unknown key in transfer", "[transfer]\nlossy = true\n", "test.toml:2:9: transfer.lossy",
       "unknown key"},
      {"unknown key in tasks", "[tasks]\nlaxty = 3\n", "test.toml:2:9: tasks.laxty", "unknown key"},
      {"unknown key in a task type", "[tasks]\nset = [{id = \"a\", cpu = 1, mem = 1, gpus = 2}]\n",
       "test.toml:2:44: tasks.set.gpus", "unknown key"},
      {"unknown top-level table", "cycles = 10\nwarmup = 1\n[auction_x]\nfoo = 1\n",
       "test.toml:3:1: auction_x", "unknown table"},
      // Wrong types.
      {"string for an integer", "cycles = \"many\"\n", "test.toml:1:10: cycles",
       "expected an integer, got a string"},
      {"float for an integer", "[tasks]\nlaxity = 2.5\n", "test.toml:2:10: tasks.laxity",
       "expected an integer, got a float"},
      {"string for a boolean", "[transfer]\nat_deadline = \"yes\"\n",
       "test.toml:2:15: transfer.at_deadline", "expected true or false, got a string"},
      {"number for a name", "name = 5\n", "test.toml:1:8: name", "expected a string"},
      {"integer for a section", "areas = 3\n", "test.toml:1:9: areas",
       "expected a table, got an integer"},
      {"string for robots", "robots = \"many\"\n", "test.toml:1:10: robots",
       "expected a count or a table, got a string"},
      {"string in a number array", "[robots]\ncount = 2\ncpu = [100, \"x\"]\n",
       "test.toml:3:13: robots.cpu", "expected a number, got a string"},
      {"float range", "[transfer]\nrange = 1.5\n", "test.toml:2:9: transfer.range",
       "expected an integer, got a float"},
      {"integer task set", "[tasks]\nset = 5\n", "test.toml:2:7: tasks.set",
       "expected a name or an array of tables, got an integer"},
      {"string allocators", "allocators = \"local\"\n", "test.toml:1:14: allocators",
       "expected an array of names, got a string"},
      {"array parameter", "[local]\nweights = [1, 2]\n", "test.toml:2:11: local.weights",
       "allocator parameters are booleans, numbers or strings, got an array"},
      // Ranges.
      {"robots = 0", "robots = 0\n", "test.toml:1:10: robots", "0 is out of range"},
      {"robots.count = 0", "[robots]\ncount = 0\n", "test.toml:2:9: robots.count",
       "0 is out of range"},
      {"cycles = 0", "cycles = 0\nwarmup = 0\n", "test.toml:1:10: cycles", "0 is out of range"},
      {"negative seed", "seed = -1\n", "test.toml:1:8: seed", "-1 is out of range"},
      {"zero capacity", "[robots]\ncpu = 0\n", "test.toml:2:7: robots.cpu",
       "capacities must be > 0"},
      {"zero areas", "[areas]\ncount = 0\n", "test.toml:2:9: areas.count", "0 is out of range"},
      {"negative laxity", "[tasks]\nlaxity = -1\n", "test.toml:2:10: tasks.laxity",
       "-1 is out of range"},
      {"zero execution time", "[tasks]\nexecution_time = 0\n",
       "test.toml:2:18: tasks.execution_time", "0 is out of range"},
      {"negative range", "[transfer]\nrange = -1\n", "test.toml:2:9: transfer.range",
       "-1 is out of range"},
      {"warmup >= cycles", "cycles = 10\nwarmup = 10\n", "test.toml:2:10: warmup",
       "10 must be below cycles (10)"},
      {"max_per_cycle < min_per_cycle", "[tasks]\nmin_per_cycle = 5\nmax_per_cycle = 4\n",
       "test.toml:3:17: tasks.max_per_cycle", "4 is below tasks.min_per_cycle (5)"},
      {"start_area out of range", "[robots]\nstart_area = 3\n", "test.toml:2:14: robots.start_area",
       "3 is out of range (0..2)"},
      // Probabilities and counts.
      {"probabilities not summing to 1", "[areas]\nprobabilities = [0.5, 0.3, 0.1]\n",
       "test.toml:2:17: areas.probabilities", "must sum to 1"},
      {"negative probability", "[areas]\nprobabilities = [1.5, -0.5, 0]\n",
       "test.toml:2:17: areas.probabilities", "probabilities must be >= 0"},
      {"wrong probability count", "[areas]\ncount = 2\nprobabilities = [0.5, 0.3, 0.2]\n",
       "test.toml:3:17: areas.probabilities", "has 3 entries but areas.count is 2"},
      {"wrong capacity count", "[robots]\ncount = 2\ncpu = [100, 100, 100]\n",
       "test.toml:3:7: robots.cpu", "has 3 entries but robots.count is 2"},
      // Areas graph.
      {"edge not a pair", "[areas]\nedges = [[0]]\n", "test.toml:2:10: areas.edges",
       "each edge is a pair"},
      {"edge out of range", "[areas]\nedges = [[0, 1], [1, 3]]\n", "test.toml:2:18: areas.edges",
       "area index out of range (0..2)"},
      {"edges not an array", "[areas]\nedges = 1\n", "test.toml:2:9: areas.edges",
       "expected an array"},
      // Task sets.
      {"unknown task set", "[tasks]\nset = \"heavy\"\n", "test.toml:2:7: tasks.set",
       "unknown task set 'heavy'"},
      {"task larger than every robot", "[robots]\ncpu = 30\n[tasks]\nset = \"balanced\"\n",
       "test.toml:4:7: tasks.set", "task type T18 (35 cpu, 20 mem) is larger than every robot"},
      {"custom task larger than every robot", "[tasks]\nset = [{id = \"X\", cpu = 101, mem = 1}]\n",
       "test.toml:2:7: tasks.set", "task type X (101 cpu, 1 mem) is larger than every robot"},
      {"custom task missing mem", "[tasks]\nset = [{id = \"X\", cpu = 1}]\n",
       "test.toml:2:8: tasks.set.mem", "missing"},
      {"custom task of size 0", "[tasks]\nset = [{id = \"X\", cpu = 0, mem = 1}]\n",
       "test.toml:2:8: tasks.set", "cpu and mem must be > 0"},
      {"empty custom set", "[tasks]\nset = []\n", "test.toml:2:7: tasks.set",
       "needs at least one task type"},
      {"custom task not a table", "[tasks]\nset = [3]\n", "test.toml:2:8: tasks.set",
       "each task type is a table"},
      // Range names.
      {"unknown range string", "[transfer]\nrange = \"near\"\n", "test.toml:2:9: transfer.range",
       "'near' is not \"area\", \"all\" or a hop count"},
      {"unknown evicted choice", "[preemption]\nevicted = \"pause\"\n",
       "test.toml:2:11: preemption.evicted", "'pause' is not \"restart\" or \"resume\""},
      // Allocators.
      {"duplicate allocator", "allocators = [\"local\", \"local\"]\n", "test.toml:1:24: allocators",
       "'local' is listed twice"},
      {"empty allocators", "allocators = []\n", "test.toml:1:14: allocators",
       "needs at least one allocator"},
      {"empty allocator name", "allocators = [\"\"]\n", "test.toml:1:15: allocators",
       "an allocator name is empty"},
      {"non-string allocator", "allocators = [1]\n", "test.toml:1:15: allocators",
       "expected a string, got an integer"},
      {"non-string plugin", "[local]\nplugin = 3\n", "test.toml:2:10: local.plugin",
       "expected a string"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.what);
    const std::string message = error_of(c.text);
    CAPTURE(message);
    CHECK(contains(message, c.location));
    CHECK(contains(message, c.message));
  }
}

TEST_CASE("scenario: a key or table given twice is a clean 'duplicate' error at the key") {
  // toml++ quotes the key from its recording buffer, which garbled quoted
  // keys ('"seseed" ') and pointed at the value.
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"seed = 1\nseed = 2\n", "test.toml:2:1: duplicate key 'seed'"},
      {"seed = 1\n\"seed\" = 2\n", "test.toml:2:1: duplicate key 'seed'"},
      {"\"seed\" = 1\n  'seed'  =  2\n", "test.toml:2:3: duplicate key 'seed'"},
      {"[robots]\ncount = 1\ncount = 2\n", "test.toml:3:1: duplicate key 'count'"},
      {"[dqn]\nx.y = 1\n\"x\" . y = 2\n", "test.toml:3:1: duplicate key 'x.y'"},
      {"\"a b\" = 1\n\"a b\" = 2\n", "test.toml:2:1: duplicate key '\"a b\"'"},
      {"\"\u00e9\" = 1\n\"\u00e9\" = 2\n", "test.toml:2:1: duplicate key '\"\u00e9\"'"},
      // In an inline table, after a string holding a brace.
      {"a = {s = \"{b = 1\", \"b\" = 1, b = 2}\n", "test.toml:1:29: duplicate key 'b'"},
      // Columns count code points, not bytes.
      {"a = {\"\u00e9\" = 1, \"\u00e9\" = 2}\n", "test.toml:1:15: duplicate key '\"\u00e9\"'"},
      {"[tasks]\n[\"tasks\"]\n", "test.toml:2:1: duplicate table [tasks]"},
      {"x = 1\n[x]\n", "test.toml:2:1: [x]: 'x' is already an integer"},
      {"[[x]]\n[x]\n", "test.toml:2:1: [x]: 'x' is already an array"},
  };
  for (const auto& [text, message] : cases) {
    CAPTURE(text);
    CHECK(error_of(text) == message);
  }
}

TEST_CASE("scenario: errors about defaulted keys still name the file and the key") {
  // The key at fault was not written, so there is no line to point at; the
  // message still names the source and the key.
  std::string message = error_of("cycles = 100\n");  // warmup defaults to 300
  CHECK(contains(message, "test.toml"));
  CHECK(contains(message, "warmup: 300 must be below cycles (100)"));
  message = error_of("[robots]\ncpu = 30\n");  // the default balanced set
  CHECK(contains(message, "test.toml"));
  CHECK(contains(message, "tasks.set: task type T18"));
  message = error_of("[tasks]\nmin_per_cycle = 20\n");  // max defaults to 12
  CHECK(contains(message, "tasks.max_per_cycle: 12 is below tasks.min_per_cycle (20)"));
}

TEST_CASE("scenario: a task too big for some robots but not all is accepted") {
  // Model 2: heterogeneous capacities; a type only has to fit one robot.
  const Scenario s = parse("[robots]\ncount = 2\ncpu = [30, 100]\n");
  CHECK(s.task_types.size() == 22);
}

// ------------------------------------------------------ --set overrides --

TEST_CASE("scenario: --set overrides values, parses TOML values, and takes bare strings") {
  const std::string file = "cycles = 100\nwarmup = 10\n[transfer]\nrange = \"area\"\n";
  const Scenario s = parse(file, {"transfer.range=all", "cycles=200", "seed=9"});
  CHECK(s.range_hops == kUnboundedRange);
  CHECK(s.cycles == 200);  // replaces the file's value
  CHECK(s.seed == 9);
  CHECK(s.warmup == 10);
  // TOML values: an integer, a float, a boolean, an array, a quoted string.
  const Scenario t = parse("", {"transfer.range=2", "areas.probabilities=[0.5, 0.5]",
                                "areas.count=2", "tasks.set=\"cpu_heavy\""});
  CHECK(t.range_hops == 2);
  CHECK(t.n_areas == 2);
  CHECK(t.area_probabilities == std::vector<double>{0.5, 0.5});
  CHECK(t.task_types.size() == 15);
  // A bare word is a string.
  CHECK(parse("", {"tasks.set=cpu_heavy"}).task_set == "cpu_heavy");
  // Later overrides win.
  CHECK(parse("", {"cycles=50", "warmup=0", "cycles=60"}).cycles == 60);
}

TEST_CASE("scenario: --set creates missing tables along the path") {
  // No [transfer] or [robots] table in the file: both are created.
  const Scenario s =
      parse("cycles = 100\nwarmup = 0\n",
            {"transfer.at_deadline=false", "robots.count=3", "robots.cpu=[1e2, 50, 70]"});
  CHECK_FALSE(s.transfer_at_deadline);
  REQUIRE(s.robots.size() == 3);
  CHECK(s.robots[1].cpu_capacity == 50);
  // An allocator parameter through --set.
  const Scenario a = parse("", {"local.alpha=0.25"});
  REQUIRE(a.allocators.size() == 1);
  REQUIRE(a.allocators[0].params.size() == 1);
  CHECK(a.allocators[0].params[0].key == "alpha");
  CHECK(a.allocators[0].params[0].as_double == 0.25);
}

TEST_CASE("scenario: malformed --set assignments are errors naming the assignment") {
  CHECK(contains(error_of("cycles = 100\nwarmup = 0\n", {"cycles.max=3"}),
                 "--set cycles.max=3: 'cycles' is not a table"));
  CHECK(contains(error_of("[robots]\ncount = 2\n", {"robots.count.x=3"}),
                 "--set robots.count.x=3: 'robots.count' is not a table"));
  // Where nothing is in the way, the path is created: robots.count becomes a
  // table, which validation then refuses.
  CHECK(contains(error_of("", {"robots.count.x=3"}),
                 "--set: robots.count: expected an integer, got a table"));
  CHECK(contains(error_of("", {"cycles"}), "--set cycles: expected KEY=VALUE"));
  CHECK(contains(error_of("", {"=3"}), "expected KEY=VALUE"));
  CHECK(contains(error_of("", {"tasks..laxity=3"}), "empty key"));
}

TEST_CASE("scenario: an invalid value given by --set is reported at --set, not in the file") {
  struct Case {
    std::string assignment;
    std::string key_and_message;
  };
  const std::vector<Case> cases = {
      {"robots=0", "robots: 0 is out of range"},
      {"cycles=many", "cycles: expected an integer, got a string"},
      {"transfer.range=near", "transfer.range: 'near' is not"},
      {"transfer.at_deadline=1", "transfer.at_deadline: expected true or false"},
      {"preemption.evicted=1", "preemption.evicted: expected a string"},
      {"areas.probabilities=[0.9, 0.05, 0.01]", "areas.probabilities: must sum to 1"},
      {"tasks.set=heavy", "tasks.set: unknown task set 'heavy'"},
      {"colour=3", "colour: unknown key"},
      {"extra.x=3", "extra: unknown table"},
  };
  // The file has content on its line 1, so a stray "test.toml:1:" would be
  // a wrong location.
  const std::string file = "cycles = 100\nwarmup = 0\n";
  for (const Case& c : cases) {
    CAPTURE(c.assignment);
    const std::string message = error_of(file, {c.assignment});
    CAPTURE(message);
    CHECK(contains(message, "--set: " + c.key_and_message));
    CHECK_FALSE(contains(message, "test.toml:"));
  }
}

TEST_CASE("scenario: an allocator parameter given by --set is located at --set") {
  const Scenario s = parse("", {"local.alpha=0.25", "local.mode=fast"});
  REQUIRE(s.allocators[0].params.size() == 2);
  for (const Param& p : s.allocators[0].params) {
    CAPTURE(p.key);
    CHECK(p.where == "--set");
  }
}

TEST_CASE("scenario: seeds cover the unsigned 64-bit range, big ones as decimal strings") {
  CHECK(parse("seed = 9223372036854775807\n").seed == 9223372036854775807ULL);
  CHECK(parse("seed = \"18446744073709551615\"\n").seed == 18446744073709551615ULL);
  CHECK(parse("seed = \"0\"\n").seed == 0);
  // --set: a number past the TOML range arrives as a bare string.
  CHECK(parse("", {"seed=18446744073709551615"}).seed == 18446744073709551615ULL);
  CHECK(parse("", {"seed=\"9223372036854775808\""}).seed == 9223372036854775808ULL);
  CHECK(error_of("seed = -1\n") == "test.toml:1:8: seed: -1 is out of range (must be >= 0)");
  CHECK(error_of("seed = \"-1\"\n") ==
        "test.toml:1:8: seed: '-1' is not a decimal integer 0..18446744073709551615");
  CHECK(error_of("seed = \"18446744073709551616\"\n") ==
        "test.toml:1:8: seed: '18446744073709551616' is not a decimal integer "
        "0..18446744073709551615");
  CHECK(error_of("seed = \" 1\"\n") ==
        "test.toml:1:8: seed: ' 1' is not a decimal integer 0..18446744073709551615");
  CHECK(error_of("seed = 1.5\n") ==
        "test.toml:1:8: seed: expected an integer or a decimal string, got a float");
  CHECK(error_of("", {"seed=-2"}) == "--set: seed: -2 is out of range (must be >= 0)");
  CHECK(parse_seed("+1") == std::nullopt);
  CHECK(parse_seed("") == std::nullopt);
  CHECK(parse_seed("12a") == std::nullopt);
}

TEST_CASE("scenario: replications default to 1 and must be >= 1") {
  CHECK(parse("").replications == 1);
  CHECK(parse("replications = 30\n").replications == 30);
  CHECK(parse("", {"replications=5"}).replications == 5);
  CHECK(error_of("replications = 0\n") ==
        "test.toml:1:16: replications: 0 is out of range (must be >= 1)");
  CHECK(error_of("replications = 2.5\n") ==
        "test.toml:1:16: replications: expected an integer, got a float");
}

TEST_CASE("scenario: areas.count goes up to 100,000, as many as robots") {
  CHECK(mrta::parse_scenario("[areas]\ncount = 100000\n", "test.toml").n_areas == 100000);
  CHECK_THROWS_WITH_AS(mrta::parse_scenario("[areas]\ncount = 100001\n", "test.toml"),
                       "test.toml:2:9: areas.count: 100001 is out of range (must be 1..100000)",
                       mrta::ScenarioError);
}

// toml++ 3.3's header-only parser executes undefined behaviour on the first
// two (the __builtin_unreachable of its non-ASCII whitespace test, reached
// by code points such as U+038A and U+FEBF where whitespace may stand) and
// aborts on an internal assertion on the third; the compiled library
// mrtasim is pinned to (core/src/base/toml.hpp) refuses all three as syntax
// errors. The inputs are the fuzz corpus files of the same names.
TEST_CASE("scenario: inputs that break toml++'s header-only parser are syntax errors") {
  struct Case {
    const char* file;
    std::size_t size;
    const char* message;
  };
  const Case cases[] = {
      {"toml-ub-2-bytes", 2,
       "test.toml:1:1: Error while parsing root table: expected keys, tables, whitespace or "
       "comments, saw '\xce\x8a'"},
      {"toml-ub-15-bytes", 15, "test.toml:1:9: Error while parsing date: expected '-', saw '1'"},
      {"toml-assert-bracket", 5,
       "test.toml:1:3: Error while parsing key: expected bare key starting character or string "
       "delimiter, saw '='"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.file);
    const std::filesystem::path file =
        std::filesystem::path(MRTASIM_SOURCE_DIR) / "tests/fuzz/corpus/scenario" / c.file;
    std::ifstream in(file, std::ios::binary);
    REQUIRE(in);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    CHECK(text.size() == c.size);
    CHECK(error_of(text) == c.message);
  }
}
