// The experiment engine through the public API (mrta/engine.hpp,
// mrta/sweep.hpp): cancellation, contained failures, progress, thread
// counts, and a sweep point against a run of the same values.
#include <doctest/doctest.h>

#include <mrta/mrtasim.hpp>
#include <mrta/policy.hpp>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "sweep.hpp"

namespace {

std::string fixture(const std::string& name) {
  return (std::filesystem::path(MRTASIM_FIXTURE_DIR) / ("mrta_" + name + ".so")).string();
}

mrta::Scenario scenario_from(const std::string& toml) {
  return mrta::parse_scenario(toml, "engine.toml");
}

// The baseline, shortened.
mrta::Scenario baseline(const std::vector<std::string>& overrides = {}) {
  mrta::ScenarioOptions options;
  options.overrides = {"cycles=120", "warmup=20"};
  options.overrides.insert(options.overrides.end(), overrides.begin(), overrides.end());
  return mrta::load_scenario(std::string(MRTASIM_SOURCE_DIR) + "/scenarios/baseline.toml", options);
}

mrta::ExperimentOptions options(std::size_t jobs, std::int64_t replications,
                                bool contained = true) {
  mrta::ExperimentOptions o;
  o.jobs = jobs;
  o.replications = replications;
  o.contain_failures = contained;
  return o;
}

mrta::RunSettings untimed() {
  mrta::RunSettings settings;
  settings.timing = false;
  return settings;
}

}  // namespace

TEST_CASE("engine: progress callbacks arrive one at a time and in order") {
  const mrta::PluginRegistry plugins;
  const mrta::Experiment experiment(baseline(), plugins, options(3, 3));
  std::vector<std::size_t> done;
  std::vector<std::size_t> totals;
  std::atomic<int> inside{0};
  bool overlapped = false;
  mrta::RunSettings settings = untimed();
  settings.progress = [&](const mrta::ProgressUpdate& update) {
    overlapped = overlapped || inside.fetch_add(1) != 0;
    done.push_back(update.done);
    totals.push_back(update.total);
    CHECK(update.what.find("replication") != std::string_view::npos);
    inside.fetch_sub(1);
  };
  const mrta::ExperimentResult result = experiment.run(settings);
  const std::size_t total = result.allocators.size() * 3;
  REQUIRE(done.size() == total);
  for (std::size_t i = 0; i < total; ++i) {
    CHECK(done[i] == i + 1);
    CHECK(totals[i] == total);
  }
  CHECK_FALSE(overlapped);
  CHECK_FALSE(result.cancelled);
}

TEST_CASE("engine: one thread and several give the same bytes, contained or not") {
  const mrta::PluginRegistry plugins;
  const mrta::Scenario scenario = baseline();
  const auto files = [&](std::size_t jobs, bool contained) {
    const mrta::Experiment experiment(scenario, plugins, options(jobs, 3, contained));
    return mrta::result_files(scenario, experiment.run(untimed()));
  };
  const auto one = files(1, true);
  const auto three = files(3, true);
  const auto in_process = files(2, false);
  REQUIRE(one.size() == 6);
  for (std::size_t i = 0; i < one.size(); ++i) {
    CAPTURE(one[i].name);
    CHECK(one[i].content == three[i].content);
    CHECK(one[i].content == in_process[i].content);
  }
}

TEST_CASE("engine: a crashing plugin fails its own runs only") {
  const mrta::PluginRegistry plugins;
  const mrta::Scenario scenario = scenario_from(
      "cycles = 40\nwarmup = 0\nrobots = 3\nseed = 7\nallocators = [\"local\", \"crash\"]\n"
      "[crash]\nplugin = \"" +
      fixture("crash") + "\"\nhow = \"segv\"\ncycle = 5\n");
  const mrta::Experiment experiment(scenario, plugins, options(2, 2));
  const mrta::ExperimentResult result = experiment.run(untimed());
  REQUIRE(result.failures.size() == 2);
  for (const mrta::RunFailure& failure : result.failures) {
    CHECK(failure.allocator == 1);
    CHECK(failure.message.find("SIGSEGV") != std::string::npos);
    CHECK(failure.message.find("crash") != std::string::npos);
  }
  CHECK(result.failures[0].replication == 0);
  CHECK(result.failures[1].replication == 1);
  for (std::size_t r = 0; r < 2; ++r) {
    REQUIRE(result.runs[r][0].has_value());
    CHECK(result.runs[r][0]->summary.arrived > 0);
    CHECK_FALSE(result.runs[r][1].has_value());
  }
  CHECK(result.describe(result.failures[1]).rfind("replication 1 (seed ", 0) == 0);
  CHECK_FALSE(result.cancelled);
}

