// Workload files (docs/scenarios.md, "Workload files"; docs/model.md,
// "Tasks from a workload file"): the column map, the unit conversions with
// hand-worked values, every bad row's message, the robot stream, and runs
// on random workloads with the model's laws checked.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <mrta/engine.hpp>

#include "memory_estimate.hpp"
#include "random.hpp"
#include "support.hpp"
#include "workload.hpp"

using namespace mrta;

namespace {

// A directory removed with the object, holding the scenario and its CSV.
class TempDir {
 public:
  TempDir() {
    static int counter = 0;
    dir_ =
        std::filesystem::temp_directory_path() /
        ("mrtasim_test_workload_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::create_directories(dir_);
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::filesystem::path write(const std::string& name, const std::string& text) const {
    std::ofstream out(dir_ / name, std::ios::binary);
    out << text;
    return dir_ / name;
  }
  [[nodiscard]] const std::filesystem::path& path() const { return dir_; }

 private:
  std::filesystem::path dir_;
};

// Two robots of 100/100, 10 cycles, no moves.
const std::string kFleet = R"(
cycles = 10
warmup = 0
robots = 2
[areas]
count = 1
move_period = 0
)";

// Loads `toml` (its [workload] naming tasks.csv) beside `csv` and reads the
// workload.
std::shared_ptr<const WorkloadTasks> read(const std::string& toml, const std::string& csv,
                                          Scenario* loaded = nullptr) {
  TempDir dir;
  dir.write("tasks.csv", csv);
  const Scenario scenario = load_scenario(dir.write("s.toml", toml));
  if (loaded != nullptr) {
    *loaded = scenario;
  }
  return read_workload(scenario);
}

// The message a bad workload file gives.
std::string row_error(const std::string& toml, const std::string& csv) {
  try {
    read(toml, csv);
  } catch (const ScenarioError& error) {
    // The directory differs per call: keep the file name and what follows.
    const std::string message = error.what();
    const auto at = message.find("tasks.csv");
    return at == std::string::npos ? message : message.substr(at);
  }
  return "(no error)";
}

std::string key_error(const std::string& toml) {
  try {
    (void)parse_scenario(toml, "s.toml");
  } catch (const Error& error) {
    return error.what();
  }
  return "(no error)";
}

const std::string kPlain = kFleet + "[workload]\nfile = \"tasks.csv\"\n";
const std::string kHeader = "arrival,cpu,mem,duration,priority\n";

}  // namespace

// ---------------------------------------------------------- column map --

TEST_CASE("workload: the column map finds renamed columns in any order and ignores the others") {
  const std::string toml = kFleet + R"(
[workload]
file = "tasks.csv"
[workload.columns]
arrival = "t"
cpu = "c"
mem = "m"
duration = "d"
priority = "p"
robot = "machine"
type = "kind"
)";
  const auto tasks = read(toml,
                          "# a comment before the header\n"
                          "p,extra,d,m,c,t,kind,machine\n"
                          "1,x,4,20,10,0,batch,1\n"
                          "\n"
                          "3,y,2,5,30,2,\"web, front\",0\n"
                          "2,z,1,7.5,12.5,2,batch,1\n");
  REQUIRE(tasks->tasks.size() == 3);
  CHECK(tasks->rows == 3);
  CHECK(tasks->types == std::vector<std::string>{"batch", "web, front"});
  const WorkloadTask& a = tasks->tasks[0];
  CHECK(a.cycle == 0);
  CHECK(a.cpu == 10);
  CHECK(a.mem == 20);
  CHECK(a.execution_time == 4);
  CHECK(a.priority == 1);
  CHECK(a.robot == 1);
  CHECK(a.type == 0);
  const WorkloadTask& b = tasks->tasks[1];
  CHECK(b.cycle == 2);
  CHECK(b.cpu == 30);
  CHECK(b.mem == 5);
  CHECK(b.priority == 3);
  CHECK(b.robot == 0);
  CHECK(b.type == 1);
  CHECK(tasks->tasks[2].cpu == 12.5);
  CHECK(tasks->tasks[2].mem == 7.5);
  CHECK(tasks->tasks[2].type == 0);
}

TEST_CASE("workload: the default columns, without robot and type columns") {
  const auto tasks = read(kPlain, kHeader + "0,10,10,1,2\n5,20,30,3,3\n");
  REQUIRE(tasks->tasks.size() == 2);
  CHECK(tasks->types == std::vector<std::string>{"task"});
  CHECK(tasks->tasks[0].robot == -1);
  CHECK(tasks->tasks[1].cycle == 5);
  CHECK(tasks->tasks[1].execution_time == 3);
}

