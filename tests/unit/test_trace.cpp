// The environment trace (model sections 3, 4, 7 and 10): sawtooth arrivals,
// seeded generation, and the CSV trace file.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "input_file.hpp"
#include "random.hpp"
#include "support.hpp"
#include "trace.hpp"

using namespace mrta;

namespace {

bool same_trace(const Trace& a, const Trace& b) {
  if (a.cycles != b.cycles || a.n_robots != b.n_robots || a.moves != b.moves ||
      a.order != b.order || a.arrivals.size() != b.arrivals.size()) {
    return false;
  }
  for (std::size_t t = 0; t < a.arrivals.size(); ++t) {
    if (a.arrivals[t].size() != b.arrivals[t].size()) {
      return false;
    }
    for (std::size_t i = 0; i < a.arrivals[t].size(); ++i) {
      const Arrival& x = a.arrivals[t][i];
      const Arrival& y = b.arrivals[t][i];
      if (x.robot != y.robot || a.type_name(x) != b.type_name(y) || x.cpu != y.cpu ||
          x.mem != y.mem || x.priority != y.priority || x.execution_time != y.execution_time) {
        return false;
      }
    }
  }
  return true;
}

// A file in a fresh temporary directory, removed with the object.
class TempFile {
 public:
  explicit TempFile(const std::string& name) {
    static int counter = 0;
    dir_ = std::filesystem::temp_directory_path() /
           ("mrtasim_test_trace_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::create_directories(dir_);
    path_ = dir_ / name;
  }
  ~TempFile() {
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  void write(const std::string& text) const {
    std::ofstream out(path_, std::ios::binary);
    out << text;
  }
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path dir_;
  std::filesystem::path path_;
};

// Two robots of 100/100, 3 cycles: small enough to write traces by hand.
const char* kSmall = R"(
cycles = 3
warmup = 0
robots = 2
[areas]
count = 2
move_period = 0
)";

const char* kHeader =
    "# mrtasim trace 1\n"
    "kind,cycle,robot,type,cpu,mem,priority,execution_time,area,order\n";
// Valid order rows for cycles 0..2 (lines 3..5 after the two header lines).
const char* kOrders =
    "order,0,,,,,,,,0 1\n"
    "order,1,,,,,,,,1 0\n"
    "order,2,,,,,,,,0 1\n";

// Reads `text` as trace.csv and returns the ScenarioError message.
std::string read_error(const std::string& text, const Scenario& scenario) {
  TempFile file("trace.csv");
  file.write(text);
  try {
    read_trace(file.path(), scenario);
  } catch (const ScenarioError& error) {
    return error.what();
  }
  return "no error";
}

}  // namespace

// ------------------------------------------------------------- sawtooth --

TEST_CASE("trace: the sawtooth is 2, 3, ..., 12, 11, ..., 3, 2, 3 with period 20") {
  const Scenario scenario = test::scenario_from("");
  // Model 10: starts at its minimum at t = 0, period 2 (max - min) = 20.
  const std::vector<int> expected = {2,  3,  4, 5, 6, 7, 8, 9, 10, 11, 12,
                                     11, 10, 9, 8, 7, 6, 5, 4, 3,  2,  3};
  for (std::size_t t = 0; t < expected.size(); ++t) {
    CAPTURE(t);
    CHECK(arrivals_at(scenario, static_cast<std::int64_t>(t)) == expected[t]);
  }
  int total = 0;
  for (std::int64_t t = 0; t < 800; ++t) {
    CHECK(arrivals_at(scenario, t) == arrivals_at(scenario, t % 20));
    total += arrivals_at(scenario, t);
  }
  // Mean 7 per cycle (model 4): 800 cycles are 40 whole periods.
  CHECK(total == 7 * 800);
}

TEST_CASE("trace: sawtooth for the scale experiment (6..34, mean 20) and a constant one") {
  Scenario scenario = test::scenario_from("[tasks]\nmin_per_cycle = 6\nmax_per_cycle = 34\n");
  CHECK(arrivals_at(scenario, 0) == 6);
  CHECK(arrivals_at(scenario, 28) == 34);
  CHECK(arrivals_at(scenario, 29) == 33);
  CHECK(arrivals_at(scenario, 56) == 6);  // period 2 * 28
  int total = 0;
  for (std::int64_t t = 0; t < 56; ++t) {
    total += arrivals_at(scenario, t);
  }
  CHECK(total == 20 * 56);
  // min == max: constant.
  scenario = test::scenario_from("[tasks]\nmin_per_cycle = 5\nmax_per_cycle = 5\n");
  for (std::int64_t t = 0; t < 30; ++t) {
    CHECK(arrivals_at(scenario, t) == 5);
  }
  scenario = test::scenario_from("[tasks]\nmin_per_cycle = 0\nmax_per_cycle = 0\n");
  CHECK(arrivals_at(scenario, 17) == 0);
}

// ----------------------------------------------------------- generation --

TEST_CASE("trace: generation follows the scenario's counts, sets and ranges") {
  const Scenario scenario = test::scenario_from("cycles = 100\nwarmup = 10\n");
  const Trace trace = generate_trace(scenario, 42);
  CHECK(trace.cycles == 100);
  CHECK(trace.n_robots == 7);
  REQUIRE(trace.arrivals.size() == 100);
  REQUIRE(trace.moves.size() == 100);
  REQUIRE(trace.order.size() == 100);
  const auto& set = balanced_task_set();
  for (std::int64_t t = 0; t < 100; ++t) {
    const auto& arrivals = trace.arrivals[static_cast<std::size_t>(t)];
    CHECK(static_cast<int>(arrivals.size()) == arrivals_at(scenario, t));
    for (const Arrival& a : arrivals) {
      CHECK(a.robot >= 0);
      CHECK(a.robot < 7);
      CHECK(a.priority >= 1);
      CHECK(a.priority <= 3);
      CHECK(a.execution_time == 4);
      const auto type = std::find_if(
          set.begin(), set.end(), [&](const TaskType& tt) { return tt.id == trace.type_name(a); });
      REQUIRE(type != set.end());
      CHECK(type->cpu == a.cpu);
      CHECK(type->mem == a.mem);
    }
  }
}

TEST_CASE("trace: the same seed gives the same trace, another seed another") {
  const Scenario scenario = test::scenario_from("cycles = 200\nwarmup = 0\n");
  const Trace a = generate_trace(scenario, 7);
  const Trace b = generate_trace(scenario, 7);
  const Trace c = generate_trace(scenario, 8);
  CHECK(same_trace(a, b));
  CHECK_FALSE(same_trace(a, c));
  // Both the arrivals and the orders differ, not just one field somewhere.
  CHECK(a.order != c.order);
  std::size_t differing_robots = 0;
  for (std::size_t t = 0; t < a.arrivals.size(); ++t) {
    for (std::size_t i = 0; i < a.arrivals[t].size(); ++i) {
      differing_robots += a.arrivals[t][i].robot != c.arrivals[t][i].robot ? 1 : 0;
    }
  }
  CHECK(differing_robots > 100);
}

TEST_CASE("trace: moves happen only every move_period cycles, the first at move_period") {
  const Scenario scenario =
      test::scenario_from("cycles = 95\nwarmup = 0\n[areas]\nmove_period = 10\n");
  const Trace trace = generate_trace(scenario, 3);
  for (std::size_t t = 0; t < trace.moves.size(); ++t) {
    CAPTURE(t);
    if (t > 0 && t % 10 == 0) {
      REQUIRE(trace.moves[t].size() == 7);
      for (const int area : trace.moves[t]) {
        CHECK(area >= 0);
        CHECK(area < 3);
      }
    } else {
      CHECK(trace.moves[t].empty());
    }
  }
  // move_period = 0: nobody ever moves.
  const Scenario still = test::scenario_from("cycles = 50\nwarmup = 0\n[areas]\nmove_period = 0\n");
  const Trace none = generate_trace(still, 3);
  CHECK(std::all_of(none.moves.begin(), none.moves.end(), [](const auto& m) { return m.empty(); }));
}

TEST_CASE("trace: areas are drawn with probabilities 1/2, 1/3, 1/6") {
  // 7 robots x 3000 move cycles = 21000 draws; the standard error of a
  // frequency is at most 0.0035, so 0.02 is over 5 sigma.
  const Scenario scenario =
      test::scenario_from("cycles = 3001\nwarmup = 0\n[areas]\nmove_period = 1\n");
  const Trace trace = generate_trace(scenario, 11);
  std::array<double, 3> counts{};
  double total = 0;
  for (const auto& moves : trace.moves) {
    for (const int area : moves) {
      counts[static_cast<std::size_t>(area)] += 1;
      total += 1;
    }
  }
  REQUIRE(total == 21000);
  CHECK(std::abs(counts[0] / total - 1.0 / 2.0) < 0.02);
  CHECK(std::abs(counts[1] / total - 1.0 / 3.0) < 0.02);
  CHECK(std::abs(counts[2] / total - 1.0 / 6.0) < 0.02);
}

TEST_CASE("trace: priorities and robots are drawn uniformly") {
  const Scenario scenario = test::scenario_from("cycles = 1000\nwarmup = 0\n");
  const Trace trace = generate_trace(scenario, 5);
  std::array<double, 3> priorities{};
  std::array<double, 7> robots{};
  double total = 0;
  for (const auto& arrivals : trace.arrivals) {
    for (const Arrival& a : arrivals) {
      priorities[static_cast<std::size_t>(a.priority - 1)] += 1;
      robots[static_cast<std::size_t>(a.robot)] += 1;
      total += 1;
    }
  }
  REQUIRE(total == 7000);
  for (const double p : priorities) {
    CHECK(std::abs(p / total - 1.0 / 3.0) < 0.03);
  }
  for (const double r : robots) {
    CHECK(std::abs(r / total - 1.0 / 7.0) < 0.03);
  }
}

TEST_CASE("trace: every order row is a permutation of the robots, and they vary") {
  const Scenario scenario = test::scenario_from("cycles = 300\nwarmup = 0\n");
  const Trace trace = generate_trace(scenario, 9);
  std::vector<int> identity(7);
  std::iota(identity.begin(), identity.end(), 0);
  std::map<std::vector<int>, int> distinct;
  std::array<int, 7> first_counts{};
  for (const auto& order : trace.order) {
    std::vector<int> sorted = order;
    std::sort(sorted.begin(), sorted.end());
    CHECK(sorted == identity);
    ++distinct[order];
    ++first_counts[static_cast<std::size_t>(order.front())];
  }
  // A fresh permutation each cycle (model 1): 7! = 5040 possibilities, so
  // 300 draws are nearly all distinct, and every robot goes first sometimes.
  CHECK(distinct.size() > 280);
  for (const int c : first_counts) {
    CHECK(c > 10);
  }
}

TEST_CASE("trace: a custom task set and execution time are used by the generator") {
  const Scenario scenario = test::scenario_from(R"(
cycles = 40
warmup = 0
robots = 3
[tasks]
execution_time = 2
set = [{id = "A", cpu = 12.5, mem = 7}, {id = "B", cpu = 3, mem = 44.25}]
)");
  const Trace trace = generate_trace(scenario, 1);
  std::map<std::string, int> seen;
  for (const auto& arrivals : trace.arrivals) {
    for (const Arrival& a : arrivals) {
      ++seen[trace.type_name(a)];
      CHECK(a.execution_time == 2);
      CHECK(
          (trace.type_name(a) == "A" ? a.cpu == 12.5 && a.mem == 7 : a.cpu == 3 && a.mem == 44.25));
    }
  }
  CHECK(seen.size() == 2);
}

// ---------------------------------------------------------------- files --

TEST_CASE("trace: write_trace then read_trace gives the identical trace") {
  const Scenario scenario = test::scenario_from(R"(
cycles = 60
warmup = 0
[robots]
count = 4
cpu = [100, 80, 120, 100]
[areas]
move_period = 7
[tasks]
set = [{id = "frac", cpu = 12.5, mem = 0.75}, {id = "int", cpu = 40, mem = 30}]
)");
  const Trace original = generate_trace(scenario, 1234);
  TempFile file("roundtrip.csv");
  {
    std::ofstream out(file.path(), std::ios::binary);
    write_trace(original, out);
  }
  const Trace back = read_trace(file.path(), scenario);
  CHECK(same_trace(original, back));
  // Writing it again gives the same bytes.
  std::ostringstream first;
  std::ostringstream second;
  write_trace(original, first);
  write_trace(back, second);
  CHECK(first.str() == second.str());
  CHECK(first.str().rfind("# mrtasim trace 1\n", 0) == 0);
}

TEST_CASE("trace: task ids with commas and quotes are quoted and read back") {
  const Scenario scenario = test::scenario_from(R"(
cycles = 2
warmup = 0
robots = 2
[tasks]
set = [{id = "a,b", cpu = 10, mem = 10}, {id = 'say "hi"', cpu = 20, mem = 20},
       {id = '"lead', cpu = 30, mem = 30}]
)");
  const Trace trace = generate_trace(scenario, 3);
  std::ostringstream text;
  write_trace(trace, text);
  CHECK(text.str().find(",\"a,b\",") != std::string::npos);
  CHECK(text.str().find(",\"say \"\"hi\"\"\",") != std::string::npos);
  TempFile file("quoted.csv");
  file.write(text.str());
  CHECK(same_trace(read_trace(file.path(), scenario), trace));
  // A quote inside an unquoted field is kept as it is (older traces);
  // an unclosed quoted field is an error naming the line.
  file.write(std::string(kHeader) +
             "arrival,0,1,x\"y,10,10,1,4,,\norder,0,,,,,,,,0 1\norder,1,,,,,,,,0 1\n");
  {
    const Trace quoted = read_trace(file.path(), scenario);
    CHECK(quoted.type_name(quoted.arrivals[0].at(0)) == "x\"y");
  }
  file.write(std::string(kHeader) + "arrival,0,1,\"x,10,10,1,4,,\n");
  CHECK_THROWS_WITH_AS(read_trace(file.path(), scenario),
                       (file.path().string() +
                        ":3: a quoted field is not closed, or has text after its closing quote")
                           .c_str(),
                       ScenarioError);
}

TEST_CASE("trace: read_trace also reads a stream, named in errors as given") {
  const Scenario scenario = test::scenario_from("cycles = 20\nwarmup = 0\nrobots = 3\n");
  std::ostringstream text;
  write_trace(generate_trace(scenario, 5), text);
  std::istringstream in(text.str());
  CHECK(same_trace(read_trace(in, "memory.csv", scenario), generate_trace(scenario, 5)));
  std::istringstream bad(
      "# mrtasim trace 1\nkind,cycle,robot,type,cpu,mem,priority,"
      "execution_time,area,order\nleave,0,,,,,,,,\n");
  CHECK_THROWS_WITH_AS(read_trace(bad, "memory.csv", scenario),
                       "memory.csv:3: unknown row kind 'leave' (arrival, move or order)",
                       ScenarioError);
}

TEST_CASE("trace: scenario_trace reads the scenario's trace file when set") {
  Scenario scenario = test::scenario_from(kSmall);
  TempFile file("given.csv");
  file.write(std::string(kHeader) + "arrival,1,1,T9,20,35,3,4,,\n" + kOrders);
  scenario.trace_file = file.path();
  const Trace trace = scenario_trace(scenario, 99);
  CHECK(trace.arrivals[0].empty());
  REQUIRE(trace.arrivals[1].size() == 1);
  CHECK(trace.arrivals[1][0].robot == 1);
  CHECK(trace.type_name(trace.arrivals[1][0]) == "T9");
  CHECK(trace.arrivals[1][0].cpu == 20);
  CHECK(trace.arrivals[1][0].mem == 35);
  CHECK(trace.arrivals[1][0].priority == 3);
  CHECK(trace.order[1] == std::vector<int>{1, 0});
  // Without a file it is the generated one.
  scenario.trace_file.reset();
  CHECK(same_trace(scenario_trace(scenario, 99), generate_trace(scenario, 99)));
}

TEST_CASE("trace: read_trace accepts CRLF line ends, comments and blank lines") {
  const Scenario scenario = test::scenario_from(kSmall);
  const std::string text =
      "# mrtasim trace 1\r\n# a comment\r\n\r\n"
      "kind,cycle,robot,type,cpu,mem,priority,execution_time,area,order\r\n"
      "move,1,0,,,,,,1,\r\nmove,1,1,,,,,,0,\r\n"
      "order,0,,,,,,,,0 1\r\norder,1,,,,,,,,0 1\r\norder,2,,,,,,,,1 0\r\n";
  TempFile file("crlf.csv");
  file.write(text);
  const Trace trace = read_trace(file.path(), scenario);
  CHECK(trace.moves[1] == std::vector<int>{1, 0});
  CHECK(trace.moves[0].empty());
  CHECK(trace.order[2] == std::vector<int>{1, 0});
}

TEST_CASE("trace: read_trace errors name the file and the line") {
  const Scenario scenario = test::scenario_from(kSmall);
  const std::string header(kHeader);
  struct Case {
    const char* what;
    std::string text;
    std::string location;  // "trace.csv:LINE"
    std::string message;   // a fragment of the explanation
  };
  const std::vector<Case> cases = {
      {"bad version line", "mrtasim trace\n" + header.substr(18) + kOrders,
       "trace.csv:1:", "not an mrtasim trace"},
      {"bad column header", "# mrtasim trace 1\nkind,cycle,robot\n" + std::string(kOrders),
       "trace.csv:2:", "unexpected column header"},
      {"too few columns", header + "arrival,0,1,T1,5,30,1,4\n" + kOrders,
       "trace.csv:3:", "expected 10 columns, found 8"},
      {"non-numeric column", header + kOrders + "arrival,1,1,T1,five,30,1,4,,\n",
       "trace.csv:6:", "column cpu"},
      {"non-integer cycle", header + "arrival,x,1,T1,5,30,1,4,,\n" + kOrders,
       "trace.csv:3:", "column cycle"},
      {"cycle out of range", header + kOrders + "arrival,3,1,T1,5,30,1,4,,\n",
       "trace.csv:6:", "column cycle: 3 is out of range"},
      {"robot out of range", header + "arrival,0,2,T1,5,30,1,4,,\n" + kOrders,
       "trace.csv:3:", "column robot: 2 is out of range"},
      {"priority 4",
       header + "order,0,,,,,,,,0 1\narrival,1,0,T1,5,30,4,4,,\n" +
           "order,1,,,,,,,,0 1\norder,2,,,,,,,,0 1\n",
       "trace.csv:4:", "column priority: 4 is out of range"},
      {"priority 0", header + "arrival,1,0,T1,5,30,0,4,,\n" + kOrders,
       "trace.csv:3:", "column priority"},
      {"zero execution time", header + "arrival,1,0,T1,5,30,1,0,,\n" + kOrders,
       "trace.csv:3:", "column execution_time"},
      {"negative mem", header + "arrival,1,0,T1,5,-3,1,4,,\n" + kOrders,
       "trace.csv:3:", "column mem"},
      {"duplicate robot in order", header + "order,0,,,,,,,,0 1\norder,1,,,,,,,,1 1\n",
       "trace.csv:4:", "robot 1 appears twice in the order"},
      {"short order", header + "order,0,,,,,,,,0\n",
       "trace.csv:3:", "the order lists 1 robots, the scenario has 2"},
      {"second order row", header + kOrders + "order,2,,,,,,,,1 0\n",
       "trace.csv:6:", "second order row for cycle 2"},
      {"unknown row kind", header + kOrders + "teleport,1,0,,,,,,1,\n",
       "trace.csv:6:", "unknown row kind 'teleport'"},
      {"area out of range", header + "move,1,0,,,,,,2,\n" + kOrders,
       "trace.csv:3:", "column area: 2 is out of range"},
      {"robot moves twice", header + "move,1,0,,,,,,1,\nmove,1,0,,,,,,0,\n" + kOrders,
       "trace.csv:4:", "robot 0 moves twice in cycle 1"},
      {"task larger than every robot", header + kOrders + "arrival,2,0,BIG,101,10,1,4,,\n",
       "trace.csv:6:", "larger than every robot"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.what);
    const std::string message = read_error(c.text, scenario);
    CAPTURE(message);
    CHECK(message.find(c.location) != std::string::npos);
    CHECK(message.find(c.message) != std::string::npos);
  }
}

TEST_CASE("trace: errors found at the end of the file name the file and a line") {
  const Scenario scenario = test::scenario_from(kSmall);
  const auto error = [&](const std::string& text) {
    TempFile file("trace.csv");
    file.write(text);
    try {
      read_trace(file.path(), scenario);
    } catch (const ScenarioError& e) {
      std::string message = e.what();
      // Without the temporary directory: "trace.csv:LINE: ...".
      return message.substr(message.find("trace.csv"));
    }
    return std::string("no error");
  };
  // Missing rows are known only at the end: the last line is named.
  CHECK(error(std::string(kHeader) + "order,0,,,,,,,,0 1\n") ==
        "trace.csv:3: no order row for cycle 1 before the end of the file");
  CHECK(error(std::string(kHeader) + "order,0,,,,,,,,0 1\n# the end\n\n") ==
        "trace.csv:5: no order row for cycle 1 before the end of the file");
  // A partial move names the cycle's first move row.
  CHECK(error(std::string(kHeader) + kOrders + "move,1,1,,,,,,1,\n") ==
        "trace.csv:6: cycle 1 moves some robots but not all of them (no move row for robot 0)");
  CHECK(error("# mrtasim trace 1\n") == "trace.csv:1: no column header before the end of the file");
  CHECK(error("# mrtasim trace 1\n# only comments\n") ==
        "trace.csv:2: no column header before the end of the file");
  CHECK(error("") == "trace.csv:1: the file is empty (its first line must be '# mrtasim trace 1')");
  // A file that does not exist.
  CHECK_THROWS_WITH_AS(read_trace("no/such/dir/trace.csv", scenario),
                       doctest::Contains("no/such/dir/trace.csv"), ScenarioError);
}

TEST_CASE("trace: a trace file must be a regular file no larger than the documented limit") {
  const Scenario scenario = test::scenario_from(kSmall);
  TempFile file("trace.csv");
  std::filesystem::create_directories(file.path());
  CHECK_THROWS_WITH_AS(
      read_trace(file.path(), scenario),
      (file.path().string() + ": the trace file is a directory, not a regular file").c_str(),
      ScenarioError);
  // /dev/zero used to be read forever.
  CHECK_THROWS_WITH_AS(read_trace("/dev/zero", scenario),
                       "/dev/zero: the trace file is a character device, not a regular file",
                       ScenarioError);
  std::filesystem::remove(file.path());
  // A sparse file: the size is checked before anything is read.
  file.write("");
  std::filesystem::resize_file(file.path(), kMaxTraceBytes + 1);
  CHECK_THROWS_WITH_AS(
      read_trace(file.path(), scenario),
      (file.path().string() + ": the trace file is 1073741825 bytes, more than the limit of 1 GiB")
          .c_str(),
      ScenarioError);
}

TEST_CASE("trace: a task that fits only one heterogeneous robot is accepted") {
  // The size check is "fits some robot", on both resources of one robot.
  const Scenario scenario = test::scenario_from(R"(
cycles = 1
warmup = 0
[robots]
count = 2
cpu = [150, 50]
mem = [50, 150]
[areas]
count = 1
move_period = 0
[tasks]
set = [{id = "s", cpu = 10, mem = 10}]
)");
  TempFile file("hetero.csv");
  file.write(std::string(kHeader) + "arrival,0,1,A,140,40,1,4,,\norder,0,,,,,,,,0 1\n");
  CHECK(read_trace(file.path(), scenario).arrivals[0].size() == 1);
  // 140 CPU and 140 memory: no single robot has both.
  CHECK(read_error(std::string(kHeader) + "arrival,0,1,A,140,140,1,4,,\norder,0,,,,,,,,0 1\n",
                   scenario)
            .find("trace.csv:3:") != std::string::npos);
}

TEST_CASE("trace: a weight table draws the index a scan of the weights draws") {
  // The area draws of a trace go through a WeightTable (binary search); it
  // must give weighted()'s index for every number, or traces would change.
  const std::vector<std::vector<double>> cases = {{0.5, 1.0 / 3.0, 1.0 / 6.0},
                                                  {1.0},
                                                  {0.0, 1.0, 0.0},
                                                  {0.25, 0.0, 0.0, 0.75},
                                                  {1e-300, 1.0, 1e-300},
                                                  {3.0, 2.0, 1.0, 0.5, 0.25, 0.125}};
  for (const std::vector<double>& weights : cases) {
    mrta::Random scanned(42);
    mrta::Random searched(42);
    const mrta::WeightTable table(weights);
    for (int i = 0; i < 20000; ++i) {
      CAPTURE(i);
      REQUIRE(scanned.weighted(weights) == searched.weighted(table));
    }
  }
  // The edges: a number at a running sum belongs to the next index, and one
  // past the total to the last.
  const mrta::WeightTable table({0.25, 0.0, 0.75});
  CHECK(table.index_of(0.0) == 0);
  CHECK(table.index_of(0.25) == 2);
  CHECK(table.index_of(1.0) == 2);
}

TEST_CASE("trace: a run drawing its trace as it goes gives the run on the whole trace") {
  // simulate_generated draws cycle by cycle what generate_trace draws at
  // once: the same stream, the same order, so every record and every event
  // is the same (docs/performance.md, "Memory follows the tasks alive").
  Scenario scenario = test::scenario_from(R"(
seed = 11
cycles = 120
warmup = 20
robots = 9
[areas]
count = 3
move_period = 7
[tasks]
min_per_cycle = 3
max_per_cycle = 14
)");
  const Trace trace = generate_trace(scenario, scenario.seed);
  TraceGenerator generator(scenario, scenario.seed);
  CycleTrace cycle;
  for (std::size_t t = 0; t < trace.arrivals.size(); ++t) {
    generator.next(cycle);
    REQUIRE(cycle.order == trace.order[t]);
    REQUIRE(cycle.moves == trace.moves[t]);
    REQUIRE(cycle.arrivals.size() == trace.arrivals[t].size());
  }
  for (const char* name : {"local", "auction", "central"}) {
    CAPTURE(name);
    AllocatorSpec spec;
    spec.name = name;
    spec.plugin = name;
    const PreparedAllocator prepared = prepare_allocator(spec);
    std::vector<std::string> held_log, drawn_log;
    RunOptions options;
    options.check_invariants = true;
    options.timing = false;
    options.event_log = &held_log;
    const AllocatorResult held = simulate(scenario, trace, prepared, scenario.seed, options);
    options.event_log = &drawn_log;
    const AllocatorResult drawn =
        simulate_generated(scenario, scenario.seed, prepared, scenario.seed, options);
    CHECK(held_log == drawn_log);
    CHECK(held.cycles == drawn.cycles);
    CHECK(held.summary.completed == drawn.summary.completed);
    CHECK(held.summary.failed == drawn.summary.failed);
    CHECK(held.summary.messages == drawn.summary.messages);
    CHECK_FALSE(held_log.empty());
  }
  // Only a large generated trace is drawn as it goes.
  CHECK_FALSE(draw_as_it_runs(scenario));
  scenario.robots.resize(10'000, scenario.robots.front());
  scenario.min_per_cycle = scenario.max_per_cycle = 10'000;
  scenario.cycles = 800;
  CHECK(draw_as_it_runs(scenario));
  scenario.trace_file = "trace.csv";
  CHECK_FALSE(draw_as_it_runs(scenario));
}
