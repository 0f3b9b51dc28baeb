// `mrtasim sweep`: a resumable parameter campaign on threads, shards of a
// batch job, or the ranks of an MPI job (docs/sweeps.md, docs/cluster.md).
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "cli.hpp"
#include "file_lock.hpp"
#include "input_file.hpp"
#include "isolation.hpp"
#include "mpi_job.hpp"
#include "output.hpp"
#include "plugin.hpp"
#include "progress.hpp"
#include "sweep.hpp"
#include "sweep_spec.hpp"
#include "version.hpp"

namespace mrtasim {
namespace {

namespace fs = std::filesystem;
namespace sw = mrta::sweep;

// A campaign ready to run: its manifest and a prepared setup per point.
struct Campaign {
  sw::Manifest manifest;
  std::vector<sw::PointSetup> setups;
  bool dropped_save = false;  // some allocator had `save`, which a sweep ignores
};

struct CampaignTooLarge : std::runtime_error {
  using std::runtime_error::runtime_error;
};

Campaign prepare_campaign(const ScenarioArgs& args, const std::vector<std::string>& varies,
                          const std::vector<std::string>& zips, const std::string& where,
                          std::optional<std::int64_t> replications, std::size_t jobs,
                          std::uint64_t memory, bool in_process) {
  std::vector<sw::Axis> axes;
  axes.reserve(varies.size());
  for (const std::string& vary : varies) {
    axes.push_back(sw::parse_vary(vary));
  }
  std::vector<std::string> keys;
  keys.reserve(axes.size());
  for (const sw::Axis& axis : axes) {
    keys.push_back(axis.key);
  }
  std::optional<sw::Condition> condition;
  if (!where.empty()) {
    condition = sw::Condition::parse(where, keys);
  }
  const std::vector<sw::Point> points = sw::expand(axes, zips, condition);
  const std::vector<std::string> base = scenario_overrides(args);

  // The fingerprint reads the scenario file: refuse a directory or a device
  // (which would be read forever) before that.
  mrta::read_input_file(args.file, "scenario", mrta::kMaxScenarioBytes);

  Campaign campaign;
  sw::Manifest& m = campaign.manifest;
  m.version = mrta::kVersion;
  m.fingerprint = sw::campaign_fingerprint(args.file, base);
  m.scenario_file = fs::path(args.file).filename().string();
  m.keys = keys;
  m.where = where;
  mrta::PluginCache plugins;
  mrta::ProbeCache probed;
  sw::FileDigests digests;
  for (std::size_t p = 0; p < points.size(); ++p) {
    const sw::Point& point = points[p];
    sw::Manifest::PointEntry entry;
    entry.id = sw::point_id(point);
    std::vector<std::string> overrides = base;
    for (const auto& [key, value] : point.assignments) {
      overrides.push_back(fmt::format("{}={}", key, value.toml));
      entry.display.push_back(value.display);
      entry.toml.push_back(value.toml);
    }
    m.points.push_back(entry);
    sw::PointSetup setup;
    try {
      setup.scenario = mrta::load_scenario(args.file, scenario_options(overrides));
      std::vector<std::string> names;
      for (const mrta::AllocatorSpec& spec : setup.scenario.allocators) {
        names.push_back(spec.name);
        mrta::PreparedAllocator prepared = mrta::prepare_allocator(spec, &plugins);
        if (prepared.spec.save_state) {
          // Every run of the campaign would write the same file.
          prepared.spec.save_state.reset();
          campaign.dropped_save = true;
        }
        mrta::check_allocator_state(prepared, replications.value_or(setup.scenario.replications));
        setup.allocators.push_back(std::move(prepared));
      }
      // Every point's allocators are created once before any run starts or
      // anything is written (also for --dry-run), each distinct one once.
      for (const mrta::PreparedAllocator& prepared : setup.allocators) {
        mrta::probe_allocator(setup.scenario, prepared, &probed, in_process);
      }
      check_unlisted(setup.scenario, &plugins);
      if (p == 0) {
        m.allocators = names;
        m.scenario = setup.scenario.name;
        const std::int64_t n = replications.value_or(setup.scenario.replications);
        // Checked before anything is sized by it (points x replications).
        if (static_cast<std::uint64_t>(n) > sw::kMaxRuns / points.size()) {
          throw CampaignTooLarge(
              fmt::format("{} points x {} replications is more than the limit of {} runs",
                          points.size(), n, sw::kMaxRuns));
        }
        m.replications = static_cast<std::size_t>(n);
      } else if (names != m.allocators) {
        throw mrta::ScenarioError(
            "its allocators differ from point 0's: every point must run the same allocators "
            "(vary their parameters instead)");
      }
      // Before the point's trace is read or anything is sized by it.
      mrta::MemoryPlan plan = run_plan(setup.scenario, 1, jobs);
      plan.command = mrta::MemoryPlan::Command::Sweep;
      plan.replications = m.replications;
      plan.points = points.size();
      check_memory(setup.scenario, plan, memory, replications ? "--replications" : "");
      if (setup.scenario.trace_file) {
        setup.file_trace = mrta::read_trace(*setup.scenario.trace_file, setup.scenario);
      }
    } catch (const CampaignTooLarge& error) {
      throw mrta::ScenarioError(error.what());  // about the campaign, not the point
    } catch (const mrta::ScenarioError& error) {
      throw mrta::ScenarioError(
          fmt::format("sweep point {} ({}): {}", p, sw::describe_point(m, p), error.what()));
    } catch (const mrta::PluginError& error) {
      throw mrta::ScenarioError(
          fmt::format("sweep point {} ({}): {}", p, sw::describe_point(m, p), error.what()));
    }
    m.points.back().seed = setup.scenario.seed;
    m.points.back().fingerprint = sw::point_fingerprint(m.fingerprint, setup, digests);
    campaign.setups.push_back(std::move(setup));
  }
  return campaign;
}

// --shard K/N, or from a Slurm job array; nullopt for the whole campaign.
struct Shard {
  std::size_t index = 0;  // 0-based
  std::size_t count = 1;
  std::string source;
};

std::optional<Shard> shard_option(const std::string& text) {
  const auto parse_size = [](const std::string& value, std::size_t& out) {
    if (value.empty() || value.find_first_not_of("0123456789") != std::string::npos ||
        value.size() > 9) {
      return false;
    }
    out = std::stoul(value);
    return true;
  };
  Shard shard;
  if (!text.empty()) {
    const std::size_t slash = text.find('/');
    std::size_t k = 0;
    if (slash == std::string::npos || !parse_size(text.substr(0, slash), k) ||
        !parse_size(text.substr(slash + 1), shard.count) || shard.count < 1 || k < 1 ||
        k > shard.count) {
      throw mrta::ScenarioError(
          fmt::format("--shard '{}': expected K/N with 1 <= K <= N, e.g. --shard 2/8", text));
    }
    shard.index = k - 1;
    shard.source = fmt::format("--shard {}", text);
  } else {
    const char* id = std::getenv("SLURM_ARRAY_TASK_ID");
    const char* count = std::getenv("SLURM_ARRAY_TASK_COUNT");
    if (id == nullptr || count == nullptr) {
      return std::nullopt;
    }
    // Array indices need not start at 0 or be contiguous (--array=1-16:3):
    // the shard is the task's position in the array.
    const char* min = std::getenv("SLURM_ARRAY_TASK_MIN");
    const char* step = std::getenv("SLURM_ARRAY_TASK_STEP");
    std::size_t task = 0;
    std::size_t first = 0;
    std::size_t stride = 1;
    if (!parse_size(id, task) || !parse_size(count, shard.count) || shard.count < 1 ||
        (min != nullptr && !parse_size(min, first)) ||
        (step != nullptr && (!parse_size(step, stride) || stride < 1)) || task < first ||
        (task - first) % stride != 0 || (task - first) / stride >= shard.count) {
      throw mrta::ScenarioError(fmt::format(
          "SLURM_ARRAY_TASK_ID={} with SLURM_ARRAY_TASK_COUNT={} (MIN {}, STEP {}) does not give "
          "a shard; pass --shard K/N",
          id, count, min != nullptr ? min : "unset", step != nullptr ? step : "unset"));
    }
    shard.index = (task - first) / stride;
    shard.source = fmt::format("SLURM_ARRAY_TASK_ID={}", id);
  }
  if (shard.count == 1) {
    if (text.empty()) {
      // `sbatch --array=13` (one task resubmitted) says COUNT=1: the task
      // cannot know its slice of the original array.
      std::cerr << fmt::format(
          "mrtasim: warning: a job array of one task ({}): running the whole campaign (pass "
          "--shard K/N to run one slice)\n",
          shard.source);
    }
    return std::nullopt;
  }
  return shard;
}

bool in_shard(const std::optional<Shard>& shard, std::size_t run) {
  // Interleaved, so every shard gets a mix of points (fast and slow).
  return !shard || run % shard->count == shard->index;
}

// Ctrl-C (or SIGTERM) once: start no new run, finish those in progress.
// Twice: the default action, at once.
std::atomic<bool> stop_requested{false};

extern "C" void on_stop_signal(int signal) {
  stop_requested.store(true);
  std::signal(signal, SIG_DFL);
  constexpr std::string_view kMessage =
      "\nmrtasim: stopping after the runs in progress (again to stop at once; finished runs are "
      "kept)\n";
  [[maybe_unused]] const auto written = ::write(STDERR_FILENO, kMessage.data(), kMessage.size());
}

// Runs `todo` on `jobs` threads; returns false when stopped by a signal.
bool run_threaded(const std::vector<std::size_t>& todo, std::size_t jobs,
                  const std::function<std::string(std::size_t)>& compute,
                  const std::function<void(std::size_t, const std::string&)>& store) {
  std::atomic<std::size_t> next{0};
  std::mutex failure_mutex;
  std::exception_ptr failure;
  const auto worker = [&] {
    for (;;) {
      if (stop_requested.load()) {
        return;
      }
      const std::size_t i = next.fetch_add(1);
      if (i >= todo.size()) {
        return;
      }
      try {
        store(todo[i], compute(todo[i]));
      } catch (...) {
        const std::lock_guard lock(failure_mutex);
        if (!failure) {
          failure = std::current_exception();
        }
        next.store(todo.size());
        return;
      }
    }
  };
  stop_requested.store(false);
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  std::vector<std::thread> threads;
  for (std::size_t t = 1; t < std::min(jobs, todo.size()); ++t) {
    threads.emplace_back(worker);
  }
  worker();
  for (std::thread& thread : threads) {
    thread.join();
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  if (failure) {
    std::rethrow_exception(failure);
  }
  return !stop_requested.load();
}

std::string points_listing(const sw::Manifest& m) {
  std::vector<std::size_t> widths;
  widths.reserve(m.keys.size());
  for (std::size_t k = 0; k < m.keys.size(); ++k) {
    std::size_t width = m.keys[k].size();
    for (const auto& point : m.points) {
      width = std::max(width, point.display[k].size());
    }
    widths.push_back(width);
  }
  // Left-aligned columns; the last one unpadded (no trailing blanks).
  const auto row = [&](std::string first, const auto& cell) {
    for (std::size_t k = 0; k < m.keys.size(); ++k) {
      first += fmt::format("  {:<{}}", cell(k), k + 1 == m.keys.size() ? 0 : widths[k]);
    }
    return first + "\n";
  };
  std::string out = row("point", [&](std::size_t k) { return m.keys[k]; });
  for (std::size_t p = 0; p < m.points.size(); ++p) {
    out += row(fmt::format("{:>5}", p), [&](std::size_t k) { return m.points[p].display[k]; });
  }
  return out;
}

// Removes what killed writers left behind. A temporary file lives only for
// the moment of one write, so one older than an hour is nobody's, while a
// younger one may belong to a shard writing beside us.
void remove_temporaries(const fs::path& dir) {
  constexpr auto kAbandoned = std::chrono::hours(1);
  const auto now = fs::file_time_type::clock::now();
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(dir, error)) {
    std::error_code time_error;
    const auto written = fs::last_write_time(entry.path(), time_error);
    if (mrta::is_temporary_file(entry.path()) && !time_error && now - written > kAbandoned) {
      fs::remove(entry.path(), error);
    }
  }
}

// Writes the tables of `dir` from its run files; prints what they hold.
int write_tables(const fs::path& dir, const sw::Manifest& manifest, bool quiet) {
  const sw::Tables tables = sw::build_tables(dir, manifest);
  mrta::write_atomically(dir / "runs.csv", tables.runs_csv);
  mrta::write_atomically(dir / "aggregate.csv", tables.aggregate_csv);
  mrta::write_atomically(dir / "paired.csv", tables.paired_csv);
  constexpr std::size_t kShown = 10;
  for (std::size_t i = 0; i < std::min(kShown, tables.failures.size()); ++i) {
    std::cerr << "mrtasim: failed: " << tables.failures[i] << "\n";
  }
  if (tables.failures.size() > kShown) {
    std::cerr << fmt::format("mrtasim: ... and {} more failed runs (see their files in {})\n",
                             tables.failures.size() - kShown, (dir / "runs").string());
  }
  if (tables.missing > 0) {
    std::cerr << fmt::format(
        "mrtasim: {} of {} runs are not finished; the tables hold the other {}\n", tables.missing,
        manifest.runs(), tables.done);
  }
  if (!quiet) {
    std::cout << fmt::format(
        "wrote runs.csv, aggregate.csv and paired.csv ({} of {} runs) into {}\n", tables.done,
        manifest.runs(), dir.string());
  }
  return tables.missing == 0 && tables.failures.empty() ? kExitOk : kExitRunFailed;
}

int collect(const fs::path& dir, bool quiet) {
  const sw::Manifest manifest = sw::read_manifest(dir / "sweep.toml");
  remove_temporaries(dir / "runs");
  return write_tables(dir, manifest, quiet);
}

constexpr const char* kSynopsis =
    "usage: mrtasim sweep SCENARIO --vary KEY=VALUES... [--zip K1,K2]... [--where EXPR]\n"
    "                     [--set K=V]... [--seed N] [--allocators a,b] [--replications N]\n"
    "                     [--jobs J] [--max-memory SIZE] [--shard K/N] [--out DIR] [--dry-run]\n"
    "                     [--force]\n"
    "       mrtasim sweep --collect DIR\n"
    "\n"
    "Runs every point of the campaign (the product of the --vary values, filtered by --where)\n"
    "for each replication; each (point, replication) runs every allocator on one trace and is\n"
    "kept as one file in DIR/runs/. Running the same command again resumes: finished runs are\n"
    "kept, missing or damaged ones run. runs.csv, aggregate.csv and paired.csv are rebuilt\n"
    "from the run files. Under mpirun, rank 0 deals the runs out to the other ranks.\n"
    "See docs/sweeps.md and docs/cluster.md.\n"
    "\n"
    "VALUES: a list 7,14,20 | a range 8..20:4 (step; 8..20 is step 1) | 1e-4..1e-1:*10\n"
    "(geometric) | 1e-4..1e-1:log4 (4 log-spaced points). Values are TOML (a bare word is a\n"
    "string), e.g. --vary transfer.range=area,all --vary dqn.learning_rate=1e-4,1e-3.\n"
    "EXPR: e.g. 'tasks.max_per_cycle >= robots && robots % 2 == 1'.";

struct SweepOptions {
  ScenarioArgs args;
  std::vector<std::string> varies;
  std::vector<std::string> zips;
  std::string where;
  std::string out;
  std::string collect_dir;
  std::string shard_text;
  bool dry_run = false;
  bool force = false;
  bool timing = false;
  bool check_invariants = false;
  bool in_process = false;
  bool quiet = false;
  std::size_t jobs = 1;
  std::uint64_t memory = 0;  // --max-memory
  std::optional<std::int64_t> replications;
  std::optional<Shard> shard;
};

int run_campaign(const SweepOptions& o, const MpiJob* mpi);

}  // namespace

int command_sweep(const std::vector<std::string>& argv) {
  SweepOptions o;
  ScenarioArgs& args = o.args;
  po::options_description options("sweep options");
  options.add_options()("scenario", po::value(&args.file), "scenario file (TOML)")(
      "vary", po::value(&o.varies)->composing(),
      "a varied scenario key: --vary KEY=VALUES (repeatable; the campaign is their product)")(
      "zip", po::value(&o.zips)->composing(),
      "varied keys that go together, element by element: --zip robots,tasks.max_per_cycle "
      "(repeatable)")("where", po::value(&o.where),
                      "keep only the points where EXPR is true, e.g. 'tasks.max_per_cycle >= "
                      "robots'")("out,o", po::value(&o.out),
                                 "result directory (default: results/<scenario name>-sweep)")(
      "dry-run,n", po::bool_switch(&o.dry_run),
      "list the points and the number of runs (and how many are already done); run nothing")(
      "force", po::bool_switch(&o.force),
      "redo the runs of DIR made by another mrtasim version or from other inputs (scenario, "
      "--set values, trace, state or plugin files); otherwise they are refused")(
      "shard", po::value(&o.shard_text),
      "run only the K-th of N disjoint slices of the campaign (default from "
      "SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT when set); then --collect DIR")(
      "collect", po::value(&o.collect_dir),
      "build runs.csv, aggregate.csv and paired.csv of the sweep in DIR from its run files "
      "(after shards)")(
      "timing", po::bool_switch(&o.timing),
      "measure wall-clock decision times (off by default: they depend on the load of the "
      "machine, and every other output is byte-identical)")(
      "check-invariants", po::bool_switch(&o.check_invariants),
      "check the model's invariants after every cycle (always on in debug builds)")(
      "in-process", po::bool_switch(&o.in_process), kInProcessHelp)(
      "quiet,q", po::bool_switch(&o.quiet), "print nothing but errors (and no progress)");
  add_replications_option(options);
  add_memory_option(options);
  add_jobs_option(options,
                  "runs in parallel on this machine (default: the number of hardware threads); the "
                  "results do not depend on it");
  add_scenario_options(options, args);
  po::positional_options_description positional;
  positional.add("scenario", 1);
  po::variables_map vm;
  if (!parse(argv, kSynopsis, options, positional, vm)) {
    return kExitOk;
  }
  if (!o.collect_dir.empty()) {
    if (!args.file.empty() || !o.varies.empty()) {
      throw mrta::ScenarioError(
          "--collect DIR reads the campaign from DIR/sweep.toml: give no scenario or --vary");
    }
    return collect(o.collect_dir, o.quiet);
  }
  if (args.file.empty()) {
    throw mrta::ScenarioError("sweep: give a SCENARIO file (or --collect DIR)");
  }
  if (o.varies.empty()) {
    throw mrta::ScenarioError(
        "sweep: give at least one --vary KEY=VALUES (e.g. --vary robots=7,14,20)");
  }
  o.jobs = jobs_option(vm);
  if (!o.in_process && mrta::kContainedRunsNeedOneThread) {
    o.jobs = 1;  // see isolation.hpp
  }
  o.memory = memory_limit(vm);
  o.replications = replications_option(vm);
  o.shard = shard_option(o.shard_text);
  if (!started_as_mpi_rank()) {
    return run_campaign(o, nullptr);
  }
  if (o.shard) {
    throw mrta::ScenarioError(
        fmt::format("{} cannot be combined with an MPI job: the ranks already split the campaign",
                    o.shard->source));
  }
  // Under mpirun every rank reads and checks the same campaign; only rank 0
  // touches the result directory. No exception may leave while MPI is up
  // (Boost.MPI would abort the job), so errors are reported here.
  const MpiJob mpi;
  try {
    // A launcher's job of one rank has no worker to deal to.
    return run_campaign(o, mpi.size() > 1 ? &mpi : nullptr);
  } catch (...) {
    const Failure failure = describe_failure("sweep", std::current_exception());
    if (mpi.rank() == 0) {
      std::cerr << failure.message << "\n";
    }
    return failure.status;
  }
}

namespace {

int run_campaign(const SweepOptions& o, const MpiJob* mpi) {
  const ScenarioArgs& args = o.args;
  const bool leader = !mpi || mpi->rank() == 0;
  Campaign campaign;
  std::exception_ptr prepare_error;
  try {
    campaign = prepare_campaign(args, o.varies, o.zips, o.where, o.replications, o.jobs, o.memory,
                                o.in_process);
  } catch (...) {
    prepare_error = std::current_exception();
  }
  if (mpi && !mpi->all(!prepare_error)) {
    if (!leader) {
      return kExitBadInput;  // rank 0 reports it (or another rank's own message)
    }
    if (!prepare_error) {
      throw mrta::ScenarioError("another rank of the MPI job could not prepare the campaign");
    }
  }
  if (prepare_error) {
    std::rethrow_exception(prepare_error);
  }
  // Every rank must run the same campaign from the same files (a host with
  // another copy of the scenario or a plugin would mix two campaigns).
  if (mpi && !mpi->same_everywhere(sw::manifest_toml(campaign.manifest))) {
    if (!leader) {
      return kExitBadInput;
    }
    throw mrta::ScenarioError(
        "the ranks of the MPI job prepared different campaigns: every host needs the same "
        "scenario, trace, state and plugin files");
  }
  const sw::Manifest& manifest = campaign.manifest;
  const std::size_t n_runs = manifest.runs();
  const std::size_t replications = manifest.replications;

  mrta::RunOptions run_options;
  run_options.timing = o.timing;
  run_options.check_invariants = run_options.check_invariants || o.check_invariants;
  // A child process per thread (or MPI worker) runs its simulations, made
  // after the campaign it runs, ended before it.
  std::optional<mrta::RunnerPool> runners;
  if (!o.in_process) {
    runners.emplace();
  }
  const auto compute = [&](std::size_t run) {
    const std::size_t point = run / replications;
    return sw::serialize(sw::execute(campaign.setups.at(point), manifest, point, run % replications,
                                     run_options, runners ? &runners->local() : nullptr));
  };
  if (mpi && !leader) {
    mpi->work(compute);
    return kExitOk;
  }
  const fs::path dir =
      o.out.empty() ? fs::path("results") / (manifest.scenario + "-sweep") : fs::path(o.out);
  const fs::path manifest_file = dir / "sweep.toml";
  // Two sweeps into one directory (docs/sweeps.md): a short exclusive lock
  // while the manifest is compared and written, and for the whole campaign a
  // shared lock on sweep.running, which processes of one campaign (shards)
  // hold together and which keeps any other campaign out.
  std::optional<mrta::FileLock> manifest_lock;
  std::optional<mrta::FileLock> running_lock;
  if (!o.dry_run) {
    fs::create_directories(dir);
    manifest_lock.emplace(dir / "sweep.lock");
    manifest_lock->acquire(mrta::FileLock::Mode::Exclusive);
    running_lock.emplace(dir / "sweep.running");
  }
  std::optional<sw::Manifest> previous;
  if (fs::exists(manifest_file)) {
    try {
      previous = sw::read_manifest(manifest_file);
    } catch (const mrta::ScenarioError&) {
      if (!o.force) {
        throw;
      }
    }
  }
  if (previous && !o.force &&
      (previous->version != manifest.version || previous->fingerprint != manifest.fingerprint)) {
    throw mrta::ScenarioError(fmt::format(
        "{}: this campaign was made {}; --force redoes its runs (or choose another --out)",
        manifest_file.string(),
        previous->version != manifest.version
            ? fmt::format("by mrtasim {} (this is {})", previous->version, manifest.version)
            : std::string("from other scenario inputs (the scenario file, or --set, --seed, "
                          "--allocators differ)")));
  }
  // What is left to do (in this shard).
  std::vector<std::size_t> todo;
  std::size_t in_slice = 0;
  std::size_t broken = 0;
  std::size_t stale = 0;
  std::string stale_detail;
  for (std::size_t run = 0; run < n_runs; ++run) {
    if (!in_shard(o.shard, run)) {
      continue;
    }
    ++in_slice;
    const std::size_t point = run / replications;
    const std::size_t r = run % replications;
    const sw::RunStatus status = sw::run_status(dir, manifest, point, r);
    switch (status.state) {
      case sw::RunState::Done: continue;
      case sw::RunState::Missing: break;
      case sw::RunState::Broken:
        ++broken;
        if (!o.quiet && !o.dry_run) {
          std::cerr << fmt::format("mrtasim: {} is damaged ({}): running it again\n",
                                   sw::run_file(dir, manifest.points[point].id, r).string(),
                                   status.detail);
        }
        break;
      case sw::RunState::Stale:
        ++stale;
        stale_detail = status.detail;
        break;
    }
    todo.push_back(run);
  }
  const std::string shard_note =
      o.shard ? fmt::format(" (shard {}/{}, from {}: {} runs)", o.shard->index + 1, o.shard->count,
                            o.shard->source, in_slice)
              : std::string();
  if (o.dry_run) {
    std::cout << points_listing(manifest);
    std::cout << fmt::format(
        "{} points x {} replications = {} runs, each of {} allocators ({}){}\n",
        manifest.points.size(), replications, n_runs, manifest.allocators.size(),
        fmt::join(manifest.allocators, ", "), shard_note);
    std::cout << fmt::format("{}: {} of these runs are done, {} to run{}\n", dir.string(),
                             in_slice - todo.size(), todo.size(),
                             stale > 0 && !o.force
                                 ? fmt::format(" ({} of them made from other inputs: the sweep "
                                               "refuses them without --force)",
                                               stale)
                                 : std::string());
    if (o.shard) {
      std::cout << "runs of this shard (point replication):\n";
      for (std::size_t run = 0; run < n_runs; ++run) {
        if (in_shard(o.shard, run)) {
          std::cout << fmt::format("{} {}\n", run / replications, run % replications);
        }
      }
    }
    return kExitOk;
  }
  if (stale > 0 && !o.force) {
    throw mrta::ScenarioError(
        fmt::format("{}: {} finished runs of this campaign were {}; --force redoes them",
                    (dir / "runs").string(), stale, stale_detail));
  }
  // The same campaign (shards of one job, a resume) has the same manifest to
  // the byte: other points, replications or --where are another campaign,
  // whose sweep.toml would replace the one a running sweep builds on.
  const bool same_campaign =
      previous && sw::manifest_toml(*previous) == sw::manifest_toml(manifest);
  // Under the manifest lock nobody else is between these two steps, so the
  // exclusive probe and the shared lock cannot let a rival in.
  if (!same_campaign && !running_lock->try_acquire(mrta::FileLock::Mode::Exclusive)) {
    throw mrta::ScenarioError(fmt::format(
        "{}: another sweep of a different campaign is running into this directory (it holds "
        "{}); wait for it to finish or choose another --out",
        dir.string(), running_lock->file().string()));
  }
  if (!running_lock->try_acquire(mrta::FileLock::Mode::Shared)) {
    throw mrta::ScenarioError(
        fmt::format("{}: another sweep is taking this directory over; try again", dir.string()));
  }
  fs::create_directories(dir / "runs");
  mrta::write_atomically(manifest_file, sw::manifest_toml(manifest));
  mrta::write_atomically(dir / "scenario.toml", scenario_copy(args, "sweep"));
  remove_temporaries(dir / "runs");
  manifest_lock->release();
  if (!o.quiet && campaign.dropped_save) {
    std::cerr << "mrtasim: warning: a sweep saves no allocator state (`save` is ignored)\n";
  }
  if (!o.quiet) {
    std::string plan = "all done";
    if (!todo.empty()) {
      plan = fmt::format("{} to run{} on {}", todo.size(),
                         broken > 0 ? fmt::format(" ({} damaged)", broken) : std::string(),
                         mpi ? fmt::format("{} MPI ranks", mpi->size() - 1)
                             : fmt::format("{} threads", std::min(o.jobs, todo.size())));
    }
    std::cerr << fmt::format("mrtasim: sweep of {} points x {} replications = {} runs{}: {}\n",
                             manifest.points.size(), replications, n_runs, shard_note, plan);
  }

  Progress progress(todo.size(), !o.quiet);
  std::atomic<std::size_t> failed_here{0};
  std::atomic<std::size_t> stored{0};
  const auto store = [&](std::size_t run, const std::string& text) {
    const std::size_t point = run / replications;
    const auto record = sw::parse_run(text);
    // Under MPI the text comes from another process, perhaps another host:
    // it is written only if it is this run of this campaign.
    if (!record || record->point != manifest.points[point].id ||
        record->replication != run % replications ||
        record->fingerprint != manifest.points[point].fingerprint ||
        record->version != manifest.version) {
      throw std::runtime_error(fmt::format(
          "run {} (point {}, replication {}) came back {}", run, point, run % replications,
          record ? "from another campaign (a rank with other inputs?)" : "damaged"));
    }
    for (const sw::Outcome& outcome : record->outcomes) {
      failed_here += outcome.ok ? 0 : 1;
    }
    mrta::write_atomically(sw::run_file(dir, manifest.points[point].id, run % replications), text);
    ++stored;
    progress.done();
  };
  const auto start = std::chrono::steady_clock::now();
  bool completed = true;
  try {
    if (mpi) {
      mpi->deal(todo, store);
    } else {
      completed = run_threaded(todo, o.jobs, compute, store);
    }
  } catch (const std::exception& error) {
    // Not bad input: the campaign could not go on (a full disk, a rank that
    // failed). What finished is on disk.
    progress.finish();
    std::cerr << fmt::format(
        "mrtasim: {}\nmrtasim: stopped after {} runs; they are kept: run the same command again "
        "to resume\n",
        error.what(), stored.load());
    return kExitIoError;
  }
  progress.finish();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!o.quiet) {
    const std::size_t ran = stored.load();
    std::cout << fmt::format(
        "sweep{}: {} runs done now, {} were already done, in {} ({:.2f} runs/s){}\n", shard_note,
        ran, in_slice - todo.size(), Progress::duration(seconds),
        seconds > 0 ? static_cast<double>(ran) / seconds : 0.0,
        completed ? "" : " — interrupted: run the same command again to finish");
  }
  if (o.shard) {
    if (!o.quiet) {
      std::cout << fmt::format("when every shard has finished: mrtasim sweep --collect {}\n",
                               dir.string());
    }
    if (!completed) {
      return kExitInterrupted;
    }
    return failed_here == 0 ? kExitOk : kExitRunFailed;
  }
  const int status = write_tables(dir, manifest, o.quiet);
  return completed ? status : kExitInterrupted;
}

}  // namespace
}  // namespace mrtasim
