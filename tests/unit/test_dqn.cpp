// The `dqn` allocator (model 6.5 and 10) on hand-built situations: its
// state, mask and rewards; transfers through the host with weights crafted
// to make the decisions known; learning; determinism; the model file through
// the `save` / `load` keys; parameter checks.
#define EIGEN_RUNTIME_NO_MALLOC  // every test file that includes nn/ sets it
#include <doctest/doctest.h>

#include <sstream>

#include <unistd.h>
#include <fstream>

#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include "dqn_features.hpp"
#include "nn/model_file.hpp"
#include "support.hpp"

using namespace mrta;

namespace {

Param int_param(const std::string& key, std::int64_t v) {
  Param p;
  p.key = key;
  p.type = Param::Type::Int;
  p.as_int = v;
  p.as_double = static_cast<double>(v);
  return p;
}
Param real_param(const std::string& key, double v) {
  Param p;
  p.key = key;
  p.type = Param::Type::Double;
  p.as_double = v;
  return p;
}
Param bool_param(const std::string& key, bool v) {
  Param p;
  p.key = key;
  p.type = Param::Type::Bool;
  p.as_bool = v;
  return p;
}
Param string_param(const std::string& key, const std::string& v) {
  Param p;
  p.key = key;
  p.type = Param::Type::String;
  p.as_string = v;
  return p;
}

// Like test::run_allocator, with the `load` and `save` keys.
test::Outcome run_dqn(const Scenario& scenario, const Trace& trace, std::vector<Param> params,
                      std::optional<std::filesystem::path> load = {},
                      std::optional<std::filesystem::path> save = {}) {
  AllocatorSpec spec;
  spec.name = "dqn";
  spec.plugin = "dqn";
  spec.params = std::move(params);
  spec.load_state = std::move(load);
  spec.save_state = std::move(save);
  const PreparedAllocator prepared = prepare_allocator(spec);
  test::Outcome outcome;
  RunOptions options;
  options.check_invariants = true;
  options.timing = false;
  options.event_log = &outcome.log;
  outcome.result = simulate(scenario, trace, prepared, scenario.seed, options);
  return outcome;
}

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("mrtasim_test_" + std::to_string(::getpid()) + "_" + name);
}

// Weights that make every decision known (9-32-32-3, zero elsewhere):
// Q = (2 * flag, 1, 0), flag = the "offered transfer" feature. A robot
// transfers its own tasks whenever it may (else runs, else postpones); a
// receiver accepts whenever the task fits (else declines).
std::filesystem::path scripted_model(int robots, const std::string& name) {
  nn::Mlp net({9, 32, 32, 3});
  net.parameters().setZero();
  net.weights(0)(0, 8) = 1.0F;  // hidden1[0] = relu(flag)
  net.weights(1)(0, 0) = 1.0F;  // hidden2[0] = hidden1[0]
  net.weights(2)(0, 0) = 2.0F;  // Q(run) = 2 * flag
  net.bias(2)(1) = 1.0F;        // Q(transfer) = 1
  const std::vector<const nn::Mlp*> nets(static_cast<std::size_t>(robots), &net);
  const auto path = temp_file(name);
  nn::save_model(path, nets);
  return path;
}

std::vector<Param> frozen() {
  return {bool_param("learn", false)};
}

std::string scenario_text(int robots, int cycles, int areas = 1, int laxity = 5) {
  return "cycles = " + std::to_string(cycles) + "\nwarmup = 0\nrobots = " + std::to_string(robots) +
         "\nallocators = [\"dqn\"]\n[areas]\ncount = " + std::to_string(areas) +
         "\nmove_period = 0\n[tasks]\nlaxity = " + std::to_string(laxity) + "\n";
}

mrta_robot_state robot_state(double cpu_used, double mem_reserved, int area, int queued) {
  mrta_robot_state s{};
  s.area = area;
  s.cpu_capacity = 100;
  s.mem_capacity = 200;
  s.cpu_running = cpu_used;
  s.mem_running = 20;
  s.mem_reserved = mem_reserved;
  s.queued = queued;
  return s;
}

}  // namespace