TEST_CASE("engine: stop_starting between runs keeps what finished") {
  const mrta::PluginRegistry plugins;
  for (const bool contained : {true, false}) {
    CAPTURE(contained);
    const mrta::Experiment experiment(baseline(), plugins, options(1, 4, contained));
    mrta::RunSettings settings = untimed();
    settings.progress = [&](const mrta::ProgressUpdate& update) {
      if (update.done == 3) {
        settings.cancel.stop_starting();
      }
    };
    const mrta::ExperimentResult result = experiment.run(settings);
    CHECK(result.cancelled);
    CHECK(result.failures.empty());
    std::size_t finished = 0;
    for (const auto& replication : result.runs) {
      for (const auto& run : replication) {
        finished += run ? 1 : 0;
      }
    }
    CHECK(finished == 3);  // one thread: the three that finished, in order
    REQUIRE(result.runs[0][0].has_value());
    // What finished is what an uninterrupted run gives.
    const mrta::Experiment whole(baseline(), plugins, options(1, 1, contained));
    const mrta::ExperimentResult full = whole.run(untimed());
    CHECK(full.runs[0][0]->cycles == result.runs[0][0]->cycles);
  }
}

TEST_CASE("engine: cancel abandons a run in progress between cycles, in a child process too") {
  const mrta::PluginRegistry plugins;
  for (const bool contained : {true, false}) {
    CAPTURE(contained);
    // Far too long to finish while the test waits (seconds even on a fast
    // machine): only a cancel ends it.
    const mrta::Experiment experiment(baseline({"cycles=2000000", "allocators=[\"local\"]"}),
                                      plugins, options(1, 1, contained));
    mrta::RunSettings settings = untimed();
    // The run forks its runner's child at once; the canceller thread must
    // be past its start by then. A thread still starting holds allocator
    // locks (ASan's have no fork handlers in GCC 12), and a child forked
    // in that moment waits for them for ever.
    std::promise<void> started;
    std::future<void> canceller_started = started.get_future();
    std::thread canceller([token = settings.cancel, &started] {
      started.set_value();
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      token.cancel();
    });
    canceller_started.wait();
    const mrta::ExperimentResult result = experiment.run(settings);
    canceller.join();
    CHECK(result.cancelled);
    CHECK(result.failures.empty());
    CHECK_FALSE(result.runs[0][0].has_value());
    CHECK(settings.cancel.cancelled());
  }
}

TEST_CASE("engine: a sweep point gives the numbers of a run with the same values") {
  const mrta::PluginRegistry plugins;
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / "mrtasim_engine_point.toml";
  {
    std::ofstream out(file);
    out << "name = \"point\"\ncycles = 150\nwarmup = 30\nrobots = 5\nseed = 11\n"
           "allocators = [\"local\", \"auction\", \"central\"]\n";
  }
  mrta::SweepDefinition definition;
  definition.scenario_file = file;
  definition.vary = {"robots=4,6"};
  definition.replications = 2;
  definition.jobs = 1;
  const mrta::Campaign campaign(definition, plugins);
  REQUIRE(campaign.runs() == 4);
  mrta::RunSettings settings = untimed();
  for (std::size_t point = 0; point < 2; ++point) {
    mrta::ScenarioOptions scenario_options;
    scenario_options.overrides = {point == 0 ? "robots=4" : "robots=6"};
    const mrta::Scenario scenario = mrta::load_scenario(file, scenario_options);
    const mrta::Experiment experiment(scenario, plugins, options(1, 2));
    const mrta::ExperimentResult result = experiment.run(untimed());
    for (std::size_t r = 0; r < 2; ++r) {
      const auto record = mrta::sweep::parse_run(campaign.execute(point * 2 + r, settings));
      REQUIRE(record.has_value());
      CHECK(record->seed == result.seeds[r]);
      REQUIRE(record->outcomes.size() == 3);
      for (std::size_t a = 0; a < 3; ++a) {
        CAPTURE(point);
        CAPTURE(r);
        CAPTURE(a);
        REQUIRE(record->outcomes[a].ok);
        CHECK(record->outcomes[a].values == mrta::metric_values(result.runs[r][a]->summary));
      }
    }
  }
  std::filesystem::remove(file);
}

TEST_CASE("engine: bad input is refused by the constructor with its code and location") {
  const mrta::PluginRegistry plugins;
  mrta::Scenario scenario = baseline();
  scenario.allocators[0].plugin = "no_such_plugin";
  try {
    const mrta::Experiment experiment(scenario, plugins);
    FAIL("no error");
  } catch (const mrta::Error& error) {
    CHECK(error.code() == mrta::ErrorCode::BadInput);
    CHECK(std::string(error.what()).find("no_such_plugin") != std::string::npos);
  }
  try {
    scenario_from("cycles = 0\n");
    FAIL("no error");
  } catch (const mrta::Error& error) {
    CHECK(error.code() == mrta::ErrorCode::BadInput);
    CHECK(error.location().file == "engine.toml");
    CHECK(error.location().line == 1);
    CHECK(error.location().column == 10);
    CHECK(error.location().key == "cycles");
  }
  CHECK_THROWS_AS(mrta::Experiment(baseline(), plugins, options(1, 0)), mrta::Error);
}