// ---------------------------------------------------- unit conversions --

TEST_CASE("workload: arrival cycles, hand-worked") {
  WorkloadSpec spec;
  spec.arrival_unit = 1000000;  // microseconds, a cycle a second
  CHECK(arrival_cycle(0, spec) == 0);
  CHECK(arrival_cycle(999999, spec) == 0);   // 0.999999 s: still cycle 0 (floor)
  CHECK(arrival_cycle(1000000, spec) == 1);  // exactly 1 s
  CHECK(arrival_cycle(2500000, spec) == 2);  // 2.5 s
  spec.arrival_offset = 600000000;           // the trace's 600 s start
  CHECK(arrival_cycle(600000000, spec) == 0);
  CHECK(arrival_cycle(603700000, spec) == 3);
  CHECK(arrival_cycle(599000000, spec) == -1);  // before the start: refused by the reader
  WorkloadSpec tenths;
  tenths.arrival_unit = 0.1;
  // 0.3 / 0.1 is 2.9999999999999996 in binary: snapped to 3, not floored to 2.
  CHECK(arrival_cycle(0.3, tenths) == 3);
  CHECK(arrival_cycle(0.25, tenths) == 2);
}

TEST_CASE("workload: execution cycles by each rounding rule, at least 1") {
  WorkloadSpec spec;
  spec.duration_unit = 1000;  // milliseconds
  struct Case {
    double duration;
    double ceil, round, floor;
  };
  // duration / 1000:     2.1   -> 3, 2, 2;   2.5 -> 3, 3, 2;  2.0 -> 2, 2, 2;
  // 0.2 -> 1, 1 (0 raised), 1 (0 raised);     0 -> 1, 1, 1;    2.9999 -> 3, 3, 2.
  const std::vector<Case> cases = {{2100, 3, 2, 2}, {2500, 3, 3, 2}, {2000, 2, 2, 2},
                                   {200, 1, 1, 1},  {0, 1, 1, 1},    {2999.9, 3, 3, 2},
                                   {600, 1, 1, 1}};
  for (const Case& c : cases) {
    CAPTURE(c.duration);
    spec.duration_rounding = "ceil";
    CHECK(execution_cycles(c.duration, spec) == c.ceil);
    spec.duration_rounding = "round";
    CHECK(execution_cycles(c.duration, spec) == c.round);
    spec.duration_rounding = "floor";
    CHECK(execution_cycles(c.duration, spec) == c.floor);
  }
  WorkloadSpec tenths;
  tenths.duration_unit = 0.1;
  tenths.duration_rounding = "ceil";
  CHECK(execution_cycles(0.3, tenths) == 3);  // not 4: 0.3 / 0.1 is snapped to 3
}

TEST_CASE("workload: a file converted with units, scales and a priority map") {
  const std::string toml = kFleet + R"(
[workload]
file = "tasks.csv"
arrival_offset = 600000000
arrival_unit = 1000000
duration_unit = 1000000
duration_rounding = "round"
cpu_scale = 400
mem_scale = 200
[workload.priorities]
1 = [9, 11]
2 = [2, 8]
3 = [0, 1]
)";
  const auto good = read(toml, kHeader +
                                   "600000000,0.025,0.1,4400000,9\n"   // cycle 0, 4.4 s -> 4
                                   "601999999,0.0625,0.5,4500000,0\n"  // cycle 1, 4.5 s -> 5
                                   "603000000,0.25,0.05,100000,5\n"    // cycle 3, 0.1 s -> 1
                                   "609999999,0.1,0.1,1000000,11\n");  // cycle 9
  REQUIRE(good->tasks.size() == 4);
  const auto& t = good->tasks;
  CHECK(t[0].cycle == 0);
  CHECK(t[0].cpu == 10);  // 0.025 x 400
  CHECK(t[0].mem == 20);  // 0.1 x 200
  CHECK(t[0].execution_time == 4);
  CHECK(t[0].priority == 1);
  CHECK(t[1].cycle == 1);
  CHECK(t[1].cpu == 25);
  CHECK(t[1].mem == 100);
  CHECK(t[1].execution_time == 5);  // 4.5 rounds half up
  CHECK(t[1].priority == 3);
  CHECK(t[2].cycle == 3);
  CHECK(t[2].cpu == 100);
  CHECK(t[2].execution_time == 1);  // 0.1 rounds to 0, raised to 1
  CHECK(t[2].priority == 2);
  CHECK(t[3].cycle == 9);
  CHECK(t[3].priority == 1);
}

