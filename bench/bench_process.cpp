// Process start of the built `mrtasim` (docs/performance.md, "Process
// start"): each iteration spawns the tool and waits for it, so the time is
// the whole process as a shell or a batch script sees it: loading, static
// initialisers, the plugins, the children of the probes and of the runner,
// and the durable commit of the result files. Wall time: the CPU time is
// the children's (reported as child_cpu_ms).
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <spawn.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "child_cpu.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;

const std::string kBaseline = std::string(MRTASIM_SOURCE_DIR) + "/scenarios/baseline.toml";

// The environment of a user's shell: without the MRTASIM_PLUGIN_PATH that
// mrtasim_bench sets for itself (the tool finds the build's plugins beside
// its library).
std::vector<char*> tool_environment() {
  std::vector<char*> env;
  for (char** e = environ; *e != nullptr; ++e) {
    if (std::strncmp(*e, "MRTASIM_PLUGIN_PATH=", 20) != 0) {
      env.push_back(*e);
    }
  }
  env.push_back(nullptr);
  return env;
}

// Runs the tool with `args`, its output to /dev/null; its exit status, or
// -1 when it could not start or did not exit.
int run_tool(std::vector<std::string> args, char* const* env,
             const posix_spawn_file_actions_t* actions) {
  args.insert(args.begin(), MRTASIM_TOOL);
  std::vector<char*> argv;
  for (std::string& arg : args) {
    argv.push_back(arg.data());
  }
  argv.push_back(nullptr);
  pid_t child = 0;
  if (posix_spawn(&child, MRTASIM_TOOL, actions, nullptr, argv.data(), env) != 0) {
    return -1;
  }
  int status = 0;
  if (waitpid(child, &status, 0) < 0 || !WIFEXITED(status)) {
    return -1;
  }
  return WEXITSTATUS(status);
}

// A fresh directory for the results of `mrtasim run`, removed afterwards.
struct ScratchDir {
  ScratchDir() {
    std::string pattern = (fs::temp_directory_path() / "mrtasim-bench-XXXXXX").string();
    if (mkdtemp(pattern.data()) != nullptr) {
      path = pattern;
    }
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  ~ScratchDir() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
  fs::path path;
};

void process_start(benchmark::State& state, const std::vector<std::string>& args) {
  const std::vector<char*> env = tool_environment();
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  const double cpu_before = children_cpu_ms();
  for (auto _ : state) {
    const int status = run_tool(args, env.data(), &actions);
    if (status != 0) {
      state.SkipWithError(("mrtasim exited " + std::to_string(status)).c_str());
      break;
    }
  }
  posix_spawn_file_actions_destroy(&actions);
  state.counters["child_cpu_ms"] =
      benchmark::Counter(children_cpu_ms() - cpu_before, benchmark::Counter::kAvgIterations);
}

void BM_ProcessStart_version(benchmark::State& state) {
  process_start(state, {"--version"});
}
BENCHMARK(BM_ProcessStart_version)
    ->Name("BM_ProcessStart/version")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Reads the scenario, loads and probes its five allocators (a child process
// each), estimates the memory.
void BM_ProcessStart_check(benchmark::State& state) {
  process_start(state, {"check", kBaseline});
}
BENCHMARK(BM_ProcessStart_check)
    ->Name("BM_ProcessStart/check")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// A whole run of one replication with `local` (in its runner's child, as by
// default), its six result files committed to disk in the temporary folder.
void BM_ProcessStart_run_local(benchmark::State& state) {
  const ScratchDir out;
  if (out.path.empty()) {
    state.SkipWithError("cannot make a temporary result directory");
    return;
  }
  process_start(state, {"run", kBaseline, "--replications", "1", "--allocators", "local", "--quiet",
                        "--out", (out.path / "results").string()});
}
BENCHMARK(BM_ProcessStart_run_local)
    ->Name("BM_ProcessStart/run_local")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