TEST_CASE("engine: a registry with an explicit search path finds only what is on it") {
  const mrta::PluginRegistry empty(std::vector<std::filesystem::path>{MRTASIM_FIXTURE_DIR});
  CHECK_FALSE(empty.contains("local"));
  CHECK(empty.contains("crash"));
  CHECK_THROWS_AS(static_cast<void>(empty.find("local")), mrta::Error);
  const mrta::PluginRegistry plugins;
  const mrta::PluginDescription local = plugins.describe("local");
  CHECK(local.name == "local");
  CHECK(local.usable());
  const mrta::PluginDescription auction = plugins.describe("auction");
  CHECK(auction.answers_offers);
  bool listed = false;
  for (const mrta::PluginDescription& info : plugins.list()) {
    listed = listed || info.name == "dqn";
  }
  CHECK(listed);
}

TEST_CASE("engine: Campaign::execute with a new token each time (a child forked before it)") {
  const mrta::PluginRegistry plugins;
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / "mrtasim_engine_tokens.toml";
  {
    std::ofstream out(file);
    out << "name = \"tokens\"\ncycles = 60\nwarmup = 10\nrobots = 4\nallocators = [\"local\"]\n";
  }
  mrta::SweepDefinition definition;
  definition.scenario_file = file;
  definition.vary = {"robots=3,4"};
  definition.jobs = 1;
  const mrta::Campaign campaign(definition, plugins);
  std::vector<std::string> texts;
  for (std::size_t run = 0; run < 2; ++run) {
    // Each RunSettings has its own token, made after the first child.
    mrta::RunSettings settings = untimed();
    texts.push_back(campaign.execute(run, settings));
    const auto record = mrta::sweep::parse_run(texts.back());
    REQUIRE(record.has_value());
    CAPTURE(texts.back());
    CHECK(record->outcomes.at(0).ok);
  }
  // A token cancelled before the run: the run is no result.
  mrta::RunSettings cancelled = untimed();
  cancelled.cancel.cancel();
  CHECK_THROWS_AS(static_cast<void>(campaign.execute(0, cancelled)), mrta::Error);
  // And a fresh one again gives the first run's bytes.
  CHECK(campaign.execute(0, untimed()) == texts[0]);
  std::filesystem::remove(file);
}

TEST_CASE("engine: a sweep directory of another campaign is refused, also by status()") {
  const mrta::PluginRegistry plugins;
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / "mrtasim_engine_other_campaign";
  std::filesystem::remove_all(dir);
  const std::filesystem::path file = dir.string() + ".toml";
  const auto write_scenario = [&](int cycles) {
    std::ofstream out(file);
    out << "name = \"other\"\ncycles = " << cycles << "\nwarmup = 5\nallocators = [\"local\"]\n";
  };
  write_scenario(20);
  mrta::SweepDefinition definition;
  definition.scenario_file = file;
  definition.vary = {"robots=3,4"};
  definition.jobs = 1;
  mrta::SweepSettings settings;
  settings.out = dir;
  const mrta::SweepOutcome outcome = mrta::Campaign(definition, plugins).run(settings);
  CHECK(outcome.completed);
  CHECK(outcome.ran == 2);
  write_scenario(21);
  const mrta::Campaign other(definition, plugins);
  CHECK_THROWS_AS(static_cast<void>(other.status(dir, std::nullopt)), mrta::Error);
  CHECK_THROWS_AS(static_cast<void>(other.run(settings)), mrta::Error);
  CHECK(other.status(dir, std::nullopt, true).todo == 2);
  std::filesystem::remove_all(dir);
  std::filesystem::remove(file);
}

TEST_CASE("engine: the writers refuse a cancelled result") {
  const mrta::PluginRegistry plugins;
  const mrta::Scenario scenario = baseline();
  const mrta::Experiment experiment(scenario, plugins, options(1, 2));
  mrta::RunSettings settings = untimed();
  settings.cancel.stop_starting();
  const mrta::ExperimentResult result = experiment.run(settings);
  REQUIRE(result.cancelled);
  try {
    static_cast<void>(mrta::result_files(scenario, result));
    FAIL("no error");
  } catch (const mrta::Error& error) {
    CHECK(error.code() == mrta::ErrorCode::Cancelled);
  }
  CHECK_THROWS_AS(static_cast<void>(mrta::results_table(scenario, result)), mrta::Error);
}