TEST_CASE("workload: the example row of docs/scenarios.md") {
  const std::string toml = kFleet + R"(
[workload]
file = "tasks.csv"
arrival_unit = 1000000
duration_unit = 1000000
duration_rounding = "ceil"
cpu_scale = 400
mem_scale = 400
[workload.priorities]
1 = [9, 11]
2 = [2, 8]
3 = [0, 1]
)";
  const auto tasks = read(toml, kHeader + "2500000,0.025,0.0625,4100000,10\n");
  REQUIRE(tasks->tasks.size() == 1);
  const WorkloadTask& task = tasks->tasks[0];
  CHECK(task.cycle == 2);
  CHECK(task.cpu == 10);
  CHECK(task.mem == 25);
  CHECK(task.execution_time == 5);
  CHECK(task.priority == 1);
}

TEST_CASE("workload: rows at or after the scenario's cycles are checked, then ignored") {
  // cycles = 10: arrivals 9 (kept), 10 and 25 (ignored).
  const auto tasks = read(kPlain, kHeader + "9,10,10,1,1\n10,10,10,1,1\n25,10,10,1,1\n");
  CHECK(tasks->rows == 3);
  CHECK(tasks->beyond == 2);
  REQUIRE(tasks->tasks.size() == 1);
  CHECK(tasks->tasks[0].cycle == 9);
  // Beyond the run, a bad row is refused all the same.
  CHECK(row_error(kPlain, kHeader + "9,10,10,1,1\n25,-1,10,1,1\n") ==
        "tasks.csv:3: column cpu (workload.columns.cpu): -1 is negative");
}

// -------------------------------------------------------- bad rows --

TEST_CASE("workload: each bad row names the file, the line and the column") {
  const std::string renamed = kFleet + R"(
[workload]
file = "tasks.csv"
[workload.priorities]
1 = [9, 11]
2 = [2, 8]
3 = [0, 1]
[workload.columns]
robot = "machine"
)";
  const std::string robots = "arrival,cpu,mem,duration,priority,machine\n";
  struct Case {
    std::string what;
    std::string toml, csv, message;
  };
  const std::vector<Case> cases = {
      {"missing column", kPlain, "arrival,cpu,memory,duration,priority\n0,1,1,1,1\n",
       "tasks.csv:1: column mem (workload.columns.mem): not in the header row"},
      {"column twice", kPlain, "arrival,cpu,mem,cpu,duration,priority\n",
       "tasks.csv:1: column cpu (workload.columns.cpu): the header names this column twice"},
      {"non-number", kPlain, kHeader + "0,1,1,1,1\n1,ten,1,1,1\n",
       "tasks.csv:3: column cpu (workload.columns.cpu): 'ten' is not a number"},
      {"empty", kPlain, kHeader + "0,1,,1,1\n",
       "tasks.csv:2: column mem (workload.columns.mem): is empty (a number is needed)"},
      {"infinite", kPlain, kHeader + "0,1,1,inf,1\n",
       "tasks.csv:2: column duration (workload.columns.duration): 'inf' is not a finite number"},
      {"negative cpu", kPlain, kHeader + "0,-5,1,1,1\n",
       "tasks.csv:2: column cpu (workload.columns.cpu): -5 is negative"},
      {"zero mem", kPlain, kHeader + "0,5,0,1,1\n",
       "tasks.csv:2: column mem (workload.columns.mem): 0 is 0 after scaling (a task needs a need "
       "> 0)"},
      {"negative duration", kPlain, kHeader + "0,5,5,-2,1\n",
       "tasks.csv:2: column duration (workload.columns.duration): -2 is negative"},
      {"negative arrival", kPlain, kHeader + "-1,5,5,2,1\n",
       "tasks.csv:2: column arrival (workload.columns.arrival): -1 is before cycle 0 (arrival - "
       "workload.arrival_offset < 0)"},
      {"unsorted", kPlain, kHeader + "3,5,5,2,1\n# between\n2,5,5,2,1\n",
       "tasks.csv:4: column arrival (workload.columns.arrival): 2 is before the arrival of line 2 "
       "(3): the rows must be sorted by arrival"},
      {"priority without a map", kPlain, kHeader + "0,5,5,2,4\n",
       "tasks.csv:2: column priority (workload.columns.priority): 4 is not 1, 2 or 3 "
       "(workload.priorities maps another scale)"},
      {"priority outside the map", renamed, robots + "0,5,5,2,12,0\n",
       "tasks.csv:2: column priority (workload.columns.priority): 12 is outside "
       "workload.priorities (1 = [9, 11], 2 = [2, 8], 3 = [0, 1])"},
      {"priority in a gap of the map", renamed, robots + "0,5,5,2,8.5,0\n",
       "tasks.csv:2: column priority (workload.columns.priority): 8.5 is outside "
       "workload.priorities (1 = [9, 11], 2 = [2, 8], 3 = [0, 1])"},
      {"robot out of range", renamed, robots + "0,5,5,2,9,2\n",
       "tasks.csv:2: column machine (workload.columns.robot): 2 is not a robot (0..1)"},
      {"robot not an integer", renamed, robots + "0,5,5,2,9,0.5\n",
       "tasks.csv:2: column machine (workload.columns.robot): 0.5 is not a robot (0..1)"},
      {"too large", kPlain, kHeader + "0,101,5,2,1\n",
       "tasks.csv:2: column cpu (workload.columns.cpu): the task (101 cpu, 5 mem after scaling; "
       "column mem holds its mem) is larger than every robot"},
      {"too long", kPlain, kHeader + "0,1,1,1048577,1\n",
       "tasks.csv:2: column duration (workload.columns.duration): 1048577 is 1048577 execution "
       "cycles, more than 1048576"},
      {"field count", kPlain, kHeader + "0,1,1,1,1,1\n",
       "tasks.csv:2: expected 5 fields as in the header row, found 6"},
      {"open quote", kPlain, kHeader + "0,\"1,1,1,1\n",
       "tasks.csv:2: a quoted field is not closed, or has text after its closing quote"},
      {"no header", kPlain, "# only a comment\n",
       "tasks.csv:1: no header row before the end of the file (the first line that is not blank "
       "or a # comment names the columns)"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.what);
    CHECK(row_error(c.toml, c.csv) == c.message);
  }
}