TEST_CASE("dqn: state: the nine features of model 10") {
  mrta_task task{};
  task.cpu = 25;
  task.mem = 50;
  task.priority = 3;
  task.deadline = 12;
  const dqn::RunFacts run{3, 5, true};
  const dqn::State s = dqn::make_state(robot_state(40, 30, 2, 7), task, run, 10, 4, false);
  CHECK(s[0] == doctest::Approx(0.4));   // (40 + 0) / 100
  CHECK(s[1] == doctest::Approx(0.25));  // (20 + 30) / 200
  CHECK(s[2] == doctest::Approx(1.0));   // area 2 of 0..2
  CHECK(s[3] == doctest::Approx(0.4));   // 4 tasks still to decide / 10
  CHECK(s[4] == doctest::Approx(0.25));  // 25 / 100
  CHECK(s[5] == doctest::Approx(0.25));  // 50 / 200
  CHECK(s[6] == doctest::Approx(1.0));   // (3 - 1) / 2
  CHECK(s[7] == doctest::Approx(0.4));   // (12 - 10) / 5
  CHECK(s[8] == 0.0F);
  const dqn::State offered =
      dqn::make_state(robot_state(0, 0, 0, 3), task, dqn::RunFacts{1, 5, true}, 12, 3, true);
  CHECK(offered[2] == 0.0F);  // a single area
  CHECK(offered[7] == 0.0F);  // at its deadline
  CHECK(offered[8] == 1.0F);
}

TEST_CASE("dqn: mask and rewards") {
  mrta_task task{};
  task.priority = 2;
  task.postponements = 3;
  const dqn::RunFacts at_deadline_ok{1, 5, true};
  const dqn::RunFacts at_deadline_off{1, 5, false};
  task.deadline = 4;
  CHECK(dqn::may_transfer(task, 4, at_deadline_ok));
  CHECK_FALSE(dqn::may_transfer(task, 4, at_deadline_off));
  CHECK(dqn::may_transfer(task, 3, at_deadline_off));
  task.transferred = 1;
  CHECK_FALSE(dqn::may_transfer(task, 3, at_deadline_ok));  // moved once: never again
  CHECK(dqn::valid_actions(true, true) == 0b111);
  CHECK(dqn::valid_actions(false, true) == 0b110);
  CHECK(dqn::valid_actions(true, false) == 0b101);
  CHECK(dqn::valid_actions(false, false) == 0b100);  // postpone is always valid

  const dqn::Rewards rewards;  // V = (1, 0.3, 0.05), beta = -0.2, L = 5
  CHECK(rewards.performed(task) == doctest::Approx(0.3));
  CHECK(rewards.otherwise(task, false) == doctest::Approx(-3.0 * 1 / 5));  // -j (3 - i) / L
  CHECK(rewards.otherwise(task, true) == doctest::Approx(-0.6 - 0.2));
  task.priority = 3;
  CHECK(rewards.otherwise(task, false) == 0.0);
  task.priority = 1;
  task.postponements = 0;
  CHECK(rewards.performed(task) == 1.0);
  CHECK(rewards.otherwise(task, false) == 0.0);
}

TEST_CASE("dqn: transfers through the host: offer, accept, award, land") {
  const Scenario scenario = test::scenario_from(scenario_text(2, 12));
  Trace trace = test::empty_trace(scenario);
  trace.arrivals[0] = {test::task(0, 60, 60, 1), test::task(0, 60, 60, 1)};
  const auto model = scripted_model(2, "transfer.dqn");
  const auto outcome = run_dqn(scenario, trace, frozen(), model);
  // Task 0: robot 0 offers it, robot 1 (free) accepts, it lands at t = 1.
  CHECK(outcome.logged("t=0 transfer task=0 from=0 robot=1 prio=1"));
  CHECK(outcome.logged("t=1 start task=0 robot=1 prio=1"));
  // Task 1 no longer fits robot 1 (60 reserved, then 60 running until t = 5):
  // it declines, the transfer fails and task 1 is postponed, until robot 1 is
  // free again at t = 5, the task's deadline (a transfer at the deadline is
  // allowed); it then starts on robot 1 at t = 6.
  for (int t = 0; t < 5; ++t) {
    CHECK(outcome.logged("t=" + std::to_string(t) + " postpone task=1 robot=0 prio=1"));
  }
  CHECK(outcome.logged("t=5 complete task=0 robot=1 prio=1"));
  CHECK(outcome.logged("t=5 transfer task=1 from=0 robot=1 prio=1"));
  CHECK(outcome.logged("t=6 start task=1 robot=1 prio=1"));
  const Summary& s = outcome.result.summary;
  CHECK(s.transfers_succeeded == 2);
  CHECK(s.transfers_failed == 5);
  CHECK(s.messages == 7 * 2 + 2);  // 7 offers with one answer each, 2 awards
  CHECK(s.invalid_actions == 0);
  CHECK(s.failed == 0);
  std::filesystem::remove(model);
}

