// mrta::Campaign (mrta/sweep.hpp): a sweep's points x replications, run on
// the engine's thread pool (or dealt out by a RunDealer) into a resumable
// result directory (docs/sweeps.md).
#include <mrta/sweep.hpp>
#include <mrta/version.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <exception>
#include <filesystem>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "atomic_file.hpp"
#include "cancellation.hpp"
#include "errors.hpp"
#include "experiment_impl.hpp"
#include "file_lock.hpp"
#include "input_file.hpp"
#include "isolation.hpp"
#include "memory_estimate.hpp"
#include "plugin_registry.hpp"
#include "run_pool.hpp"
#include "sweep.hpp"
#include "sweep_spec.hpp"

namespace mrta {

namespace fs = std::filesystem;
namespace sw = sweep;

struct Campaign::Impl {
  SweepDefinition definition;
  sw::Manifest manifest;
  std::vector<sw::PointSetup> setups;
  bool dropped_save = false;  // some allocator had `save`, which a sweep ignores
  bool contained = true;
  std::size_t jobs = 1;
  // The child processes of execute(), one per calling thread.
  mutable RunnerPool runners;
};

namespace {

struct CampaignTooLarge : std::runtime_error {
  using std::runtime_error::runtime_error;
};

void prepare(Campaign::Impl& c, const PluginRegistry& plugins) {
  const SweepDefinition& d = c.definition;
  std::vector<sw::Axis> axes;
  axes.reserve(d.vary.size());
  for (const std::string& vary : d.vary) {
    axes.push_back(sw::parse_vary(vary));
  }
  std::vector<std::string> keys;
  keys.reserve(axes.size());
  for (const sw::Axis& axis : axes) {
    keys.push_back(axis.key);
  }
  std::optional<sw::Condition> condition;
  if (!d.where.empty()) {
    condition = sw::Condition::parse(d.where, keys);
  }
  // Without an axis the campaign is one point, the scenario as it is (the
  // claims of a file run each scenario so; `mrtasim sweep` asks for --vary).
  const std::vector<sw::Point> points = axes.empty() && d.zip.empty() && d.where.empty()
                                            ? std::vector<sw::Point>(1)
                                            : sw::expand(axes, d.zip, condition);

  // The fingerprint reads the scenario file: refuse a directory or a device
  // (which would be read forever) before that.
  read_input_file(d.scenario_file, "scenario", kMaxScenarioBytes);

  sw::Manifest& m = c.manifest;
  m.version = kVersion;
  m.fingerprint = sw::campaign_fingerprint(d.scenario_file, d.overrides);
  m.scenario_file = d.scenario_file.filename().string();
  m.keys = keys;
  m.where = d.where;
  PluginCache& cache = plugins.impl().cache;
  ProbeCache probed;
  sw::FileDigests digests;
  ScenarioOptions scenario_options = mrta::scenario_options(plugins);
  for (std::size_t p = 0; p < points.size(); ++p) {
    const sw::Point& point = points[p];
    sw::Manifest::PointEntry entry;
    entry.id = sw::point_id(point);
    scenario_options.overrides = d.overrides;
    for (const auto& [key, value] : point.assignments) {
      scenario_options.overrides.push_back(fmt::format("{}={}", key, value.toml));
      entry.display.push_back(value.display);
      entry.toml.push_back(value.toml);
    }
    m.points.push_back(entry);
    sw::PointSetup setup;
    try {
      setup.scenario = load_scenario(d.scenario_file, scenario_options);
      // The tables show every extension some point turns on.
      m.extensions |= active_extensions(setup.scenario);
      std::vector<std::string> names;
      for (const AllocatorSpec& spec : setup.scenario.allocators) {
        names.push_back(spec.name);
        PreparedAllocator prepared = prepare_allocator(spec, &cache);
        if (prepared.library->in_process()) {
          // A sweep's runs are recorded by the digest of the plugin file, and
          // may run on other ranks: both need a file.
          throw ScenarioError(fmt::format(
              "{}{}: allocator '{}' lives in the calling program (PluginRegistry::add); a sweep "
              "runs allocator plugins from files only",
              spec.where.empty() ? "" : spec.where + ": ", spec.name, spec.name));
        }
        if (prepared.spec.save_state) {
          // Every run of the campaign would write the same file.
          prepared.spec.save_state.reset();
          c.dropped_save = true;
        }
        check_allocator_state(prepared, d.replications.value_or(setup.scenario.replications));
        setup.allocators.push_back(std::move(prepared));
      }
      // Every point's allocators are created once before any run starts or
      // anything is written (also for a dry run), each distinct one once.
      probe_allocators(setup.scenario, setup.allocators, &probed, !c.contained);
      for (const AllocatorSpec& spec : setup.scenario.unlisted_allocators) {
        prepare_allocator(spec, &cache);
      }
      if (p == 0) {
        m.allocators = names;
        m.scenario = setup.scenario.name;
        const std::int64_t n = d.replications.value_or(setup.scenario.replications);
        // Checked before anything is sized by it (points x replications).
        if (static_cast<std::uint64_t>(n) > sw::kMaxRuns / points.size()) {
          throw CampaignTooLarge(
              fmt::format("{} points x {} replications is more than the limit of {} runs",
                          points.size(), n, sw::kMaxRuns));
        }
        m.replications = static_cast<std::size_t>(n);
      } else if (names != m.allocators) {
        throw ScenarioError(
            "its allocators differ from point 0's: every point must run the same allocators "
            "(vary their parameters instead)");
      }
      // Before the point's trace is read or anything is sized by it.
      MemoryPlan plan = run_plan(setup.scenario, 1, c.jobs);
      plan.command = MemoryPlan::Command::Sweep;
      plan.replications = m.replications;
      plan.points = points.size();
      check_memory(setup.scenario, plan, d.max_memory == 0 ? default_memory_limit() : d.max_memory,
                   d.replications ? d.replications_source : "");
      if (setup.scenario.trace_file) {
        setup.file_trace = read_trace(*setup.scenario.trace_file, setup.scenario);
      }
      // Points that read the same workload the same way share its tasks.
      for (const sw::PointSetup& earlier : c.setups) {
        const auto& tasks = earlier.scenario.workload.tasks;
        if (tasks && setup.scenario.workload.file && workload_matches(*tasks, setup.scenario)) {
          setup.scenario.workload.tasks = tasks;
        }
      }
      attach_workload(setup.scenario);
    } catch (const CampaignTooLarge& error) {
      throw ScenarioError(error.what());  // about the campaign, not the point
    } catch (const Error& error) {
      if (error.code() != ErrorCode::BadInput) {
        throw;
      }
      if (m.keys.empty()) {
        throw;  // one point, the scenario itself: nothing to name
      }
      throw ScenarioError(
          fmt::format("sweep point {} ({}): {}", p, sw::describe_point(m, p), error.what()),
          error.location());
    }
    m.points.back().seed = setup.scenario.seed;
    m.points.back().fingerprint = sw::point_fingerprint(m.fingerprint, setup, digests);
    c.setups.push_back(std::move(setup));
  }
}

bool in_shard(const std::optional<Shard>& shard, std::size_t run) {
  // Interleaved, so every shard gets a mix of points (fast and slow).
  return !shard || run % shard->count == shard->index;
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
    if (is_temporary_file(entry.path()) && !time_error && now - written > kAbandoned) {
      fs::remove(entry.path(), error);
    }
  }
}

// Writes the tables of `dir` from its run files.
SweepOutcome::Tables write_tables(const fs::path& dir, const sw::Manifest& manifest) {
  sw::Tables tables = sw::build_tables(dir, manifest);
  // One commit: the three tables are flushed together, the directory once.
  const std::array<FileWrite, 3> files = {FileWrite{dir / "runs.csv", tables.runs_csv},
                                          FileWrite{dir / "aggregate.csv", tables.aggregate_csv},
                                          FileWrite{dir / "paired.csv", tables.paired_csv}};
  write_all_atomically(files);
  return {tables.done, tables.missing, std::move(tables.failures)};
}

// What is left to do in `dir` (of the shard): the runs, and why.
struct Todo {
  SweepStatus status;
  std::vector<std::size_t> runs;
  std::string stale_detail;
};

Todo scan(const fs::path& dir, const sw::Manifest& manifest, const std::optional<Shard>& shard,
          SweepListener* listener) {
  Todo todo;
  const std::size_t replications = manifest.replications;
  for (std::size_t run = 0; run < manifest.runs(); ++run) {
    if (!in_shard(shard, run)) {
      continue;
    }
    ++todo.status.in_slice;
    const std::size_t point = run / replications;
    const std::size_t r = run % replications;
    const sw::RunStatus status = sw::run_status(dir, manifest, point, r);
    switch (status.state) {
      case sw::RunState::Done: ++todo.status.done; continue;
      case sw::RunState::Missing: break;
      case sw::RunState::Broken:
        ++todo.status.broken;
        if (listener != nullptr) {
          listener->warning(fmt::format("{} is damaged ({}): running it again",
                                        sw::run_file(dir, manifest.points[point].id, r).string(),
                                        status.detail));
        }
        break;
      case sw::RunState::Stale:
        ++todo.status.stale;
        todo.stale_detail = status.detail;
        break;
    }
    todo.runs.push_back(run);
  }
  todo.status.todo = todo.runs.size();
  return todo;
}

// The manifest already in `dir`, if any. Refuses (ScenarioError) a
// directory of another mrtasim version or made from other inputs, or a
// damaged manifest, unless `force`.
std::optional<sw::Manifest> previous_manifest(const fs::path& dir, const sw::Manifest& manifest,
                                              bool force) {
  const fs::path manifest_file = dir / "sweep.toml";
  std::optional<sw::Manifest> previous;
  if (fs::exists(manifest_file)) {
    try {
      previous = sw::read_manifest(manifest_file);
    } catch (const ScenarioError&) {
      if (!force) {
        throw;
      }
    }
  }
  if (previous && !force &&
      (previous->version != manifest.version || previous->fingerprint != manifest.fingerprint)) {
    throw ScenarioError(fmt::format(
        "{}: this campaign was made {}; --force redoes its runs (or choose another --out)",
        manifest_file.string(),
        previous->version != manifest.version
            ? fmt::format("by mrtasim {} (this is {})", previous->version, manifest.version)
            : std::string("from other scenario inputs (the scenario file, or --set, --seed, "
                          "--allocators differ)")));
  }
  return previous;
}

}  // namespace