TEST_CASE("workload: a bad row is refused before anything runs, as bad input") {
  TempDir dir;
  dir.write("tasks.csv", kHeader + "0,1,1,1,1\n1,x,1,1,1\n");
  const Scenario scenario = load_scenario(dir.write("s.toml", kPlain));
  const PluginRegistry plugins;
  try {
    const Experiment experiment(scenario, plugins);
    FAIL("the experiment accepted a bad workload row");
  } catch (const Error& error) {
    CHECK(error.code() == ErrorCode::BadInput);
    CHECK(std::string(error.what()).find("tasks.csv:3: column cpu") != std::string::npos);
    CHECK(error.location().line == 3);
    CHECK(error.location().key == "workload.columns.cpu");
  }
}

// --------------------------------------------------------------- keys --

TEST_CASE("workload: bad keys name the file, line, column and key") {
  CHECK(key_error(kFleet + "[workload]\ncpu_scale = 2\n") ==
        "s.toml:8:1: workload.file: missing (the workload's CSV file)");
  CHECK(key_error(kFleet + "[workload]\nfile = \"t.csv\"\nspeed = 2\n") ==
        "s.toml:10:9: workload.speed: unknown key");
  CHECK(key_error(kFleet + "[workload]\nfile = \"t.csv\"\ncpu_scale = 0\n") ==
        "s.toml:10:13: workload.cpu_scale: 0 is out of range (must be a finite number > 0)");
  CHECK(key_error(kFleet + "[workload]\nfile = \"t.csv\"\narrival_unit = -1.5\n") ==
        "s.toml:10:16: workload.arrival_unit: -1.5 is out of range (must be a finite number > 0)");
  CHECK(key_error(kFleet + "[workload]\nfile = \"t.csv\"\nduration_rounding = \"up\"\n") ==
        "s.toml:10:21: workload.duration_rounding: 'up' is not \"ceil\", \"round\" or \"floor\"");
  CHECK(key_error("trace = \"x.csv\"\n" + kFleet + "[workload]\nfile = \"t.csv\"\n") ==
        "s.toml:10:8: workload.file: cannot be used with `trace` (a trace file already holds the "
        "tasks and the moves)");
  CHECK(
      key_error(kFleet + "[workload]\nfile = \"t.csv\"\n[workload.columns]\ncpu = \"arrival\"\n") ==
      "s.toml:11:7: workload.columns.cpu: 'arrival' is already the arrival column");
  CHECK(key_error(kFleet + "[workload]\nfile = \"t.csv\"\n[workload.columns]\nrobot = \"\"\n") ==
        "s.toml:11:9: workload.columns.robot: the column name is empty");
  CHECK(key_error(kFleet + "[workload]\nfile = \"t.csv\"\n[workload.priorities]\n1 = [5, 9]\n"
                           "2 = [0, 5]\n") ==
        "s.toml:12:5: workload.priorities.2: [0, 5] overlaps [5, 9] of priority 1");
  CHECK(key_error(kFleet + "[workload]\nfile = \"t.csv\"\n[workload.priorities]\n4 = [5, 9]\n") ==
        "s.toml:11:5: workload.priorities.4: unknown key (the priorities are 1, 2 and 3)");
  CHECK(key_error(kFleet + "[workload]\nfile = \"t.csv\"\n[workload.priorities]\n1 = [9, 5]\n") ==
        "s.toml:11:5: workload.priorities.1: [9, 5] is not a range of finite numbers, low <= high");
  CHECK(
      key_error(kFleet + "[workload]\nfile = \"t.csv\"\n[workload.priorities]\n1 = [1, 2, 3]\n") ==
      "s.toml:11:5: workload.priorities.1: expected [low, high], got 3 numbers");
}

