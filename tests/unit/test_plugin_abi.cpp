// The policy ABI boundary: the loader and the host against deliberately
// broken plugins (tests/fixtures), parameter checks, and plugin lifetime.
// Every broken plugin must give a clear error naming the file and the
// reason, never a crash.
#include <dlfcn.h>
#include <doctest/doctest.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "plugin.hpp"
#include "support.hpp"

using namespace mrta;

namespace {

std::string fixture(const std::string& name) {
  return (std::filesystem::path(MRTASIM_FIXTURE_DIR) / plugin_file_name(name)).string();
}

// The in-tree `local` plugin, next to the test binary.
std::string local_plugin() {
  return find_plugin("local").string();
}

// The message of the E that `body` throws; fails the test when it throws none.
template <class E, class Body>
std::string message_of(Body body) {
  try {
    body();
  } catch (const E& error) {
    return error.what();
  }
  FAIL("no exception was thrown");
  return {};
}

bool has(const std::string& text, const std::string& fragment) {
  return text.find(fragment) != std::string::npos;
}

std::string load_error(const std::string& file) {
  return message_of<PluginError>([&] { (void)PluginLibrary::load(file); });
}

const char* kSmall = R"(
cycles = 8
warmup = 0
robots = 2
[areas]
count = 1
move_period = 0
[tasks]
min_per_cycle = 1
max_per_cycle = 3
)";

// Runs the plugin at `path` under the allocator name `name` on `scenario`'s
// own trace, invariants checked every cycle.
AllocatorResult run_plugin(const Scenario& scenario, const std::string& name,
                           const std::string& path) {
  AllocatorSpec spec;
  spec.name = name;
  spec.plugin = path;
  const PreparedAllocator prepared = prepare_allocator(spec);
  RunOptions options;
  options.check_invariants = true;
  options.timing = false;
  return simulate(scenario, scenario_trace(scenario, scenario.seed), prepared, scenario.seed,
                  options);
}

std::string run_error(const std::string& name) {
  const Scenario scenario = test::scenario_from(kSmall);
  return message_of<SimulationError>([&] { (void)run_plugin(scenario, name, fixture(name)); });
}

// Whether the dynamic loader still has `file` mapped (without loading it).
bool is_mapped(const std::string& file) {
  void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_NOLOAD);
  if (handle == nullptr) {
    return false;
  }
  dlclose(handle);
  return true;
}

}  // namespace

TEST_CASE("the loader refuses a missing file, naming it") {
  const std::string file = fixture("does_not_exist");
  const std::string message = load_error(file);
  CHECK(has(message, file));
  CHECK(has(message, "plugin file not found"));
}

TEST_CASE("the loader refuses a file that is not a shared library") {
  // mrta_garbage.so is a text file: dlopen fails, the loader reports it.
  const std::string file = fixture("garbage");
  REQUIRE(std::filesystem::exists(file));
  const std::string message = load_error(file);
  CHECK(has(message, file));
  CHECK(has(message, "cannot load the library"));
}

TEST_CASE("the loader refuses a library without the entry point") {
  const std::string message = load_error(fixture("no_entry"));
  CHECK(has(message, fixture("no_entry")));
  CHECK(has(message, "no entry point 'mrta_policy_entry'"));
}

TEST_CASE("the loader refuses an entry point that returns no table") {
  const std::string message = load_error(fixture("null_table"));
  CHECK(has(message, fixture("null_table")));
  CHECK(has(message, "returned no table"));
}

TEST_CASE("the loader refuses a table of another ABI version, naming both versions") {
  const std::string message = load_error(fixture("wrong_abi"));
  CHECK(has(message, fixture("wrong_abi")));
  CHECK(has(message, "ABI version 99"));
  CHECK(has(message, "speaks version " + std::to_string(MRTA_ABI_VERSION)));
}

TEST_CASE("the loader refuses a table smaller than the ABI requires") {
  const std::string message = load_error(fixture("small_table"));
  CHECK(has(message, fixture("small_table")));
  CHECK(has(message, "table of 8 bytes is smaller"));
}