TEST_CASE("dqn: an offer nobody can take is a failed transfer and the task is postponed") {
  // Two areas, one robot in each: nobody in range.
  const Scenario scenario = test::scenario_from(scenario_text(2, 6, 2, 2));
  Trace trace = test::empty_trace(scenario);
  trace.moves[0] = {0, 1};
  trace.arrivals[0] = {test::task(0, 10, 10, 1)};
  const auto model = scripted_model(2, "nobody.dqn");
  const auto outcome = run_dqn(scenario, trace, frozen(), model);
  CHECK(outcome.logged("t=0 postpone task=0 robot=0 prio=1"));
  CHECK(outcome.logged("t=1 postpone task=0 robot=0 prio=1"));
  CHECK(outcome.logged("t=2 fail task=0 robot=0 prio=1"));  // postponed at j = L
  CHECK(outcome.result.summary.transfers_failed == 3);
  CHECK(outcome.result.summary.messages == 3);  // three broadcasts, no answer
  std::filesystem::remove(model);
}

TEST_CASE("dqn: draws the receiver uniformly among several acceptors") {
  const Scenario scenario = test::scenario_from(scenario_text(4, 90));
  Trace trace = test::empty_trace(scenario);
  for (int t = 0; t < 90; ++t) {
    trace.arrivals[static_cast<std::size_t>(t)] = {test::task(0, 10, 10, 2, 1)};
  }
  const auto model = scripted_model(4, "several.dqn");
  const auto outcome = run_dqn(scenario, trace, frozen(), model);
  std::map<int, int> receivers;
  const std::regex transfer(R"(transfer task=\d+ from=0 robot=(\d+))");
  for (const std::string& line : outcome.log) {
    std::smatch m;
    if (std::regex_search(line, m, transfer)) {
      ++receivers[std::stoi(m[1])];
    }
  }
  CHECK(outcome.result.summary.transfers_succeeded == 90);
  REQUIRE(receivers.size() == 3);
  for (const auto& [robot, count] : receivers) {
    CAPTURE(robot);
    CHECK(count >= 15);  // 30 expected each
  }
  // Three answers and one award per offer.
  CHECK(outcome.result.summary.messages == 90 * 5);
  std::filesystem::remove(model);
}

TEST_CASE("dqn: learns online: a lone robot learns to run what fits") {
  // One robot, one area: a transfer always fails (-0.2), postponing costs
  // -j (3 - i) / L, running pays V_i; every task fits. From random weights
  // and epsilon 1, it should come to run nearly every task at once.
  const Scenario scenario = test::scenario_from(scenario_text(1, 400, 1, 5));
  Trace trace = test::empty_trace(scenario);
  for (int t = 0; t < 400; ++t) {
    trace.arrivals[static_cast<std::size_t>(t)] = {test::task(0, 10, 10, 1 + t % 2, 1)};
  }
  const auto outcome = run_dqn(scenario, trace, {int_param("hidden", 16)});
  auto postpones = [&](int from, int to) {
    int n = 0;
    for (const std::string& line : outcome.log) {
      const int t = std::stoi(line.substr(2));
      n += t >= from && t < to && line.find(" postpone ") != std::string::npos ? 1 : 0;
    }
    return n;
  };
  const int early = postpones(0, 100);
  const int late = postpones(300, 400);
  CAPTURE(early);
  CAPTURE(late);
  CHECK(early > 40);        // exploring: about 2 of 3 first decisions do not run
  CHECK(late * 5 < early);  // learned
  CHECK(outcome.result.summary.invalid_actions == 0);
}

TEST_CASE("dqn: same scenario and seed, same run, the seed matters") {
  Scenario scenario = test::scenario_from(scenario_text(3, 60));
  Trace trace = test::empty_trace(scenario);
  for (int t = 0; t < 60; ++t) {
    trace.arrivals[static_cast<std::size_t>(t)] = {test::task(t % 3, 30, 20, 1 + t % 3),
                                                   test::task((t + 1) % 3, 25, 40, 2)};
  }
  const std::vector<Param> small{int_param("batch", 4), int_param("hidden", 8)};
  const auto a = run_dqn(scenario, trace, small);
  const auto b = run_dqn(scenario, trace, small);
  CHECK(a.log == b.log);
  scenario.seed += 1;
  const auto c = run_dqn(scenario, trace, small);
  CHECK(a.log != c.log);
  // Conservation holds whatever it learns.
  const Summary& s = a.result.summary;
  CHECK(s.arrived == s.completed + s.failed + s.pending_at_end);
  CHECK(s.invalid_actions == 0);
}