TEST_CASE("workload: a changed spec is checked again, naming the scenario and key") {
  Scenario scenario = parse_scenario(kFleet + "[workload]\nfile = \"t.csv\"\n", "s.toml");
  scenario.workload.mem_scale = std::nan("");
  try {
    check_scenario(scenario);
    FAIL("check_scenario accepted a nan scale");
  } catch (const ScenarioError& error) {
    CHECK(
        std::string(error.what()) ==
        "scenario scenario: workload.mem_scale: nan is out of range (must be a finite number > 0)");
  }
  scenario.workload.mem_scale = 1;
  scenario.workload.priorities = {{0, 1, 3}, {1, 2, 2}};
  CHECK_THROWS_WITH(
      check_scenario(scenario),
      "scenario scenario: workload.priorities.2: [1, 2] overlaps [0, 1] of priority 3");
}

// ------------------------------------------------------ the environment --

TEST_CASE(
    "workload: robots come from the workload stream, moves and orders stay the "
    "environment's") {
  TempDir dir;
  dir.write("tasks.csv", kHeader + "0,10,10,1,1\n0,20,20,2,2\n3,30,30,3,3\n7,5,5,1,1\n");
  const std::string toml = R"(
seed = 42
cycles = 10
warmup = 0
robots = 5
[areas]
count = 3
move_period = 2
[workload]
file = "tasks.csv"
)";
  const Scenario scenario = load_scenario(dir.write("s.toml", toml));
  const Trace trace = generate_trace(scenario, 42);
  // The robots, in file order, from derive_seed(seed, "workload").
  Random stream(derive_seed(42, "workload"));
  std::vector<int> robots;
  for (int i = 0; i < 4; ++i) {
    robots.push_back(static_cast<int>(stream.below(5)));
  }
  CHECK(trace.arrivals[0].size() == 2);
  CHECK(trace.arrivals[3].size() == 1);
  CHECK(trace.arrivals[7].size() == 1);
  CHECK(trace.arrivals[0][0].robot == robots[0]);
  CHECK(trace.arrivals[0][1].robot == robots[1]);
  CHECK(trace.arrivals[3][0].robot == robots[2]);
  CHECK(trace.arrivals[7][0].robot == robots[3]);
  CHECK(trace.arrivals[3][0].cpu == 30);
  CHECK(trace.arrivals[3][0].execution_time == 3);
  CHECK(trace.type_name(trace.arrivals[3][0]) == "task");
  // Moves and orders: what the generator draws for a scenario without
  // arrivals, whatever the tasks.* keys say.
  Scenario none = parse_scenario(toml, "none.toml");
  none.workload = {};
  none.min_per_cycle = 0;
  none.max_per_cycle = 0;
  const Trace drawn = generate_trace(none, 42);
  CHECK(trace.moves == drawn.moves);
  CHECK(trace.order == drawn.order);
  // Another replication's seed draws other orders (and robots).
  const Trace other = generate_trace(scenario, 43);
  CHECK(other.order != trace.order);
}

