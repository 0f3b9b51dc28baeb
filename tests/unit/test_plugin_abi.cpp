// The policy ABI boundary: the loader and the host against deliberately
// broken plugins (tests/fixtures), parameter checks, and plugin lifetime.
// Every broken plugin must give a clear error naming the file and the
// reason, never a crash.
#include <dlfcn.h>
#include <doctest/doctest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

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
