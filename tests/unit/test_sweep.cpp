// The sweep engine (core/src/engine/sweep.hpp): run files that never read as valid
// unless whole, the manifest, run states, and the tables built from files.
#include <doctest/doctest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "output.hpp"
#include "scenario.hpp"
#include "sweep.hpp"
#include "version.hpp"

namespace fs = std::filesystem;
namespace sw = mrta::sweep;

namespace {

sw::RunRecord sample_record() {
  sw::RunRecord record;
  record.version = mrta::kVersion;
  record.fingerprint = "00112233aabbccdd";
  record.point = "0123456789abcdef";
  record.replication = 2;
  record.seed = std::numeric_limits<std::uint64_t>::max();
  sw::Outcome ok;
  ok.allocator = "local";
  ok.ok = true;
  ok.timed = true;
  for (std::size_t k = 0; k < mrta::summary_metrics().size(); ++k) {
    // Values that need all 17 digits, and exact integers.
    ok.values.push_back(k % 2 == 0 ? 0.1 * static_cast<double>(k) + 1.0 / 3.0
                                   : static_cast<double>(k * 1000));
  }
  sw::Outcome failed;
  failed.allocator = "odd name\\with\nnewline";
  failed.error = "cycle 3: robot_turn failed:\nsecond line";
  record.outcomes = {ok, failed};
  return record;
}

// A scratch directory removed at the end of the test.
struct ScratchDir {
  fs::path path;
  ScratchDir() {
    path = fs::temp_directory_path() / ("mrtasim_sweep_test_" +
                                        std::to_string(std::hash<std::string>{}(
                                            doctest::getContextOptions()->currentTest != nullptr
                                                ? doctest::getContextOptions()->currentTest->m_name
                                                : "x")) +
                                        "_" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path / "runs");
  }
  ~ScratchDir() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
};

sw::Manifest sample_manifest() {
  sw::Manifest m;
  m.version = mrta::kVersion;
  m.fingerprint = "00112233aabbccdd";
  m.scenario = "baseline";
  m.scenario_file = "baseline.toml";
  m.allocators = {"local", "auction"};
  m.replications = 2;
  m.keys = {"robots", "transfer.range"};
  m.where = "robots > 1";
  m.points = {{"aaaaaaaaaaaaaaaa", {"4", "area"}, {"4", "\"area\""}, 1, "1111111111111111"},
              {"bbbbbbbbbbbbbbbb",
               {"7", "all"},
               {"7", "\"all\""},
               18446744073709551615ULL,
               "2222222222222222"}};
  return m;
}

sw::RunRecord record_for(const sw::Manifest& m, std::size_t point, std::size_t replication,
                         double completed) {
  sw::RunRecord record;
  record.version = m.version;
  record.fingerprint = m.points[point].fingerprint;
  record.point = m.points[point].id;
  record.replication = replication;
  record.seed = 40 + replication;
  for (const std::string& name : m.allocators) {
    sw::Outcome o;
    o.allocator = name;
    o.ok = true;
    o.values.assign(mrta::summary_metrics().size(), 0.0);
    o.values[1] = completed;
    record.outcomes.push_back(o);
  }
  return record;
}

void write_run(const fs::path& dir, const sw::RunRecord& record) {
  mrta::write_atomically(sw::run_file(dir, record.point, record.replication),
                         sw::serialize(record));
}

}  // namespace

TEST_CASE("sweep: a run file reads back exactly what was written") {
  const sw::RunRecord record = sample_record();
  const std::string text = sw::serialize(record);
  std::string why;
  const auto back = sw::parse_run(text, &why);
  REQUIRE_MESSAGE(back.has_value(), why);
  CHECK(back->version == record.version);
  CHECK(back->fingerprint == record.fingerprint);
  CHECK(back->point == record.point);
  CHECK(back->replication == 2);
  CHECK(back->seed == record.seed);
  REQUIRE(back->outcomes.size() == 2);
  CHECK(back->outcomes[0].ok);
  CHECK(back->outcomes[0].timed);
  CHECK(back->outcomes[0].values == record.outcomes[0].values);  // bit for bit
  CHECK_FALSE(back->outcomes[1].ok);
  CHECK(back->outcomes[1].allocator == record.outcomes[1].allocator);
  CHECK(back->outcomes[1].error == record.outcomes[1].error);
  CHECK(sw::serialize(*back) == text);
}