TEST_CASE("dqn: gpu_features adds the robot's free GPU share and the task's GPU share") {
  // Robot 0 has a GPU of 200, robot 1 none; type 0 needs a GPU share of 50,
  // type 1 none. The features of a decision are the published 9, then
  // free GPU / capacity and the task's share / capacity (/ 100 without one).
  const std::string text =
      "cycles = 4\nwarmup = 0\n[robots]\ncount = 2\ngpu = [200, 0]\n[areas]\ncount = 1\n"
      "move_period = 0\n[tasks]\nset = [{id = \"g\", cpu = 10, mem = 10, gpu = 50}, "
      "{id = \"c\", cpu = 10, mem = 10}]\n";
  const Scenario scenario = test::scenario_from(text);
  Trace trace = test::empty_trace(scenario);
  trace.types = {"g", "c"};
  for (int robot = 0; robot < 2; ++robot) {
    for (std::uint32_t type = 0; type < 2; ++type) {
      Arrival a = test::task(robot, 10, 10, 1, 2);
      a.type = type;
      trace.arrivals[0].push_back(a);
    }
  }
  const auto log = temp_file("gpu_features.csv");
  const auto with =
      run_dqn(scenario, trace,
              {bool_param("gpu_features", true), string_param("decision_log", log.string()),
               bool_param("learn", false)});
  std::ifstream in(log);
  std::string header;
  std::getline(in, header);
  CHECK(header == "cycle,robot,task,offered,action,reward,s0,s1,s2,s3,s4,s5,s6,s7,s8,s9,s10");
  // The first decision of each robot's turn at cycle 0 is its first queued
  // task (both priority 1, the earlier id first: the GPU type); its own
  // decisions have offered = 0.
  std::map<std::pair<int, int>, std::vector<std::string>> first;  // (robot, task) -> fields
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> f;
    std::stringstream row(line);
    for (std::string field; std::getline(row, field, ',');) {
      f.push_back(field);
    }
    REQUIRE(f.size() == 17);
    if (f[0] == "0" && f[3] == "0") {
      first.emplace(std::pair{std::stoi(f[1]), std::stoi(f[2])}, f);
    }
  }
  // Robot 0 (GPU 200, free): the GPU task 0 shows 1 and 50 / 200.
  REQUIRE(first.count({0, 0}) == 1);
  CHECK(std::stod(first[{0, 0}][15]) == doctest::Approx(1.0));
  CHECK(std::stod(first[{0, 0}][16]) == doctest::Approx(0.25));
  // Its CPU task 1 needs no GPU share.
  REQUIRE(first.count({0, 1}) == 1);
  CHECK(std::stod(first[{0, 1}][16]) == 0.0);
  // Robot 1 has no GPU: 0 free, and the GPU task 2 shows 50 / 100.
  REQUIRE(first.count({1, 2}) == 1);
  CHECK(std::stod(first[{1, 2}][15]) == 0.0);
  CHECK(std::stod(first[{1, 2}][16]) == doctest::Approx(0.5));
  std::filesystem::remove(log);
  // Off (the default): the published 9 inputs, the same run as without the key.
  const auto off = run_dqn(scenario, trace, {bool_param("gpu_features", false)});
  const auto plain = run_dqn(scenario, trace, {});
  CHECK(off.log == plain.log);
  CHECK(off.result.cycles == plain.result.cycles);
}

