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

TEST_CASE("impossible requests are refused and counted, the run stays like local") {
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

// A scenario running the fixture `name` as allocator "p" with `table_lines`
// in its table (the first of them on line 6).
Scenario fixture_scenario(const std::string& name, const std::string& table_lines) {
  return test::scenario_from("cycles = 2\nwarmup = 0\nrobots = 2\nallocators = [\"p\"]\n[p]\n" +
                             table_lines + "plugin = \"" + fixture(name) + "\"\n");
}

// The message prepare_allocator refuses `lines` with, or "accepted".
std::string limits_error(const std::string& name, const std::string& lines) {
  const Scenario scenario = fixture_scenario(name, lines);
  try {
    (void)prepare_allocator(scenario.allocators.at(0));
  } catch (const ScenarioError& error) {
    return error.what();
  }
  return "accepted";
}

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

TEST_CASE("declared limits: the host refuses a value outside them, naming the key") {
  // tests/fixtures/limits.c declares them in the raw C table.
  const auto error = [](const std::string& lines) { return limits_error("limits", lines); };
  SUBCASE("an integer range, both bounds included") {
    CHECK(error("count = 0\n") == "test.toml:6:9: p.count: 0 is out of range (must be 1..10)");
    CHECK(error("count = 11\n") == "test.toml:6:9: p.count: 11 is out of range (must be 1..10)");
    CHECK(error("count = 1\n") == "accepted");
    CHECK(error("count = 10\n") == "accepted");
    CHECK(error("count = 1.5\n") == "test.toml:6:9: p.count: expected an integer");
  }
  SUBCASE("a range of numbers, its minimum excluded; an integer reads as a number") {
    CHECK(error("rate = 0.0\n") == "test.toml:6:8: p.rate: 0 is out of range (must be in (0, 1])");
    CHECK(error("rate = 0\n") == "test.toml:6:8: p.rate: 0 is out of range (must be in (0, 1])");
    CHECK(error("rate = 1.25\n") ==
          "test.toml:6:8: p.rate: 1.25 is out of range (must be in (0, 1])");
    CHECK(error("rate = 1e-300\n") == "accepted");
    CHECK(error("rate = 1\n") == "accepted");
    CHECK(error("rate = nan\n") == "test.toml:6:8: p.rate: nan is not a finite number");
  }
  SUBCASE("a number the plugin lets be non-finite") {
    CHECK(error("wild = nan\n") == "accepted");
    CHECK(error("wild = -inf\n") == "accepted");
    CHECK(error("wild = 1e308\n") == "accepted");
  }
  SUBCASE("choices for a string, quoted with escapes") {
    CHECK(error("mode = \"c\"\n") == "accepted");
    CHECK(error("mode = \"d\"\n") ==
          R"(test.toml:6:8: p.mode: "d" is not a choice (must be one of "a", "b", or "c"))");
    CHECK(error("mode = \"a\\n\"\n") ==
          R"(test.toml:6:8: p.mode: "a\n" is not a choice (must be one of "a", "b", or "c"))");
    CHECK(error("mode = \"A\"\n") ==
          R"(test.toml:6:8: p.mode: "A" is not a choice (must be one of "a", "b", or "c"))");
  }
  SUBCASE("no limits: any value of the type") {
    CHECK(error("flag = true\nfree = -9223372036854775808\n") == "accepted");
  }
}

TEST_CASE("a plugin built before parameter limits still loads, and its numbers must be finite") {
  // Its struct_size ends before param_limits, and the bytes after it hold
  // an invalid pointer: the host reads the member as absent.
  const auto library = PluginLibrary::load(fixture("old_layout"));
  CHECK((library->table().param_limits == nullptr));
  CHECK(library->limits(0) == nullptr);
  CHECK(limits_error("old_layout", "rate = 1e300\ncount = -5\n") == "accepted");
  CHECK(limits_error("old_layout", "rate = nan\n") ==
        "test.toml:6:8: p.rate: nan is not a finite number");
  CHECK(limits_error("old_layout", "rate = inf\n") ==
        "test.toml:6:8: p.rate: inf is not a finite number");
  // And it runs.
  const Scenario scenario = fixture_scenario("old_layout", "rate = 2\n");
  RunOptions options;
  options.timing = false;
  const AllocatorResult result = simulate(scenario, scenario_trace(scenario, 1),
                                          prepare_allocator(scenario.allocators.at(0)), 1, options);
  CHECK(result.summary.arrived > 0);
}

TEST_CASE("the loader refuses malformed parameter limits") {
  const std::string message = load_error(fixture("bad_limits"));
  CHECK(has(message, fixture("bad_limits")));
  CHECK(has(message, "the limits of parameter 0 ('rate') are malformed: the range is empty"));
}

TEST_CASE("limits_text says what a parameter accepts") {
  mrta_param_limits l{};
  CHECK(limits_text(MRTA_PARAM_INT, nullptr).empty());
  CHECK(limits_text(MRTA_PARAM_INT, &l).empty());
  l.flags = MRTA_LIMIT_MIN;
  l.int_min = 1;
  CHECK(limits_text(MRTA_PARAM_INT, &l) == ">= 1");
  l.flags = MRTA_LIMIT_MAX | MRTA_LIMIT_MAX_EXCLUSIVE;
  l.max = 0.5;
  CHECK(limits_text(MRTA_PARAM_DOUBLE, &l) == "< 0.5");
  l.flags = MRTA_LIMIT_MIN | MRTA_LIMIT_MAX | MRTA_LIMIT_MAX_EXCLUSIVE;
  l.min = 0;
  l.max = 1;
  CHECK(limits_text(MRTA_PARAM_DOUBLE, &l) == "in [0, 1)");
  l.int_min = -3;
  l.int_max = 3;
  CHECK(limits_text(MRTA_PARAM_INT, &l) == "in [-3, 3)");
  const char* const two[] = {"x", "y"};
  mrta_param_limits choices{};
  choices.choices = two;
  choices.n_choices = 2;
  CHECK(limits_text(MRTA_PARAM_STRING, &choices) == R"("x" or "y")");
  choices.n_choices = 1;
  CHECK(limits_text(MRTA_PARAM_STRING, &choices) == R"("x")");
  CHECK(limits_text(MRTA_PARAM_BOOL, &choices).empty());
}

TEST_CASE("probe_allocator creates the allocator once, before any run") {
  SUBCASE("a create that fails is bad input naming the allocator and its table") {
    const Scenario scenario = fixture_scenario("create_fails", "");
    const PreparedAllocator prepared = prepare_allocator(scenario.allocators.at(0));
    const std::string message =
        message_of<ScenarioError>([&] { probe_allocator(scenario, prepared); });
    CHECK(message ==
          "test.toml:6:10: p: create failed: create_fails fixture: cannot serve 2 robots");
  }
  SUBCASE("the plugin's own checks run with the scenario's run info") {
    // dqn checks replay_capacity >= batch itself (no declared range can).
    const Scenario scenario = test::scenario_from(
        "cycles = 2\nwarmup = 0\nrobots = 2\nallocators = [\"dqn\"]\n[dqn]\nbatch = 32\n"
        "replay_capacity = 16\n");
    const PreparedAllocator prepared = prepare_allocator(scenario.allocators.at(0));
    CHECK(message_of<ScenarioError>([&] { probe_allocator(scenario, prepared); }) ==
          "test.toml:5:1: dqn: create failed: dqn: parameter 'replay_capacity' must be in "
          "batch..2^24 (got 16)");
  }
  SUBCASE("a cache probes each distinct allocator once") {
    const Scenario scenario = fixture_scenario("limits", "count = 2\n");
    const Scenario other = fixture_scenario("limits", "count = 3\n");
    const Scenario larger = test::scenario_from(
        "cycles = 2\nwarmup = 0\nrobots = 3\nallocators = [\"p\"]\n[p]\ncount = 2\nplugin = \"" +
        fixture("limits") + "\"\n");
    PluginCache plugins;
    ProbeCache probed;
    const auto probe = [&](const Scenario& s) {
      probe_allocator(s, prepare_allocator(s.allocators.at(0), &plugins), &probed);
    };
    probe(scenario);
    CHECK(probed.size() == 1);
    probe(scenario);
    CHECK(probed.size() == 1);
    probe(other);  // other parameters
    CHECK(probed.size() == 2);
    probe(larger);  // other run info
    CHECK(probed.size() == 3);
    Scenario reseeded = scenario;  // the seed alone does not count
    reseeded.seed = 99;
    probe(reseeded);
    CHECK(probed.size() == 3);
  }
}

TEST_CASE("check_allocator_state: load and save problems are found before the run") {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("mrtasim_state_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir / "sub");
  { std::ofstream(dir / "state") << "x\n"; }
  const auto error = [&](const std::string& plugin, const std::string& lines,
                         std::int64_t replications = 1) {
    const Scenario scenario =
        test::scenario_from("cycles = 2\nwarmup = 0\nrobots = 2\nallocators = [\"p\"]\n[p]\n" +
                            lines + "plugin = \"" + plugin + "\"\n");
    const PreparedAllocator prepared = prepare_allocator(scenario.allocators.at(0));
    try {
      check_allocator_state(prepared, replications);
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const std::string d = dir.string();
  const std::string params = fixture("params");  // save_state only
  const std::string dqn = find_plugin("dqn").string();
  CHECK(error(params, "save = \"" + d + "/new\"\n") == "accepted");
  CHECK(error(params, "save = \"" + d + "/missing/new\"\n") ==
        "test.toml:6:8: p.save: the directory " + d + "/missing does not exist");
  CHECK(error(params, "save = \"" + d + "/state/new\"\n") ==
        "test.toml:6:8: p.save: " + d + "/state is not a directory");
  CHECK(error(params, "save = \"" + d + "/sub\"\n") ==
        "test.toml:6:8: p.save: " + d + "/sub is a directory, not a file");
  CHECK(error(params, "load = \"" + d + "/state\"\n") ==
        "test.toml:6:8: p.load: the plugin of allocator 'p' cannot load state (it has no "
        "load_state)");
  CHECK(error(local_plugin(), "save = \"" + d + "/new\"\n") ==
        "test.toml:6:8: p.save: the plugin of allocator 'p' cannot save state (it has no "
        "save_state)");
  CHECK(error(dqn, "load = \"" + d + "/none\"\n") ==
        "test.toml:6:8: p.load: " + d + "/none does not exist");
  CHECK(error(dqn, "load = \"" + d + "/sub\"\n") ==
        "test.toml:6:8: p.load: " + d + "/sub is a directory, not a file");
  CHECK(error(dqn, "load = \"/dev/null\"\n") ==
        "test.toml:6:8: p.load: /dev/null is not a regular file");
  // load = save: one replication may, several may not (whatever the spelling).
  const std::string same = "load = \"" + d + "/state\"\nsave = \"" + d + "/sub/../state\"\n";
  CHECK(error(dqn, same, 1) == "accepted");
  CHECK(error(dqn, same, 2) ==
        "test.toml:7:8: p.save: `load` and `save` name the same file, which replication 0 would "
        "write while the other replications read it");
  CHECK(error(dqn, "load = \"" + d + "/state\"\nsave = \"" + d + "/other\"\n", 2) == "accepted");
  std::filesystem::remove_all(dir);
}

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