TEST_CASE("the loader refuses a table without a required pointer") {
  const std::string message = load_error(fixture("missing_turn"));
  CHECK(has(message, fixture("missing_turn")));
  CHECK(has(message, "has no 'robot_turn'"));
}

TEST_CASE("the loader refuses a parameter spec of an unknown type") {
  // bad_params declares parameter 1 ("weird") with type 42.
  const std::string message = load_error(fixture("bad_params"));
  CHECK(has(message, fixture("bad_params")));
  CHECK(has(message, "parameter 1 of the table is malformed"));
}

TEST_CASE("prepare_allocator reports the loader's errors with the scenario location") {
  // A plugin named by path in the allocator's table: the message points at
  // the `plugin` key of the scenario and still names the file and reason.
  const Scenario scenario = test::scenario_from(R"(
cycles = 4
warmup = 0
allocators = ["x"]
[x]
plugin = ")" + fixture("wrong_abi") + R"("
)");
  const std::string message =
      message_of<PluginError>([&] { (void)prepare_allocator(scenario.allocators.at(0)); });
  CHECK(has(message, "test.toml:6:10: x.plugin: "));
  CHECK(has(message, fixture("wrong_abi")));
  CHECK(has(message, "ABI version 99"));
}

TEST_CASE("a plugin reporting MRTA_ERROR stops the run with its message and cycle") {
  const std::string message = run_error("failing");
  CHECK(message ==
        "allocator 'failing' at cycle 3: robot_turn failed: failing fixture: deliberate error at "
        "cycle 3");
}

TEST_CASE("a plugin whose create fails gives its message and file") {
  const std::string message = run_error("create_fails");
  CHECK(has(message, "allocator 'create_fails'"));
  CHECK(has(message, fixture("create_fails")));
  CHECK(has(message, "create failed: create_fails fixture: cannot serve 2 robots"));
}

TEST_CASE("an exception in a C++-layer plugin becomes MRTA_ERROR, not a crash") {
  const std::string message = run_error("throws");
  CHECK(message ==
        "allocator 'throws' at cycle 2: robot_turn failed: throws fixture: exception at cycle 2");
}

TEST_CASE("impossible requests are refused and counted; the run stays like local") {
  // The fixture throws if the host accepts any impossible request or answers
  // with another status than documented, so completing proves every refusal.
  const Scenario scenario = test::scenario_from(R"(
seed = 7
cycles = 60
warmup = 10
robots = 5
[areas]
count = 2
move_period = 5
[tasks]
min_per_cycle = 2
max_per_cycle = 12
)");
  const AllocatorResult impossible = run_plugin(scenario, "impossible", fixture("impossible"));
  const AllocatorResult local = run_plugin(scenario, "local", local_plugin());
  // Six refusals in every robot turn of the window, plus those that depend
  // on the queue (award out of range, run that does not fit, ...).
  const auto turns =
      static_cast<std::uint64_t>(scenario.cycles - scenario.warmup) * scenario.robots.size();
  CHECK(impossible.summary.invalid_actions >= 6 * turns);
  CHECK(local.summary.invalid_actions == 0);
  // The per-cycle counts (cycles.csv) add up to the window's total.
  std::uint64_t per_cycle = 0;
  for (const CycleRecord& record : impossible.cycles) {
    CHECK(record.invalid_actions >= 6 * scenario.robots.size());
    if (record.cycle >= scenario.warmup) {
      per_cycle += record.invalid_actions;
    }
  }
  CHECK(per_cycle == impossible.summary.invalid_actions);
  // Refused requests change nothing: the outcomes equal local's.
  CHECK(impossible.summary.arrived == local.summary.arrived);
  CHECK(impossible.summary.completed == local.summary.completed);
  CHECK(impossible.summary.failed == local.summary.failed);
  CHECK(impossible.summary.pending_at_end == local.summary.pending_at_end);
  CHECK(impossible.summary.window_completed == local.summary.window_completed);
  CHECK(impossible.summary.transfers_succeeded == 0);
  CHECK(impossible.summary.completed > 0);
}

