// `mrtasim sweep`: a resumable parameter campaign on threads, shards of a
// batch job, or the ranks of an MPI job (docs/sweeps.md, docs/cluster.md).
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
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

#include <mrta/mrtasim.hpp>

#include "cli.hpp"
#include "mpi_job.hpp"
#include "progress.hpp"

namespace mrtasim {
namespace {

namespace fs = std::filesystem;

// --shard K/N, or from a Slurm job array; nullopt for the whole campaign.
using mrta::Shard;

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
      bad_input(fmt::format("--shard '{}': expected K/N with 1 <= K <= N, e.g. --shard 2/8", text));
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
      bad_input(fmt::format(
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

// Prints the tables' state after they were (re)built.
int report_tables(const fs::path& dir, const mrta::SweepOutcome::Tables& tables, std::size_t runs,
                  bool quiet) {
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
        runs, tables.done);
  }
  if (!quiet) {
    std::cout << fmt::format(
        "wrote runs.csv, aggregate.csv and paired.csv ({} of {} runs) into {}\n", tables.done, runs,
        dir.string());
  }
  return tables.missing == 0 && tables.failures.empty() ? kExitOk : kExitRunFailed;
}

int collect(const fs::path& dir, bool quiet) {
  const mrta::SweepOutcome::Tables tables = mrta::collect_sweep(dir);
  return report_tables(dir, tables, tables.done + tables.missing, quiet);
}

// What the library tells while the sweep works, on standard error (unless
// quiet), and the progress of the runs. Ctrl-C is caught from the moment
// the runs start (on this machine's threads), no sooner: before, it stops
// the process as usual.
struct SweepListener final : mrta::SweepListener {
  SweepListener(bool quiet, bool catch_signals) : quiet(quiet), catch_signals(catch_signals) {}
  SweepListener(const SweepListener&) = delete;
  SweepListener& operator=(const SweepListener&) = delete;
  ~SweepListener() override { finished(); }
  void warning(const std::string& text) override {
    if (!quiet) {
      std::cerr << "mrtasim: " << text << "\n";
    }
  }
  void plan(const std::string& text) override { warning(text); }
  void starting(std::size_t runs) override {
    progress.emplace(runs, !quiet);
    if (catch_signals) {
      caught = true;
      catch_stop_signals(token);
    }
  }
  void finished() override {
    if (caught) {
      caught = false;
      release_stop_signals();
    }
  }
  bool quiet;
  bool catch_signals;
  bool caught = false;
  mrta::CancellationToken token;  // what Ctrl-C stops
  std::optional<Progress> progress;
};

// The ranks of an MPI job as the library's RunDealer.
class MpiDealer : public mrta::RunDealer {
 public:
  explicit MpiDealer(const MpiJob& mpi) : mpi_(mpi) {}
  void deal(const std::vector<std::size_t>& runs,
            const std::function<void(std::size_t, const std::string&)>& store) override {
    mpi_.deal(runs, store);
  }
  [[nodiscard]] std::string describe() const override {
    return fmt::format("{} MPI ranks", mpi_.size() - 1);
  }