TEST_CASE("engine: a Scenario changed in a program is checked before anything uses it") {
  const mrta::PluginRegistry plugins;
  mrta::Scenario scenario = baseline();
  scenario.max_per_cycle = -3;
  for (const auto& use : std::vector<std::function<void()>>{
           [&] { static_cast<void>(mrta::environment_trace_csv(scenario)); },
           [&] { mrta::check_allocator_tables(scenario, plugins); },
           [&] { const mrta::Experiment experiment(scenario, plugins); }}) {
    try {
      use();
      FAIL("no error");
    } catch (const mrta::Error& error) {
      CHECK(error.code() == mrta::ErrorCode::BadInput);
      CHECK(error.location().key == "tasks.max_per_cycle");
    }
  }
}

namespace {

// An allocator of the test program (PluginRegistry::add): `local` that
// counts its turns in the context it was registered with, here in this
// process's memory, so a run in a child process would leave it at zero.
struct TurnCount {
  std::atomic<long> turns{0};
  std::atomic<int> instances{0};
};

struct CountingLocal {
  const mrta_host* host;
  TurnCount* count;
};

void* counting_create(const mrta_host* host, const mrta_params* params,
                      const mrta_run_info* /*info*/, char* err, std::size_t cap) {
  auto* count = static_cast<TurnCount*>(host->create_context(params));
  if (count == nullptr) {
    std::snprintf(err, cap, "no context");
    return nullptr;
  }
  ++count->instances;
  return new CountingLocal{host, count};
}

mrta_status counting_turn(void* self, mrta_turn* handle) {
  auto& me = *static_cast<CountingLocal*>(self);
  ++me.count->turns;
  mrta::Turn turn(me.host, handle);
  for (const mrta_task& task : turn.pending()) {
    if (turn.fits(task)) {
      turn.run(task);
    } else {
      turn.postpone(task);
    }
  }
  return MRTA_OK;
}

mrta_policy counting_table(const char* name) {
  mrta_policy t{};
  t.abi_version = MRTA_ABI_VERSION;
  t.struct_size = sizeof(mrta_policy);
  t.name = name;
  t.description = "local, counting its turns";
  t.version = "1";
  t.create = counting_create;
  t.destroy = [](void* self) { delete static_cast<CountingLocal*>(self); };
  t.last_error = [](void*) { return ""; };
  t.robot_turn = counting_turn;
  return t;
}

}  // namespace

TEST_CASE("engine: an allocator of the program runs in this process beside the plugins") {
  mrta::PluginRegistry plugins;
  auto count = std::make_shared<TurnCount>();
  static const mrta_policy table = counting_table("counting");
  plugins.add(table, count);
  CHECK(plugins.contains("counting"));
  const mrta::PluginDescription described = plugins.describe("counting");
  CHECK(described.in_process);
  CHECK(described.file.empty());
  CHECK(described.description == "local, counting its turns");
  bool listed = false;
  for (const mrta::PluginDescription& p : plugins.list()) {
    listed = listed || (p.name == "counting" && p.in_process);
  }
  CHECK(listed);

  mrta::Scenario scenario = baseline({"allocators=[\"local\", \"counting\"]"});
  // contain_failures asks for child processes: the program's allocator stays here.
  const mrta::Experiment experiment(scenario, plugins, options(2, 3, /*contained=*/true));
  const mrta::ExperimentResult result = experiment.run(untimed());
  REQUIRE(result.failures.empty());
  CHECK(count->turns.load() == 3 * 120 * 7);
  CHECK(count->instances.load() == 1 + 3);  // the probe before anything runs, then one per run
  for (std::size_t r = 0; r < 3; ++r) {
    CHECK(mrta::metric_values(result.runs[r][1]->summary) ==
          mrta::metric_values(result.runs[r][0]->summary));
  }

  // A sweep runs plugins from files only.
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() /
      ("mrtasim_engine_counting_" + std::to_string(::getpid()) + ".toml");
  {
    std::ofstream out(file);
    out << "cycles = 50\nwarmup = 10\nallocators = [\"counting\"]\n";
  }
  mrta::SweepDefinition definition;
  definition.scenario_file = file;
  definition.vary = {"robots=4,6"};
  try {
    const mrta::Campaign campaign(definition, plugins);
    FAIL("a campaign with an allocator of the program was accepted");
  } catch (const mrta::Error& error) {
    CHECK(error.code() == mrta::ErrorCode::BadInput);
    CHECK(std::string(error.what()).find("lives in the calling program") != std::string::npos);
  }
  std::filesystem::remove(file);

  // A malformed table is refused as a plugin's would be.
  mrta_policy broken = counting_table("broken");
  broken.robot_turn = nullptr;
  try {
    plugins.add(broken);
    FAIL("a table without robot_turn was accepted");
  } catch (const mrta::Error& error) {
    CHECK(error.code() == mrta::ErrorCode::BadInput);
    CHECK(std::string(error.what()).find("robot_turn") != std::string::npos);
  }
}