Campaign::Campaign(const SweepDefinition& definition, const PluginRegistry& plugins)
    : impl_(std::make_unique<Impl>()) {
  guarded([&] {
    impl_->definition = definition;
    impl_->contained = definition.contain_failures;
    impl_->jobs = pool_threads(definition.jobs, definition.contain_failures);
    prepare(*impl_, plugins);
  });
}

Campaign::~Campaign() = default;
Campaign::Campaign(Campaign&&) noexcept = default;
Campaign& Campaign::operator=(Campaign&&) noexcept = default;

std::size_t Campaign::points() const {
  return impl_->manifest.points.size();
}

std::size_t Campaign::replications() const {
  return impl_->manifest.replications;
}

std::size_t Campaign::runs() const {
  return impl_->manifest.runs();
}

const std::vector<std::string>& Campaign::allocators() const {
  return impl_->manifest.allocators;
}

const std::string& Campaign::scenario_name() const {
  return impl_->manifest.scenario;
}

std::string Campaign::manifest() const {
  return sw::manifest_toml(impl_->manifest);
}

std::string Campaign::describe_point(std::size_t point) const {
  return sw::describe_point(impl_->manifest, point);
}

const std::vector<std::string>& Campaign::keys() const {
  return impl_->manifest.keys;
}

const std::vector<std::string>& Campaign::point_values(std::size_t point) const {
  return impl_->manifest.points.at(point).display;
}