TEST_CASE("sweep: a truncated or altered run file is never read as valid") {
  const std::string text = sw::serialize(sample_record());
  // Every prefix (what a crash mid-write could leave without the rename).
  for (std::size_t length = 0; length < text.size(); ++length) {
    CHECK_FALSE_MESSAGE(sw::parse_run(text.substr(0, length)).has_value(), "length ", length);
  }
  // Every single-byte change.
  for (std::size_t i = 0; i < text.size(); ++i) {
    std::string altered = text;
    altered[i] = static_cast<char>(altered[i] ^ 0x01);
    CHECK_FALSE_MESSAGE(sw::parse_run(altered).has_value(), "byte ", i);
  }
  std::string why;
  CHECK_FALSE(sw::parse_run(text + "extra\n", &why).has_value());
  CHECK(why.find("checksum") != std::string::npos);
}

TEST_CASE("sweep: the manifest round-trips through sweep.toml") {
  const ScratchDir dir;
  const sw::Manifest m = sample_manifest();
  mrta::write_atomically(dir.path / "sweep.toml", sw::manifest_toml(m));
  const sw::Manifest back = sw::read_manifest(dir.path / "sweep.toml");
  CHECK(back.version == m.version);
  CHECK(back.fingerprint == m.fingerprint);
  CHECK(back.scenario == m.scenario);
  CHECK(back.allocators == m.allocators);
  CHECK(back.replications == 2);
  CHECK(back.keys == m.keys);
  CHECK(back.where == m.where);
  REQUIRE(back.points.size() == 2);
  CHECK(back.points[1].id == m.points[1].id);
  CHECK(back.points[1].display == m.points[1].display);
  CHECK(back.points[1].toml == m.points[1].toml);
  CHECK(back.points[1].seed == m.points[1].seed);
  CHECK(back.points[1].fingerprint == m.points[1].fingerprint);
  CHECK(sw::manifest_toml(back) == sw::manifest_toml(m));
}

TEST_CASE("sweep: a bad manifest names the file and the key") {
  const ScratchDir dir;
  const fs::path file = dir.path / "sweep.toml";
  CHECK_THROWS_WITH_AS(sw::read_manifest(file), doctest::Contains("sweep.toml: no such file"),
                       mrta::ScenarioError);
  std::string text = sw::manifest_toml(sample_manifest());
  text.replace(text.find("replications = 2"), 16, "replications = 0");
  mrta::write_atomically(file, text);
  CHECK_THROWS_WITH_AS(sw::read_manifest(file),
                       doctest::Contains("replications: expected an integer >= 1"),
                       mrta::ScenarioError);
  mrta::write_atomically(file, "keys = [\n");
  CHECK_THROWS_WITH_AS(sw::read_manifest(file), doctest::Contains("sweep.toml:"),
                       mrta::ScenarioError);
}