TEST_CASE("plugin parameters: declared types are checked, values reach the plugin") {
  const std::string echo = (std::filesystem::temp_directory_path() /
                            ("mrtasim_params_" + std::to_string(::getpid()) + ".txt"))
                               .string();
  auto scenario_with = [&](const std::string& params) {
    return test::scenario_from(
        "cycles = 2\nwarmup = 0\nrobots = 1\nallocators = [\"p\"]\n[p]\n"
        "plugin = \"" +
        fixture("params") + "\"\nsave = \"" + echo + "\"\n" + params);
  };
  auto run_echo = [&](const std::string& params) {
    const Scenario scenario = scenario_with(params);
    const PreparedAllocator prepared = prepare_allocator(scenario.allocators.at(0));
    RunOptions options;
    options.timing = false;
    (void)simulate(scenario, scenario_trace(scenario, 1), prepared, 1, options);
    std::ifstream in(echo);
    std::stringstream text;
    text << in.rdbuf();
    std::filesystem::remove(echo);
    return text.str();
  };
  auto param_error = [&](const std::string& params) {
    const Scenario scenario = scenario_with(params);
    return message_of<ScenarioError>([&] { (void)prepare_allocator(scenario.allocators.at(0)); });
  };

  SUBCASE("defaults when unset") {
    CHECK(run_echo("") == "count=3 rate=0.5 verbose=false label=none\n");
  }
  SUBCASE("every type as declared; an integer is accepted for a number") {
    CHECK(run_echo("count = 7\nrate = 2\nverbose = true\nlabel = \"hi\"\n") ==
          "count=7 rate=2 verbose=true label=hi\n");
  }
  SUBCASE("an unknown parameter names the key, its location and what the plugin takes") {
    const std::string message = param_error("bogus = 1\n");
    CHECK(has(message, "test.toml:8:9: p.bogus: unknown parameter of allocator 'params'"));
    CHECK(has(message, "count, rate, verbose, label"));
  }
  SUBCASE("a number for an integer") {
    CHECK(param_error("count = 2.5\n") == "test.toml:8:9: p.count: expected an integer");
  }
  SUBCASE("a string for a boolean") {
    CHECK(param_error("verbose = \"yes\"\n") == "test.toml:8:11: p.verbose: expected a boolean");
  }
  SUBCASE("an integer for a string") {
    CHECK(param_error("label = 3\n") == "test.toml:8:9: p.label: expected a string");
  }
  SUBCASE("a boolean for a number") {
    CHECK(param_error("rate = false\n") == "test.toml:8:8: p.rate: expected a number");
  }
}

TEST_CASE("plugin listing info is readable from the table") {
  const auto params = PluginLibrary::load(fixture("params"));
  const mrta_policy& table = params->table();
  CHECK(table.abi_version == MRTA_ABI_VERSION);
  CHECK(table.struct_size == sizeof(mrta_policy));
  CHECK(std::string(table.name) == "params");
  CHECK(std::string(table.version) == "2.5");
  CHECK(std::string(table.description) == "echoes its parameters");
  REQUIRE(table.n_params == 4);
  CHECK(std::string(table.params[0].name) == "count");
  CHECK(table.params[0].type == MRTA_PARAM_INT);
  CHECK(std::string(table.params[1].default_value) == "0.5");
  CHECK(table.params[1].type == MRTA_PARAM_DOUBLE);
  CHECK(table.params[2].type == MRTA_PARAM_BOOL);
  CHECK(std::string(table.params[3].name) == "label");
  CHECK(table.params[3].type == MRTA_PARAM_STRING);
  // The optional capabilities the C++ layer filled in: save_state only.
  // (Double parentheses: doctest cannot print function pointers.)
  CHECK((table.save_state != nullptr));
  CHECK((table.load_state == nullptr));
  CHECK((table.answer == nullptr));
  CHECK((table.coordinator_turn == nullptr));

  const auto local = PluginLibrary::load(local_plugin());
  CHECK(std::string(local->table().name) == "local");
  CHECK(local->table().n_params == 0);
  CHECK(local->path() == local_plugin());
}