TEST_CASE("dqn: saves every robot's weights and loads them back") {
  const Scenario scenario = test::scenario_from(scenario_text(3, 40));
  Trace trace = test::empty_trace(scenario);
  for (int t = 0; t < 40; ++t) {
    trace.arrivals[static_cast<std::size_t>(t)] = {test::task(t % 3, 30, 30, 1 + t % 3)};
  }
  const auto first = temp_file("first.dqn");
  const auto second = temp_file("second.dqn");
  run_dqn(scenario, trace, {int_param("batch", 4), int_param("hidden", 8)}, {}, first);
  const auto saved = nn::load_model(first, {9, 8, 8, 3}, 3);
  REQUIRE(saved.size() == 3);
  CHECK(saved[0] != saved[1]);  // one network per robot
  // Frozen weights (learn = false) are saved unchanged.
  run_dqn(scenario, trace, {int_param("hidden", 8), bool_param("learn", false)}, first, second);
  const auto again = nn::load_model(second, {9, 8, 8, 3}, 3);
  for (std::size_t r = 0; r < 3; ++r) {
    CHECK(again[r] == saved[r]);
  }
  // Loading and learning on changes them.
  run_dqn(scenario, trace, {int_param("hidden", 8), int_param("batch", 4)}, first, second);
  CHECK(nn::load_model(second, {9, 8, 8, 3}, 3)[0] != saved[0]);

  // A model for another shape or another fleet is refused before the run.
  CHECK_THROWS_WITH_AS(run_dqn(scenario, trace, {}, first), doctest::Contains("network shape"),
                       SimulationError);
  const Scenario bigger = test::scenario_from(scenario_text(4, 10));
  CHECK_THROWS_WITH_AS(run_dqn(bigger, test::empty_trace(bigger), {int_param("hidden", 8)}, first),
                       doctest::Contains("holds 3 networks, but the run has 4 robots"),
                       SimulationError);
  std::filesystem::remove(first);
  std::filesystem::remove(second);
}

TEST_CASE("dqn: refuses bad parameters, naming them") {
  // The plugin's own checks, for a host that does not check the declared
  // ranges (mrtasim does, in prepare_allocator: tested below).
  const Scenario scenario = test::scenario_from(scenario_text(2, 5));
  const Trace trace = test::empty_trace(scenario);
  auto error_of = [&](Param p) {
    PreparedAllocator prepared;
    prepared.spec.name = "dqn";
    prepared.spec.plugin = "dqn";
    prepared.spec.params = {std::move(p)};
    prepared.library = PluginLibrary::load(find_plugin("dqn"));
    RunOptions options;
    options.timing = false;
    try {
      (void)simulate(scenario, trace, prepared, scenario.seed, options);
    } catch (const std::exception& e) {
      return doctest::String(e.what());
    }
    return doctest::String("accepted");
  };
  CHECK(error_of(int_param("batch", 0)) == doctest::Contains("parameter 'batch'"));
  CHECK(error_of(int_param("replay_capacity", 10)) ==
        doctest::Contains("parameter 'replay_capacity'"));
  CHECK(error_of(real_param("gamma", 1.5)) == doctest::Contains("parameter 'gamma'"));
  CHECK(error_of(real_param("learning_rate", 0.0)) ==
        doctest::Contains("parameter 'learning_rate'"));
  CHECK(error_of(real_param("epsilon_decay", 1.5)) ==
        doctest::Contains("parameter 'epsilon_decay'"));
  CHECK(error_of(int_param("hidden", 0)) == doctest::Contains("parameter 'hidden'"));
  CHECK(error_of(int_param("target_sync", 0)) == doctest::Contains("parameter 'target_sync'"));
  CHECK(error_of(string_param("loss", "l1")) == doctest::Contains("parameter 'loss'"));
  CHECK(error_of(string_param("loss", "huber")) == "accepted");
  CHECK(error_of(real_param("alpha2", 0.5)) == "accepted");
}

TEST_CASE("dqn: the host refuses parameters outside their declared ranges") {
  auto error_of = [&](Param p) {
    AllocatorSpec spec;
    spec.name = "dqn";
    spec.plugin = "dqn";
    p.where = "here";
    spec.params = {std::move(p)};
    try {
      (void)prepare_allocator(spec);
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  CHECK(error_of(int_param("batch", 0)) == "here: dqn.batch: 0 is out of range (must be 1..65536)");
  CHECK(error_of(real_param("gamma", 1.5)) ==
        "here: dqn.gamma: 1.5 is out of range (must be in [0, 1])");
  CHECK(error_of(real_param("learning_rate", std::nan(""))) ==
        "here: dqn.learning_rate: nan is not a finite number");
  CHECK(error_of(string_param("loss", "l1")) ==
        R"(here: dqn.loss: "l1" is not a choice (must be "mse" or "huber"))");
  CHECK(error_of(int_param("replay_capacity", 10)) == "accepted");  // >= batch: the plugin's
  CHECK(error_of(real_param("gamma", 1.0)) == "accepted");
}