TEST_CASE("sweep: run states: missing, done, stale and broken") {
  const ScratchDir dir;
  const sw::Manifest m = sample_manifest();
  CHECK(sw::run_status(dir.path, m, 0, 0).state == sw::RunState::Missing);
  write_run(dir.path, record_for(m, 0, 0, 10));
  CHECK(sw::run_status(dir.path, m, 0, 0).state == sw::RunState::Done);

  sw::RunRecord old = record_for(m, 0, 1, 10);
  old.version = "0.0.1";
  write_run(dir.path, old);
  const sw::RunStatus stale = sw::run_status(dir.path, m, 0, 1);
  CHECK(stale.state == sw::RunState::Stale);
  CHECK(stale.detail == "made by mrtasim 0.0.1");

  sw::RunRecord other = record_for(m, 1, 0, 10);
  other.fingerprint = "ffffffffffffffff";
  write_run(dir.path, other);
  CHECK(sw::run_status(dir.path, m, 1, 0).state == sw::RunState::Stale);

  sw::RunRecord fewer = record_for(m, 1, 1, 10);
  fewer.outcomes.pop_back();
  write_run(dir.path, fewer);
  CHECK(sw::run_status(dir.path, m, 1, 1).state == sw::RunState::Stale);

  // A valid file under another run's name.
  const sw::RunRecord moved = record_for(m, 0, 0, 10);
  mrta::write_atomically(sw::run_file(dir.path, m.points[1].id, 1), sw::serialize(moved));
  CHECK(sw::run_status(dir.path, m, 1, 1).state == sw::RunState::Broken);

  std::ofstream(sw::run_file(dir.path, m.points[1].id, 0)) << "mrtasim-sweep-run 1\nversion";
  const sw::RunStatus broken = sw::run_status(dir.path, m, 1, 0);
  CHECK(broken.state == sw::RunState::Broken);
  CHECK_FALSE(broken.detail.empty());
}

TEST_CASE("sweep: tables come from the run files, in campaign order") {
  const ScratchDir dir;
  const sw::Manifest m = sample_manifest();
  // Written out of order; replication 1 of point 1 missing.
  write_run(dir.path, record_for(m, 1, 0, 30));
  write_run(dir.path, record_for(m, 0, 1, 12));
  write_run(dir.path, record_for(m, 0, 0, 10));
  const sw::Tables tables = sw::build_tables(dir.path, m);
  CHECK(tables.done == 3);
  CHECK(tables.missing == 1);
  CHECK(tables.failures.empty());
  std::istringstream runs(tables.runs_csv);
  std::string line;
  std::getline(runs, line);
  CHECK(line.starts_with(
      "scenario,point,robots,transfer.range,replication,seed,mrtasim_version,allocator,arrived,"
      "completed,"));
  std::getline(runs, line);
  CHECK(line.starts_with("baseline,0,4,area,0,40," + std::string(mrta::kVersion) + ",local,0,10,"));
  std::getline(runs, line);
  CHECK(line.starts_with("baseline,0,4,area,0,40," + std::string(mrta::kVersion) + ",auction,"));
  std::getline(runs, line);
  CHECK(line.starts_with("baseline,0,4,area,1,41,"));
  CHECK(tables.aggregate_csv.find("baseline,0,4,area,local,completed,2,11.000000,1.414214,") !=
        std::string::npos);
  // One replication: the interval is the mean itself (stats::estimate).
  CHECK(tables.aggregate_csv.find(
            "baseline,1,7,all,auction,completed,1,30.000000,0.000000,30.000000,30.000000") !=
        std::string::npos);
  // Untimed runs leave the timing metrics empty (n = 0).
  CHECK(tables.aggregate_csv.find("baseline,0,4,area,local,decision_mean_us,0,,,,") !=
        std::string::npos);
  // Paired differences over the replications both allocators finished.
  CHECK(tables.paired_csv.starts_with(
      "scenario,point,robots,transfer.range,allocator_a,allocator_b,metric,n,mean_diff,sd_diff,"
      "ci95_low,ci95_high,welch_ci95_low,welch_ci95_high\n"));
  CHECK(tables.paired_csv.find("baseline,0,4,area,local,auction,completed,2,0.000000,0.000000,"
                               "0.000000,0.000000,") != std::string::npos);
  CHECK(tables.paired_csv.find("baseline,1,7,all,local,auction,completed,1,") != std::string::npos);
  // The same files give the same bytes.
  CHECK(sw::build_tables(dir.path, m).aggregate_csv == tables.aggregate_csv);
  CHECK(sw::build_tables(dir.path, m).paired_csv == tables.paired_csv);
}