bool Campaign::dropped_save() const {
  return impl_->dropped_save;
}

fs::path Campaign::default_directory() const {
  return fs::path("results") / (impl_->manifest.scenario + "-sweep");
}

std::string Campaign::points_listing() const {
  const sw::Manifest& m = impl_->manifest;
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

std::string Campaign::execute(std::size_t run, const RunSettings& settings) const {
  return guarded([&]() -> std::string {
    const Impl& c = *impl_;
    if (run >= c.manifest.runs()) {
      throw ScenarioError(fmt::format("run {} of a campaign of {} runs", run, c.manifest.runs()));
    }
    const std::size_t point = run / c.manifest.replications;
    return sw::serialize(sw::execute(c.setups.at(point), c.manifest, point,
                                     run % c.manifest.replications, run_options(settings),
                                     c.contained ? &c.runners.local() : nullptr));
  });
}

SweepStatus Campaign::status(const fs::path& dir, const std::optional<Shard>& shard,
                             bool force) const {
  return guarded([&] {
    static_cast<void>(previous_manifest(dir, impl_->manifest, force));
    return scan(dir, impl_->manifest, shard, nullptr).status;
  });
}

SweepOutcome Campaign::run(const SweepSettings& settings) const {
  return guarded([&]() -> SweepOutcome {
    const Impl& c = *impl_;
    const sw::Manifest& manifest = c.manifest;
    const std::size_t replications = manifest.replications;
    const fs::path& dir = settings.out;
    const fs::path manifest_file = dir / "sweep.toml";
    SweepListener* listener = settings.listener;
    // Two sweeps into one directory (docs/sweeps.md): a short exclusive lock
    // while the manifest is compared and written, and for the whole campaign a
    // shared lock on sweep.running, which processes of one campaign (shards)
    // hold together and which keeps any other campaign out.
    fs::create_directories(dir);
    FileLock manifest_lock(dir / "sweep.lock");
    manifest_lock.acquire(FileLock::Mode::Exclusive);
    FileLock running_lock(dir / "sweep.running");
    const std::optional<sw::Manifest> previous = previous_manifest(dir, manifest, settings.force);
    const Todo todo = scan(dir, manifest, settings.shard, listener);
    if (todo.status.stale > 0 && !settings.force) {
      throw ScenarioError(
          fmt::format("{}: {} finished runs of this campaign were {}; --force redoes them",
                      (dir / "runs").string(), todo.status.stale, todo.stale_detail));
    }
    // The same campaign (shards of one job, a resume) has the same manifest to
    // the byte: other points, replications or --where are another campaign,
    // whose sweep.toml would replace the one a running sweep builds on.
    const bool same_campaign =
        previous && sw::manifest_toml(*previous) == sw::manifest_toml(manifest);
    // Under the manifest lock nobody else is between these two steps, so the
    // exclusive probe and the shared lock cannot let a rival in.
    if (!same_campaign && !running_lock.try_acquire(FileLock::Mode::Exclusive)) {
      throw ScenarioError(fmt::format(
          "{}: another sweep of a different campaign is running into this directory (it holds "
          "{}); wait for it to finish or choose another --out",
          dir.string(), running_lock.file().string()));
    }
    if (!running_lock.try_acquire(FileLock::Mode::Shared)) {
      throw ScenarioError(
          fmt::format("{}: another sweep is taking this directory over; try again", dir.string()));
    }
    fs::create_directories(dir / "runs");
    // The manifest and the scenario's copy in one commit.
    const std::string manifest_text = sw::manifest_toml(manifest);
    std::vector<FileWrite> header = {{manifest_file, manifest_text}};
    if (!settings.scenario_copy.empty()) {
      header.push_back({dir / "scenario.toml", settings.scenario_copy});
    }
    write_all_atomically(header);
    remove_temporaries(dir / "runs");
    manifest_lock.release();
    if (listener != nullptr && c.dropped_save) {
      listener->warning("warning: a sweep saves no allocator state (`save` is ignored)");
    }
    const std::string shard_note =
        settings.shard
            ? fmt::format(" (shard {}/{}, from {}: {} runs)", settings.shard->index + 1,
                          settings.shard->count, settings.shard->source, todo.status.in_slice)
            : std::string();
    if (listener != nullptr) {
      std::string plan = "all done";
      if (!todo.runs.empty()) {
        plan = fmt::format("{} to run{} on {}", todo.runs.size(),
                           todo.status.broken > 0 ? fmt::format(" ({} damaged)", todo.status.broken)
                                                  : std::string(),
                           settings.dealer != nullptr
                               ? settings.dealer->describe()
                               : fmt::format("{} threads", std::min(c.jobs, todo.runs.size())));
      }
      listener->plan(fmt::format("sweep of {} points x {} replications = {} runs{}: {}",
                                 manifest.points.size(), replications, manifest.runs(), shard_note,
                                 plan));
    }

    SweepOutcome outcome;
    outcome.before = todo.status;
    std::atomic<std::size_t> failed_here{0};
    std::atomic<std::size_t> stored{0};
    std::mutex progress_mutex;
    std::size_t progress_done = 0;
    const auto store = [&](std::size_t run, const std::string& text) {
      const std::size_t point = run / replications;
      const auto record = sw::parse_run(text);
      // From a dealer the text comes from another process, perhaps another
      // host: it is written only if it is this run of this campaign.
      if (!record || record->point != manifest.points[point].id ||
          record->replication != run % replications ||
          record->fingerprint != manifest.points[point].fingerprint ||
          record->version != manifest.version) {
        throw std::runtime_error(fmt::format(
            "run {} (point {}, replication {}) came back {}", run, point, run % replications,
            record ? "from another campaign (a rank with other inputs?)" : "damaged"));
      }
      for (const sw::Outcome& o : record->outcomes) {
        failed_here += o.ok ? 0 : 1;
      }
      write_atomically(sw::run_file(dir, manifest.points[point].id, run % replications), text);
      ++stored;
      if (settings.run.progress) {
        const std::lock_guard lock(progress_mutex);
        const std::string what = fmt::format("point {} replication {}", point, run % replications);
        settings.run.progress({++progress_done, todo.runs.size(), what});
      }
    };
    const RunOptions options = run_options(settings.run);
    if (listener != nullptr) {
      listener->starting(todo.runs.size());
    }
    const auto start = std::chrono::steady_clock::now();
    try {
      if (settings.dealer != nullptr) {
        settings.dealer->deal(todo.runs, store);
      } else {
        run_pool(todo.runs.size(), c.jobs, c.contained, settings.run.cancel,
                 [&](std::size_t i, ContainedRunner* runner) {
                   const std::size_t run = todo.runs[i];
                   const std::size_t point = run / replications;
                   std::string text;
                   try {
                     text = sw::serialize(sw::execute(c.setups.at(point), manifest, point,
                                                      run % replications, options, runner));
                   } catch (const RunCancelled&) {
                     return;  // no result: run again when resumed
                   }
                   store(run, text);
                 });
        outcome.completed = !settings.run.cancel.stopping();
      }
    } catch (const std::exception& error) {
      // Not bad input: the campaign could not go on (a full disk, a rank that
      // failed). What finished is on disk.
      outcome.completed = false;
      outcome.stopped_by = error.what();
    }
    if (listener != nullptr) {
      listener->finished();
    }
    outcome.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    outcome.ran = stored.load();
    outcome.failed = failed_here.load();
    if (!settings.shard && outcome.stopped_by.empty()) {
      outcome.table_status = write_tables(dir, manifest);
      outcome.tables = true;
    }
    return outcome;
  });
}

SweepOutcome::Tables collect_sweep(const fs::path& dir) {
  return guarded([&]() -> SweepOutcome::Tables {
    const sw::Manifest manifest = sw::read_manifest(dir / "sweep.toml");
    remove_temporaries(dir / "runs");
    return write_tables(dir, manifest);
  });
}

std::vector<std::size_t> shard_runs(std::size_t runs, const std::optional<Shard>& shard) {
  std::vector<std::size_t> out;
  for (std::size_t run = 0; run < runs; ++run) {
    if (in_shard(shard, run)) {
      out.push_back(run);
    }
  }
  return out;
}

}  // namespace mrta