TEST_CASE("the library stays loaded while anything made from it lives") {
  // (`params`, because a library with STB_GNU_UNIQUE symbols, e.g. from
  // std::to_string, is never unloaded by glibc; `params` has none.)
  const std::string file = fixture("params");
  REQUIRE_FALSE(is_mapped(file));
  std::shared_ptr<const PluginLibrary> library = PluginLibrary::load(file);
  CHECK(is_mapped(file));
  // The prepared allocator shares the library: dropping the first handle
  // keeps the code mapped, and a whole run works through the copy.
  PreparedAllocator prepared;
  prepared.spec.name = "params";
  prepared.spec.plugin = file;
  prepared.library = library;
  library.reset();
  CHECK(is_mapped(file));
  const Scenario scenario = test::scenario_from(kSmall);
  RunOptions options;
  options.timing = false;
  const AllocatorResult result =
      simulate(scenario, scenario_trace(scenario, 1), prepared, 1, options);
  CHECK(result.summary.arrived > 0);
  CHECK(is_mapped(file));
  // The last owner gone, the library is unloaded.
  prepared.library.reset();
  CHECK_FALSE(is_mapped(file));
}

namespace {

// Allocator `name` with its table `table` (plugin and parameters; none when
// empty), run for 8 cycles on 3 robots in one area, all in range.
AllocatorResult run_spec(const std::string& name, const std::string& table = "") {
  const Scenario scenario = test::scenario_from(
      "allocators = [\"" + name +
      "\"]\ncycles = 8\nwarmup = 0\nrobots = 3\n[areas]\ncount = 1\nmove_period = 0\n"
      "[tasks]\nmin_per_cycle = 1\nmax_per_cycle = 3\n" +
      (table.empty() ? "" : "[" + name + "]\n" + table));
  const PreparedAllocator prepared = prepare_allocator(scenario.allocators.at(0));
  RunOptions options;
  options.check_invariants = true;
  options.timing = false;
  return simulate(scenario, scenario_trace(scenario, scenario.seed), prepared, scenario.seed,
                  options);
}

std::string spec_error(const std::string& name, const std::string& table) {
  return message_of<SimulationError>([&] { (void)run_spec(name, table); });
}

// throws_raw set to throw in `call` (tests/fixtures/throws_raw.cpp).
std::string raw_throw_error(const std::string& call, const std::string& extra = "") {
  return spec_error(
      "raw", "plugin = \"" + fixture("throws_raw") + "\"\nthrow_in = \"" + call + "\"\n" + extra);
}

}  // namespace

TEST_CASE("a C++ exception thrown through the raw C ABI is that allocator's error, per call") {
  const std::string through = " threw a C++ exception through the C ABI: throws_raw fixture: ";
  SUBCASE("robot_turn: the cycle and the robot whose turn it was") {
    const std::string message = raw_throw_error("robot_turn");
    CHECK(has(message, "allocator 'raw' at cycle 2: robot_turn of robot "));
    CHECK(has(message, through + "robot_turn at cycle 2"));
  }
  SUBCASE("answer, called inside another robot's offer") {
    const std::string message = raw_throw_error("answer");
    CHECK(has(message, "allocator 'raw' at cycle 2: answer of robot "));
    CHECK(has(message, through + "answer at cycle 2"));
  }
  SUBCASE("coordinator_turn") {
    CHECK(raw_throw_error("coordinator_turn") ==
          "allocator 'raw' at cycle 2: coordinator_turn of area 0" + through +
              "coordinator_turn at cycle 2");
  }
  SUBCASE("on_event (the void form), deep inside an update of the world") {
    CHECK(raw_throw_error("on_event") ==
          "allocator 'raw' at cycle 2: on_event" + through + "on_event at cycle 2");
  }
  SUBCASE("end_cycle (the void form)") {
    CHECK(raw_throw_error("end_cycle") ==
          "allocator 'raw' at cycle 2: end_cycle" + through + "end_cycle at cycle 2");
  }
  SUBCASE("create: the allocator and its file") {
    CHECK(raw_throw_error("create") ==
          "allocator 'raw' (" + fixture("throws_raw") + "): create" + through + "create");
  }
  SUBCASE("destroy, after a finished run: the run is failed, not its results kept") {
    CHECK(raw_throw_error("destroy") ==
          "allocator 'raw' at cycle 7: destroy" + through + "destroy");
  }
  SUBCASE("last_error, asked for the message of a failed robot_turn") {
    CHECK(raw_throw_error("last_error") ==
          "allocator 'raw' at cycle 2: robot_turn failed: no message (last_error" + through +
              "last_error)");
  }
  SUBCASE("save_state and load_state") {
    const std::string state = fixture("throws_raw");  // an existing file to `load`
    CHECK(raw_throw_error("load_state", "load = \"" + state + "\"\n") ==
          "allocator 'raw' at cycle 0: load_state" + through + "load_state");
    const std::string saved = (std::filesystem::temp_directory_path() /
                               ("mrtasim_raw_" + std::to_string(::getpid()) + ".state"))
                                  .string();
    CHECK(raw_throw_error("save_state", "save = \"" + saved + "\"\n") ==
          "allocator 'raw' at cycle 7: save_state" + through + "save_state");
  }
  SUBCASE("an exception that is not a std::exception") {
    const std::string message = raw_throw_error("robot_turn", "not_std = true\n");
    CHECK(has(message, "allocator 'raw' at cycle 2: robot_turn of robot "));
    CHECK(has(message, " threw a C++ exception (not a std::exception) through the C ABI"));
  }
  SUBCASE("the same plugin throwing nowhere runs to the end") {
    const AllocatorResult result =
        run_spec("raw", "plugin = \"" + fixture("throws_raw") + "\"\nthrow_in = \"none\"\n");
    CHECK(result.cycles.size() == 8);
  }
}