 private:
  const MpiJob& mpi_;
};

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
      bad_input("--collect DIR reads the campaign from DIR/sweep.toml: give no scenario or --vary");
    }
    return collect(o.collect_dir, o.quiet);
  }
  if (args.file.empty()) {
    bad_input("sweep: give a SCENARIO file (or --collect DIR)");
  }
  if (o.varies.empty()) {
    bad_input("sweep: give at least one --vary KEY=VALUES (e.g. --vary robots=7,14,20)");
  }
  o.jobs = jobs_option(vm);
  o.memory = memory_limit(vm);
  o.replications = replications_option(vm);
  o.shard = shard_option(o.shard_text);
  if (!started_as_mpi_rank()) {
    return run_campaign(o, nullptr);
  }
  if (o.shard) {
    bad_input(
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
  const mrta::PluginRegistry plugins;
  mrta::SweepDefinition definition;
  definition.scenario_file = args.file;
  definition.vary = o.varies;
  definition.zip = o.zips;
  definition.where = o.where;
  definition.replications = o.replications;
  definition.replications_source = "--replications";
  definition.jobs = o.jobs;
  definition.contain_failures = !o.in_process;
  definition.max_memory = o.memory;
  std::optional<mrta::Campaign> campaign;
  std::exception_ptr prepare_error;
  try {
    definition.overrides = scenario_overrides(args);
    campaign.emplace(definition, plugins);
  } catch (...) {
    prepare_error = std::current_exception();
  }
  if (mpi && !mpi->all(!prepare_error)) {
    if (!leader) {
      return kExitBadInput;  // rank 0 reports it (or another rank's own message)
    }
    if (!prepare_error) {
      bad_input("another rank of the MPI job could not prepare the campaign");
    }
  }
  if (prepare_error) {
    std::rethrow_exception(prepare_error);
  }
  // Every rank must run the same campaign from the same files (a host with
  // another copy of the scenario or a plugin would mix two campaigns).
  if (mpi && !mpi->same_everywhere(campaign->manifest())) {
    if (!leader) {
      return kExitBadInput;
    }
    bad_input(
        "the ranks of the MPI job prepared different campaigns: every host needs the same "
        "scenario, trace, state and plugin files");
  }
  mrta::RunSettings run;
  run.timing = o.timing;
  run.check_invariants = o.check_invariants;
  if (mpi && !leader) {
    mpi->work([&](std::size_t index) { return campaign->execute(index, run); });
    return kExitOk;
  }
  const fs::path dir = o.out.empty() ? campaign->default_directory() : fs::path(o.out);
  const std::size_t n_runs = campaign->runs();
  const std::size_t replications = campaign->replications();
  if (o.dry_run) {
    const mrta::SweepStatus status = campaign->status(dir, o.shard, o.force);
    const std::string shard_note =
        o.shard ? fmt::format(" (shard {}/{}, from {}: {} runs)", o.shard->index + 1,
                              o.shard->count, o.shard->source, status.in_slice)
                : std::string();
    std::cout << campaign->points_listing();
    std::cout << fmt::format(
        "{} points x {} replications = {} runs, each of {} allocators ({}){}\n", campaign->points(),
        replications, n_runs, campaign->allocators().size(),
        fmt::join(campaign->allocators(), ", "), shard_note);
    std::cout << fmt::format(
        "{}: {} of these runs are done, {} to run{}\n", dir.string(), status.done, status.todo,
        status.stale > 0 && !o.force ? fmt::format(" ({} of them made from other inputs: the sweep "
                                                   "refuses them without --force)",
                                                   status.stale)
                                     : std::string());
    if (o.shard) {
      std::cout << "runs of this shard (point replication):\n";
      for (const std::size_t index : mrta::shard_runs(n_runs, o.shard)) {
        std::cout << fmt::format("{} {}\n", index / replications, index % replications);
      }
    }
    return kExitOk;
  }
  SweepListener listener(o.quiet, !mpi);
  std::optional<MpiDealer> dealer;
  if (mpi) {
    dealer.emplace(*mpi);
  }
  mrta::SweepSettings settings;
  settings.out = dir;
  settings.force = o.force;
  settings.shard = o.shard;
  settings.run = run;
  settings.dealer = dealer ? &*dealer : nullptr;
  settings.listener = &listener;
  settings.scenario_copy = scenario_copy(args, "sweep");
  // The progress line counts the runs left when the sweep starts.
  settings.run.progress = [&listener](const mrta::ProgressUpdate& /*update*/) {
    if (listener.progress) {
      listener.progress->done();
    }
  };
  listener.token = settings.run.cancel;
  const mrta::SweepOutcome outcome = campaign->run(settings);
  if (listener.progress) {
    listener.progress->finish();
  }
  if (!outcome.stopped_by.empty()) {
    // Not bad input: the campaign could not go on (a full disk, a rank that
    // failed). What finished is on disk.
    std::cerr << fmt::format(
        "mrtasim: {}\nmrtasim: stopped after {} runs; they are kept: run the same command again "
        "to resume\n",
        outcome.stopped_by, outcome.ran);
    return kExitIoError;
  }
  const std::string shard_note =
      o.shard ? fmt::format(" (shard {}/{}, from {}: {} runs)", o.shard->index + 1, o.shard->count,
                            o.shard->source, outcome.before.in_slice)
              : std::string();
  if (!o.quiet) {
    std::cout << fmt::format(
        "sweep{}: {} runs done now, {} were already done, in {} ({:.2f} runs/s){}\n", shard_note,
        outcome.ran, outcome.before.done, Progress::duration(outcome.seconds),
        outcome.seconds > 0 ? static_cast<double>(outcome.ran) / outcome.seconds : 0.0,
        outcome.completed ? "" : " — interrupted: run the same command again to finish");
  }
  if (o.shard) {
    if (!o.quiet) {
      std::cout << fmt::format("when every shard has finished: mrtasim sweep --collect {}\n",
                               dir.string());
    }
    if (!outcome.completed) {
      return kExitInterrupted;
    }
    return outcome.failed == 0 ? kExitOk : kExitRunFailed;
  }
  const int status = report_tables(dir, outcome.table_status, n_runs, o.quiet);
  return outcome.completed ? status : kExitInterrupted;
}

}  // namespace
}  // namespace mrtasim