TEST_CASE("workload: a robot column places every task where it says") {
  TempDir dir;
  dir.write("tasks.csv", "arrival,cpu,mem,duration,priority,r\n0,10,10,1,1,1\n0,10,10,1,1,0\n");
  const Scenario scenario =
      load_scenario(dir.write("s.toml", kFleet + "[workload]\nfile = \"tasks.csv\"\n"
                                                 "[workload.columns]\nrobot = \"r\"\n"));
  const Trace trace = generate_trace(scenario, 1);
  REQUIRE(trace.arrivals[0].size() == 2);
  CHECK(trace.arrivals[0][0].robot == 1);
  CHECK(trace.arrivals[0][1].robot == 0);
}

TEST_CASE("workload: its trace written and read back runs the same as the workload") {
  TempDir dir;
  std::ostringstream csv;
  csv << kHeader;
  for (int i = 0; i < 60; ++i) {
    csv << i / 3 << "," << 10 + (i * 7) % 31 << "," << 5 + (i * 11) % 29 << "," << 1 + i % 5 << ","
        << 1 + i % 3 << "\n";
  }
  dir.write("tasks.csv", csv.str());
  const std::string toml = R"(
seed = 3
cycles = 25
warmup = 5
robots = 3
[workload]
file = "tasks.csv"
)";
  Scenario scenario = load_scenario(dir.write("s.toml", toml));
  attach_workload(scenario);
  const Trace trace = generate_trace(scenario, scenario.seed);
  {
    std::ofstream out(dir.path() / "trace.csv");
    write_trace(trace, out);
  }
  Scenario replay = parse_scenario(toml, "replay.toml");
  replay.workload = {};
  replay.trace_file = dir.path() / "trace.csv";
  const Trace back = read_trace(*replay.trace_file, replay);
  for (const char* allocator : {"local", "auction"}) {
    CAPTURE(allocator);
    AllocatorSpec spec;
    spec.name = allocator;
    spec.plugin = allocator;
    const PreparedAllocator prepared = prepare_allocator(spec);
    RunOptions options;
    options.check_invariants = true;
    options.timing = false;
    const AllocatorResult drawn =
        simulate_generated(scenario, scenario.seed, prepared, scenario.seed, options);
    const AllocatorResult held = simulate(replay, back, prepared, scenario.seed, options);
    CHECK(drawn.summary.arrived == 60);
    CHECK(drawn.cycles == held.cycles);
    CHECK(drawn.summary.completed == held.summary.completed);
  }
}

TEST_CASE(
    "workload: with GPUs, a task's needs come from its type name, not an index into tasks.set") {
  // A workload's type column names the scenario's types: "dnn" gets dnn's
  // GPU needs (GPU only), "other" none. Listing tasks.set in another order
  // changes nothing, and nor does leaving out the type column (no needs).
  TempDir dir;
  std::ostringstream csv;
  csv << "arrival,cpu,mem,duration,priority,type\n";
  for (int i = 0; i < 40; ++i) {
    csv << i / 2 << ",10,10,3," << 1 + i % 3 << "," << (i % 4 == 0 ? "dnn" : "other") << "\n";
  }
  dir.write("tasks.csv", csv.str());
  const auto scenario_with = [&](const std::string& set, bool type_column) {
    const std::string toml =
        "seed = 2\ncycles = 30\nwarmup = 0\n[robots]\ncount = 3\ngpu = [100, 0, 0]\n"
        "[areas]\ncount = 1\nmove_period = 0\n[tasks]\nset = " +
        set + "\n[workload]\nfile = \"tasks.csv\"\n" +
        (type_column ? "[workload.columns]\ntype = \"type\"\n" : "");
    Scenario scenario = load_scenario(dir.write("s.toml", toml));
    attach_workload(scenario);
    return scenario;
  };
  const std::string dnn = "{id = \"dnn\", cpu = 10, mem = 10, gpu = 90, gpu_only = true}";
  const std::string control = "{id = \"control\", cpu = 10, mem = 10}";
  const Scenario a = scenario_with("[" + dnn + ", " + control + "]", true);
  const Scenario b = scenario_with("[" + control + ", " + dnn + "]", true);
  const Scenario untyped_a = scenario_with("[" + dnn + ", " + control + "]", false);
  const Scenario untyped_b = scenario_with("[" + control + ", " + dnn + "]", false);
  AllocatorSpec spec;
  spec.name = "local";
  spec.plugin = "local";
  const PreparedAllocator prepared = prepare_allocator(spec);
  RunOptions options;
  options.check_invariants = true;
  options.timing = false;
  const auto run = [&](const Scenario& s) {
    return simulate_generated(s, s.seed, prepared, s.seed, options);
  };
  const AllocatorResult typed = run(a);
  CHECK(typed.cycles == run(b).cycles);
  const AllocatorResult untyped = run(untyped_a);
  CHECK(untyped.cycles == run(untyped_b).cycles);
  // One GPU of 90 a dnn task: dnn tasks wait for robot 0's GPU, so the typed
  // run fails some that the untyped one (no GPU needs at all) completes.
  CHECK(typed.summary.arrived == 40);
  CHECK(untyped.summary.failed == 0);
  CHECK(typed.summary.failed > 0);
}