TEST_CASE("a C++-layer exception in on_event or end_cycle stops that allocator with its message") {
  const std::string plugin = "plugin = \"" + fixture("events_throw") + "\"\n";
  CHECK(spec_error("ev", plugin + "in = \"on_event\"\n") ==
        "allocator 'ev' at cycle 2: on_event failed: events_throw fixture: on_event at cycle 2");
  CHECK(spec_error("ev", plugin + "in = \"end_cycle\"\n") ==
        "allocator 'ev' at cycle 2: end_cycle failed: events_throw fixture: end_cycle at cycle 2");
}

TEST_CASE("the C++ layer fills every capability a class has, the checked event hooks too") {
  const auto library = PluginLibrary::load(fixture("signatures"));
  const mrta_policy& table = library->table();
  // (Double parentheses: doctest cannot print function pointers.)
  CHECK((table.answer != nullptr));
  CHECK((table.coordinator_turn != nullptr));
  CHECK((table.on_event != nullptr));
  CHECK((table.on_event_checked != nullptr));
  CHECK((table.end_cycle != nullptr));
  CHECK((table.end_cycle_checked != nullptr));
  CHECK((table.save_state != nullptr));
  CHECK((table.load_state != nullptr));
  // A raw C table that predates the checked hooks has them null.
  const auto raw = PluginLibrary::load(fixture("throws_raw"));
  CHECK((raw->table().on_event != nullptr));
  CHECK((raw->table().on_event_checked == nullptr));
  CHECK((raw->table().end_cycle_checked == nullptr));
}

TEST_CASE("a turn handle kept past its call is detected on its next use") {
  const std::string plugin = "plugin = \"" + fixture("stale_turn") + "\"\n";
  SUBCASE("a robot turn used in the next robot turn") {
    const std::string message = spec_error("stale", plugin + "keep = \"turn\"\n");
    CHECK(has(message,
              "allocator 'stale' at cycle 0: used a turn handle after its call returned, or one "
              "the host never gave it (in robot "));
    CHECK(has(message, "'s turn)"));
  }
  SUBCASE("an answer turn used in the next robot turn") {
    const std::string message = spec_error("stale", plugin + "keep = \"answer\"\n");
    CHECK(has(message, "allocator 'stale' at cycle 0: used a turn handle after its call returned"));
  }
}

