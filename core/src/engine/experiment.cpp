// mrta::Experiment (mrta/engine.hpp): a scenario's allocators x its
// replications on the engine's thread pool.
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>
#include <utility>

#include "cancellation.hpp"
#include "experiment_impl.hpp"
#include "memory_estimate.hpp"
#include "plugin_registry.hpp"
#include "run_pool.hpp"

namespace mrta {

RunOptions run_options(const RunSettings& settings) {
  RunOptions options;
  options.timing = settings.timing;
  options.check_invariants = options.check_invariants || settings.check_invariants;
  options.cancel = &settings.cancel.state();
  return options;
}

Experiment::Experiment(const Scenario& scenario, const PluginRegistry& plugins,
                       const ExperimentOptions& options)
    : impl_(std::make_unique<Impl>()) {
  guarded([&] {
    Impl& x = *impl_;
    // A Scenario is a value a program may have changed after loading it: the
    // loader's rules are checked again before anything is sized by it.
    check_scenario(scenario);
    x.scenario = scenario;
    x.options = options;
    const std::int64_t replications = options.replications.value_or(scenario.replications);
    if (replications < 1) {
      throw ScenarioError(
          fmt::format("{}replications: {} is out of range (must be >= 1)",
                      options.replications_source.empty() ? "" : options.replications_source + ": ",
                      replications),
          {options.replications_source, 0, 0, "replications"});
    }
    // Every plugin is loaded, checked and created once before anything runs
    // or is written: whatever a plugin refuses is bad input.
    PluginCache& cache = plugins.impl().cache;
    for (const AllocatorSpec& spec : x.scenario.allocators) {
      x.allocators.push_back(prepare_allocator(spec, &cache));
    }
    for (const PreparedAllocator& allocator : x.allocators) {
      check_allocator_state(allocator, replications);
    }
    probe_allocators(x.scenario, x.allocators, nullptr, !options.contain_failures);
    for (const AllocatorSpec& spec : x.scenario.unlisted_allocators) {
      prepare_allocator(spec, &cache);
    }
    // Before anything is sized by the scenario (the trace, the seeds, the
    // result slots): a run that would exhaust the memory is bad input.
    const std::size_t jobs =
        options.jobs == 0 ? std::max(1U, std::thread::hardware_concurrency()) : options.jobs;
    check_memory(x.scenario, run_plan(x.scenario, replications, jobs),
                 options.max_memory == 0 ? default_memory_limit() : options.max_memory,
                 options.replications_source);
    // A trace file is read (and checked) once, before anything runs; so is
    // a workload file, which every run then shares.
    attach_workload(x.scenario);
    if (x.scenario.trace_file) {
      x.file_trace = read_trace(*x.scenario.trace_file, x.scenario);
    }
    for (std::int64_t r = 0; r < replications; ++r) {
      x.seeds.push_back(replication_seed(x.scenario.seed, static_cast<std::size_t>(r)));
    }
    x.unsaved = x.allocators;
    for (PreparedAllocator& allocator : x.unsaved) {
      allocator.spec.save_state.reset();
    }
  });
}

Experiment::~Experiment() = default;
Experiment::Experiment(Experiment&&) noexcept = default;
Experiment& Experiment::operator=(Experiment&&) noexcept = default;

const Scenario& Experiment::scenario() const {
  return impl_->scenario;
}

std::size_t Experiment::replications() const {
  return impl_->seeds.size();
}

std::vector<std::string> Experiment::allocators() const {
  std::vector<std::string> names;
  for (const PreparedAllocator& allocator : impl_->allocators) {
    names.push_back(allocator.spec.name);
  }
  return names;
}

bool Experiment::reads_trace_file() const {
  return impl_->file_trace.has_value();
}

ExperimentResult Experiment::run(const RunSettings& settings) const {
  return guarded([&]() -> ExperimentResult {
    const Impl& x = *impl_;
    const std::size_t n_allocators = x.allocators.size();
    const std::size_t n_replications = x.seeds.size();
    const std::size_t total = n_allocators * n_replications;
    ExperimentResult result;
    result.scenario = x.scenario.name;
    result.allocators = allocators();
    result.seeds = x.seeds;
    result.runs.assign(n_replications, std::vector<std::optional<AllocatorResult>>(n_allocators));
    // Results land in pre-sized slots, so they depend neither on the number
    // of threads nor on the order in which runs finish.
    std::vector<std::string> errors(total);
    std::vector<char> cancelled(total, 0);
    // A generated trace per replication for runs in this process, made by the
    // first run that needs it and dropped when the replication's last run is
    // done (a child process draws its own).
    std::vector<std::optional<Trace>> traces(n_replications);
    std::vector<std::once_flag> made(n_replications);
    std::vector<std::atomic<std::size_t>> remaining(n_replications);
    for (auto& count : remaining) {
      count.store(n_allocators);
    }
    const RunOptions options = run_options(settings);
    std::mutex progress_mutex;
    std::size_t done = 0;
    const bool contained = x.options.contain_failures;
    run_pool(
        total, x.options.jobs, contained, settings.cancel,
        [&](std::size_t job, ContainedRunner* runner) {
          const std::size_t r = job / n_allocators;
          const std::size_t a = job % n_allocators;
          const PreparedAllocator& allocator = r == 0 ? x.allocators[a] : x.unsaved[a];
          // An allocator of the calling program runs here: a child process
          // cannot call back into the program (its interpreter, its objects).
          if (allocator.library->in_process()) {
            runner = nullptr;
          }
          const Trace* trace = nullptr;
          const bool drawn_as_it_runs = !x.file_trace && draw_as_it_runs(x.scenario);
          if (x.file_trace) {
            trace = &*x.file_trace;
          } else if (runner == nullptr && !drawn_as_it_runs) {
            std::call_once(made[r], [&] { traces[r] = generate_trace(x.scenario, x.seeds[r]); });
            trace = &*traces[r];
          }
          try {
            result.runs[r][a] =
                runner != nullptr ? runner->simulate(x.scenario, trace, x.seeds[r], allocator,
                                                     x.seeds[r], options)
                : drawn_as_it_runs
                    ? simulate_generated(x.scenario, x.seeds[r], allocator, x.seeds[r], options)
                    : simulate(x.scenario, *trace, allocator, x.seeds[r], options);
          } catch (const RunCancelled&) {
            cancelled[job] = 1;
          } catch (const SimulationError& error) {
            errors[job] = error.what();
          }
          if (remaining[r].fetch_sub(1) == 1) {
            traces[r].reset();
          }
          if (settings.progress && cancelled[job] == 0) {
            const std::lock_guard lock(progress_mutex);
            const std::string what = fmt::format("{} replication {}", x.allocators[a].spec.name, r);
            settings.progress({++done, total, what});
          }
        });
    for (std::size_t job = 0; job < total; ++job) {
      if (!errors[job].empty()) {
        result.failures.push_back({job / n_allocators, job % n_allocators, std::move(errors[job])});
      }
      if (cancelled[job] != 0) {
        result.cancelled = true;
      }
    }
    // Runs never started (stopped or cancelled between runs).
    for (std::size_t job = 0; job < total && !result.cancelled; ++job) {
      const std::size_t r = job / n_allocators;
      const std::size_t a = job % n_allocators;
      if (!result.runs[r][a] && errors[job].empty() && settings.cancel.stopping()) {
        result.cancelled = true;
      }
    }
    return result;
  });
}

namespace {

// Where two runs of one allocator on one trace first differ, or "" when
// they do not: the event log (every task event, in order), then the
// per-cycle records, then the summary.
std::string first_difference(const AllocatorResult& a, const std::vector<std::string>& a_log,
                             const AllocatorResult& b, const std::vector<std::string>& b_log) {
  for (std::size_t i = 0; i < std::max(a_log.size(), b_log.size()); ++i) {
    if (i >= a_log.size() || i >= b_log.size() || a_log[i] != b_log[i]) {
      return fmt::format("event {}: '{}' against '{}'", i, i < a_log.size() ? a_log[i] : "(none)",
                         i < b_log.size() ? b_log[i] : "(none)");
    }
  }
  for (std::size_t c = 0; c < std::min(a.cycles.size(), b.cycles.size()); ++c) {
    if (!(a.cycles[c] == b.cycles[c])) {
      return fmt::format("the records of cycle {}", a.cycles[c].cycle);
    }
  }
  if (a.cycles.size() != b.cycles.size() || metric_values(a.summary) != metric_values(b.summary)) {
    return "the summary";
  }
  return {};
}

}  // namespace

std::vector<DeterminismVerdict> Experiment::check_determinism(std::int64_t max_cycles) const {
  return guarded([&]() -> std::vector<DeterminismVerdict> {
    const Impl& x = *impl_;
    if (max_cycles < 1) {
      throw ScenarioError(
          fmt::format("--determinism-cycles: {} is out of range (must be >= 1)", max_cycles));
    }
    Scenario shortened = x.scenario;
    if (!x.scenario.trace_file && x.scenario.cycles > max_cycles) {
      shortened.cycles = max_cycles;
      shortened.warmup = std::min(x.scenario.warmup, max_cycles / 2);
    }
    const Trace trace = scenario_trace(shortened, shortened.seed);
    RunOptions options;
    options.timing = false;
    options.check_invariants = true;
    struct Run {
      std::optional<AllocatorResult> result;
      std::vector<std::string> log;
      std::string error;
    };
    const auto run_once = [&](const PreparedAllocator& allocator, Run& run) {
      RunOptions logged = options;
      logged.event_log = &run.log;
      try {
        run.result = simulate(shortened, trace, allocator, shortened.seed, logged);
      } catch (const SimulationError& error) {
        run.error = error.what();
      }
    };
    std::vector<DeterminismVerdict> verdicts;
    // A check writes nothing: not the allocators' `save` files either (and
    // two runs at once would race on them).
    for (const PreparedAllocator& allocator : x.unsaved) {
      Run first;
      Run again;
      std::array<Run, 2> parallel;
      run_once(allocator, first);
      run_once(allocator, again);
      {
        std::thread other([&] { run_once(allocator, parallel[1]); });
        run_once(allocator, parallel[0]);
        other.join();
      }
      DeterminismVerdict verdict;
      verdict.allocator = allocator.spec.name;
      const std::array<std::pair<const char*, const Run*>, 3> others = {
          {{"a second run in the same process", &again},
           {"a run on one of two threads at once", &parallel[0]},
           {"a run on the other of two threads at once", &parallel[1]}}};
      if (!first.error.empty()) {
        verdict.detail = fmt::format("the run failed: {}", first.error);
      }
      for (const auto& [what, run] : others) {
        if (!verdict.detail.empty()) {
          break;
        }
        if (!run->error.empty()) {
          verdict.detail = fmt::format("{} failed where the first did not: {}", what, run->error);
        } else if (const std::string where =
                       first_difference(*first.result, first.log, *run->result, run->log);
                   !where.empty()) {
          verdict.detail = fmt::format("{} differs from the first at {}", what, where);
        }
      }
      verdict.ok = verdict.detail.empty();
      verdicts.push_back(std::move(verdict));
    }
    return verdicts;
  });
}

void check_allocator_tables(const Scenario& scenario, const PluginRegistry& plugins) {
  guarded([&] {
    check_scenario(scenario);
    PluginCache& cache = plugins.impl().cache;
    for (const AllocatorSpec& spec : scenario.allocators) {
      prepare_allocator(spec, &cache);
    }
    for (const AllocatorSpec& spec : scenario.unlisted_allocators) {
      prepare_allocator(spec, &cache);
    }
  });
}

std::string environment_trace_csv(const Scenario& scenario, std::uint64_t max_memory) {
  return guarded([&]() -> std::string {
    check_scenario(scenario);
    if (scenario.mobility.enabled) {
      // The positions are drawn as the run goes (docs/model.md "Movement"):
      // a trace file would not hold the whole environment.
      throw ScenarioError(
          fmt::format("scenario {}: mobility.enabled: a trace file carries no positions: "
                      "`trace` cannot write one with mobility on",
                      scenario.name),
          SourceLocation{std::string(), 0, 0, "mobility.enabled"});
    }
    MemoryPlan plan = run_plan(scenario, 1, 1);
    plan.command = MemoryPlan::Command::Trace;
    check_memory(scenario, plan, max_memory == 0 ? default_memory_limit() : max_memory);
    const Trace trace = scenario_trace(scenario, scenario.seed);
    std::ostringstream text;
    write_trace(trace, text);
    return text.str();
  });
}

}  // namespace mrta