// --------------------------------------------------------- properties --

TEST_CASE("workload: random workloads keep capacity and conservation under every allocator") {
  std::mt19937_64 gen(20261222);
  const auto pick = [&gen](int lo, int hi) {
    return std::uniform_int_distribution<int>(lo, hi)(gen);
  };
  for (int n = 0; n < 25; ++n) {
    TempDir dir;
    const int robots = pick(1, 6);
    const int cycles = pick(5, 40);
    std::ostringstream csv;
    // Columns in a random order with an extra one.
    csv << "duration_ms,prio,extra,mem,start_ms,cpu\n";
    int rows = pick(0, 120);
    double t = 0;
    int inside = 0;
    for (int i = 0; i < rows; ++i) {
      t += pick(0, 900);
      if (t / 1000 < cycles) {
        ++inside;
      }
      csv << pick(0, 9000) << "," << pick(0, 11) << ",e," << pick(1, 90) / 100.0 << "," << t << ","
          << pick(1, 90) / 100.0 << "\n";
    }
    dir.write("tasks.csv", csv.str());
    std::ostringstream toml;
    toml << "seed = " << pick(0, 100000) << "\ncycles = " << cycles << "\nwarmup = 0\n"
         << "robots = " << robots << "\n[areas]\nmove_period = " << pick(0, 5) << "\n"
         << "[transfer]\nrange = \"all\"\n[tasks]\nlaxity = " << pick(0, 5) << "\n"
         << "[workload]\nfile = \"tasks.csv\"\narrival_unit = 1000\nduration_unit = 1000\n"
         << "duration_rounding = \"" << (pick(0, 1) == 0 ? "ceil" : "floor") << "\"\n"
         << "cpu_scale = 100\nmem_scale = 100\n"
         << "[workload.columns]\narrival = \"start_ms\"\nduration = \"duration_ms\"\n"
         << "priority = \"prio\"\n"
         << "[workload.priorities]\n1 = [9, 11]\n2 = [2, 8]\n3 = [0, 1]\n";
    Scenario scenario = load_scenario(dir.write("s.toml", toml.str()));
    attach_workload(scenario);
    CAPTURE(toml.str());
    const Trace trace = generate_trace(scenario, scenario.seed);
    for (const char* allocator : {"local", "auction", "pauction", "central"}) {
      CAPTURE(allocator);
      const test::Outcome outcome = test::run_allocator(scenario, trace, allocator);
      const Summary& s = outcome.result.summary;
      CHECK(s.arrived == static_cast<std::uint64_t>(inside));
      CHECK(s.arrived == s.completed + s.failed + s.pending_at_end);
      CHECK(s.invalid_actions == 0);
    }
  }
}

TEST_CASE("workload: the memory estimate grows with the workload file") {
  const Scenario scenario = parse_scenario("[workload]\nfile = \"t.csv\"\n", "s.toml");
  MemoryPlan small;
  small.replications = 1;
  small.allocators = 1;
  small.concurrent = 1;
  MemoryPlan large = small;
  large.trace_file_bytes = std::uint64_t{1} << 30;  // at most 1 Gi / 10 tasks
  const std::uint64_t base = estimate_memory(scenario, small);
  const std::uint64_t big = estimate_memory(scenario, large);
  // Each possible task: 40 bytes held (twice while the vector grows).
  CHECK(big - base >= (std::uint64_t{1} << 30) / 10 * sizeof(WorkloadTask) * 2);
}