TEST_CASE("refused requests are counted by status, with where the first one was") {
  const AllocatorResult impossible = run_spec("x", "plugin = \"" + fixture("impossible") + "\"\n");
  const Diagnostics& d = impossible.diagnostics;
  // Over the whole run, as cycles.csv counts them (warm-up is 0 here).
  std::uint64_t per_cycle = 0;
  for (const CycleRecord& record : impossible.cycles) {
    per_cycle += record.invalid_actions;
  }
  CHECK(d.refused_total() == per_cycle);
  CHECK(d.refused_total() == impossible.summary.invalid_actions);
  // The fixture's refusals of every turn (tests/fixtures/impossible.cpp).
  CHECK(d.refused[static_cast<std::size_t>(-MRTA_E_NOT_PENDING)] > 0);
  CHECK(d.refused[static_cast<std::size_t>(-MRTA_E_NO_OFFER)] > 0);
  CHECK(d.refused[static_cast<std::size_t>(-MRTA_E_NOT_ALLOWED)] > 0);
  CHECK(d.refused[static_cast<std::size_t>(-MRTA_E_OUT_OF_RANGE)] > 0);
  CHECK(d.refused[0] == 0);
  // Its first request of all: postpone of an unknown id in cycle 0.
  REQUIRE(d.first_refusal.has_value());
  CHECK(d.first_refusal->cycle == 0);
  CHECK(std::string(d.first_refusal->service) == "postpone");
  CHECK(std::string(d.first_refusal->turn) == "robot");
  CHECK(d.first_refusal->status == MRTA_E_NOT_PENDING);
  CHECK(d.first_refusal->robot >= 0);
  // It offers without an `answer`: nobody could ever bid.
  CHECK(d.offers_without_answer > 0);

  const AllocatorResult local = run_spec("local");
  CHECK(local.diagnostics.refused_total() == 0);
  CHECK_FALSE(local.diagnostics.first_refusal.has_value());
  CHECK(local.diagnostics.warnings("local", 1).empty());
}

TEST_CASE("an allocator that offers with an answer is not warned about offers") {
  const AllocatorResult auction = run_spec("auction");
  CHECK(auction.summary.messages > 0);  // it did offer
  CHECK(auction.diagnostics.offers_without_answer == 0);
}

TEST_CASE("diagnostics warnings: status names, counts, the first refusal, replications") {
  Diagnostics one;
  one.refused[static_cast<std::size_t>(-MRTA_E_NO_FIT)] = 3;
  one.refused[static_cast<std::size_t>(-MRTA_E_AT_DEADLINE)] = 1;
  one.first_refusal = Diagnostics::Refusal{5, 0, "answer", 2, 0, "postpone", MRTA_E_NOT_ALLOWED};
  one.offers_without_answer = 4;
  CHECK(one.warnings("x", 1) ==
        std::vector<std::string>{
            "allocator 'x' made 4 requests the host refused (MRTA_E_NO_FIT 3, "
            "MRTA_E_AT_DEADLINE 1); the first: postpone (MRTA_E_NOT_ALLOWED) in robot 2's answer "
            "to an offer at cycle 5",
            "allocator 'x' offered 4 tasks but has no answer: no robot can bid"});
  // Merged over replications: sums, and the first of the earliest one.
  Diagnostics none;
  Diagnostics other = one;
  other.first_refusal->cycle = 1;
  Diagnostics all;
  all.merge(none, 0);
  all.merge(one, 1);
  all.merge(other, 2);
  CHECK(all.refused_total() == 8);
  CHECK(all.warnings("x", 3).at(0) ==
        "allocator 'x' made 8 requests the host refused over 3 replications (MRTA_E_NO_FIT 6, "
        "MRTA_E_AT_DEADLINE 2); the first: postpone (MRTA_E_NOT_ALLOWED) in robot 2's answer to "
        "an offer at cycle 5 of replication 1");
  Diagnostics coordinator;
  coordinator.refused[0] = 1;
  coordinator.first_refusal = Diagnostics::Refusal{0, 0, "coordinator", -1, 1, "assign", -42};
  CHECK(coordinator.warnings("c", 1).at(0) ==
        "allocator 'c' made 1 request the host refused (other statuses 1); the first: assign "
        "(status -42) in the coordinator turn of area 1 at cycle 0");
  CHECK(status_name(MRTA_E_NO_FIT) == "MRTA_E_NO_FIT");
  CHECK(status_name(MRTA_E_AT_DEADLINE) == "MRTA_E_AT_DEADLINE");
}