TEST_CASE("CSV text fields are quoted (RFC 4180) when they need it, and only then") {
  CHECK(mrta::csv_field("local") == "local");
  CHECK(mrta::csv_field("a b;c'd") == "a b;c'd");
  CHECK(mrta::csv_field("a,b") == "\"a,b\"");
  CHECK(mrta::csv_field("say \"hi\"") == "\"say \"\"hi\"\"\"");
  CHECK(mrta::csv_field("line\nbreak") == "\"line\nbreak\"");
  // A carriage return alone broke the row of runs.csv.
  CHECK(mrta::csv_field("cr\rhere") == "\"cr\rhere\"");

  // Every table of a run: the scenario name and allocator names quoted.
  mrta::Scenario scenario;
  scenario.name = "odd,name\r";
  scenario.warmup = 0;
  mrta::AllocatorResult result;
  result.name = "a\"b";
  result.cycles.emplace_back();
  mrta::Replications reps;
  reps.scenario = &scenario;
  reps.allocators = {"a\"b", "plain"};
  reps.seeds = {1};
  reps.results = {{&result, nullptr}};
  const std::string quoted_scenario = "\"odd,name\r\"";
  const std::string quoted_allocator = "\"a\"\"b\"";
  CHECK(mrta::runs_csv(reps).find("\n" + quoted_scenario + ",1,0,") != std::string::npos);
  CHECK(mrta::runs_csv(reps).find("," + quoted_allocator + ",") != std::string::npos);
  CHECK(mrta::aggregate_csv(reps).find("\n" + quoted_scenario + "," + quoted_allocator +
                                       ",arrived,") != std::string::npos);
  CHECK(mrta::paired_csv(reps).find("\n" + quoted_scenario + "," + quoted_allocator +
                                    ",plain,arrived,") != std::string::npos);
  CHECK(mrta::cycles_all_csv(reps).find("\n0," + quoted_scenario + ",1," + quoted_allocator +
                                        ",0,") != std::string::npos);
  mrta::RunReport report;
  report.scenario = &scenario;
  report.seed = 1;
  report.results = {&result};
  CHECK(mrta::cycles_csv(report).find("\n" + quoted_scenario + ",1," + quoted_allocator + ",0,") !=
        std::string::npos);

  // A sweep's tables: varied values with a comma or a carriage return.
  const ScratchDir dir;
  sw::Manifest m = sample_manifest();
  m.points[0].display = {"4", "x,y"};
  m.points[1].display = {"7", "cr\rhere"};
  write_run(dir.path, record_for(m, 0, 0, 10));
  write_run(dir.path, record_for(m, 1, 0, 10));
  const sw::Tables tables = sw::build_tables(dir.path, m);
  CHECK(tables.runs_csv.find("\nbaseline,0,4,\"x,y\",0,40,") != std::string::npos);
  CHECK(tables.runs_csv.find("\nbaseline,1,7,\"cr\rhere\",0,40,") != std::string::npos);
  CHECK(tables.aggregate_csv.find("\nbaseline,1,7,\"cr\rhere\",local,") != std::string::npos);
  CHECK(tables.paired_csv.find("\nbaseline,1,7,\"cr\rhere\",local,auction,") != std::string::npos);
}

TEST_CASE("sweep: a failed allocator is reported and left out of the statistics") {
  const ScratchDir dir;
  sw::Manifest m = sample_manifest();
  m.replications = 1;
  sw::RunRecord record = record_for(m, 0, 0, 10);
  record.outcomes[1].ok = false;
  record.outcomes[1].values.clear();
  record.outcomes[1].error = "cycle 3: boom";
  write_run(dir.path, record);
  write_run(dir.path, record_for(m, 1, 0, 20));
  const sw::Tables tables = sw::build_tables(dir.path, m);
  REQUIRE(tables.failures.size() == 1);
  CHECK(tables.failures[0] ==
        "point 0 (robots=4, transfer.range=area) replication 0: auction: cycle 3: boom");
  CHECK(tables.aggregate_csv.find("baseline,0,4,area,auction,completed,0,,,,") !=
        std::string::npos);
  CHECK(tables.runs_csv.find(",auction,") != std::string::npos);  // point 1's row
  CHECK(tables.paired_csv.find("baseline,0,4,area,local,auction,completed,0,,,,,,") !=
        std::string::npos);
}

TEST_CASE("sweep: point ids depend on the assignments only") {
  sw::Point a;
  a.assignments = {{"robots", {"7", "7", 7.0, std::nullopt}}};
  sw::Point b = a;
  CHECK(sw::point_id(a) == sw::point_id(b));
  CHECK(sw::point_id(a).size() == 16);
  b.assignments[0].second.toml = "8";
  CHECK(sw::point_id(a) != sw::point_id(b));
  sw::Point c = a;
  c.assignments[0].first = "tasks.laxity";
  CHECK(sw::point_id(a) != sw::point_id(c));
  // Not on the order of the --vary options.
  sw::Point ab;
  ab.assignments = {{"robots", {"7", "7", 7.0, std::nullopt}},
                    {"tasks.laxity", {"3", "3", 3.0, std::nullopt}}};
  sw::Point ba;
  ba.assignments = {ab.assignments[1], ab.assignments[0]};
  CHECK(sw::point_id(ab) == sw::point_id(ba));
}

TEST_CASE("sweep: a point's fingerprint follows the files it reads") {
  const ScratchDir dir;
  const fs::path trace = dir.path / "t.csv";
  std::ofstream(trace) << "one\n";
  sw::PointSetup setup;
  setup.scenario.trace_file = trace;
  sw::FileDigests digests;
  const std::string first = sw::point_fingerprint("campaign", setup, digests);
  CHECK(first == sw::point_fingerprint("campaign", setup, digests));
  CHECK(first != sw::point_fingerprint("other campaign", setup, digests));
  std::ofstream(trace) << "two\n";
  sw::FileDigests fresh;
  CHECK(first != sw::point_fingerprint("campaign", setup, fresh));
  setup.scenario.trace_file.reset();
  CHECK(first != sw::point_fingerprint("campaign", setup, fresh));
}

TEST_CASE("sweep: the fingerprint follows the scenario file and the overrides") {
  const ScratchDir dir;
  const fs::path file = dir.path / "s.toml";
  std::ofstream(file) << "robots = 3\ncycles = 20\nwarmup = 5\n";
  const std::string base = sw::campaign_fingerprint(file, {});
  CHECK(base == sw::campaign_fingerprint(file, {}));
  CHECK(base != sw::campaign_fingerprint(file, {"tasks.laxity=3"}));
  std::ofstream(file) << "robots = 3\ncycles = 20\nwarmup = 6\n";
  CHECK(base != sw::campaign_fingerprint(file, {}));
}

TEST_CASE("sweep: write_atomically leaves no temporary file and replaces the old one") {
  const ScratchDir dir;
  const fs::path file = dir.path / "x.csv";
  mrta::write_atomically(file, "old\n");
  mrta::write_atomically(file, "new\n");
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  CHECK(line == "new");
  for (const auto& entry : fs::directory_iterator(dir.path)) {
    CHECK_FALSE(mrta::is_temporary_file(entry.path()));
  }
  CHECK(mrta::is_temporary_file(dir.path / ".x.csv.tmp.12.ab.0"));
  CHECK_FALSE(mrta::is_temporary_file(dir.path / "x.csv"));
  CHECK_THROWS_WITH_AS(mrta::write_atomically(dir.path / "no" / "such" / "x", "y"),
                       doctest::Contains("cannot create a temporary file"), std::runtime_error);
}
