#include "isolation.hpp"

#include <malloc.h>
#include <signal.h>
#include <stdio_ext.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <new>
#include <optional>
#include <string>
#include <system_error>
#include <type_traits>
#include <vector>

#include "cancellation.hpp"
#include "child_call.hpp"
#include "run_position.hpp"
#include "trace.hpp"

namespace mrta {
namespace {

// The result goes between two processes of the same executable: plain
// records are sent as their bytes, and the header checks their sizes.
static_assert(std::is_trivially_copyable_v<CycleRecord>);
static_assert(std::is_trivially_copyable_v<Summary>);
// Its strings (the turn and the service of the first refusal) are literals
// of the host, at the same addresses in the parent: the child is a fork.
static_assert(std::is_trivially_copyable_v<Diagnostics>);
// A new member of AllocatorResult must be sent to the parent as well
// (serve and receive below); this stops the build until it is.
static_assert(sizeof(AllocatorResult) == sizeof(std::string) + sizeof(std::vector<CycleRecord>) +
                                             sizeof(Summary) + sizeof(Diagnostics),
              "send the new member of AllocatorResult in isolation.cpp");

constexpr std::uint64_t kJobMagic = 0x31424f4a41544d52;  // "MRTAJOB1"
constexpr std::uint64_t kMagic = 0x3153455241544d52;     // "MRTARES1"
constexpr std::uint64_t kTrailer = 0x31444e4541544d52;   // "MRTAEND1"
// Bounds on what the parent accepts, far above real values: a damaged
// header must not make it allocate without limit.
constexpr std::uint64_t kMaxName = 1U << 16;
constexpr std::uint64_t kMaxLine = 1U << 20;
constexpr std::uint64_t kMaxMessage = 1U << 24;

enum class Kind : std::uint32_t { Result, SimulationError, OutOfMemory, OtherError, Cancelled };

struct Header {
  std::uint64_t magic = kMagic;
  std::uint32_t cycle_record_size = sizeof(CycleRecord);
  std::uint32_t summary_size = sizeof(Summary);
  Kind kind = Kind::Result;
  std::uint32_t diagnostics_size = sizeof(Diagnostics);
  std::uint64_t name_size = 0;
  std::uint64_t n_cycles = 0;
  std::uint64_t n_log_lines = 0;
  std::uint64_t message_size = 0;
};

// A run in the child: pointers into the memory the child shares with the
// parent as of the fork (ContainedRunner's contract).
struct Job {
  std::uint64_t magic = kJobMagic;
  const Scenario* scenario = nullptr;
  const Trace* trace = nullptr;  // null: generate_trace(*scenario, trace_seed)
  std::uint64_t trace_seed = 0;
  const PreparedAllocator* allocator = nullptr;
  std::uint64_t seed = 0;
  RunOptions options;  // event_log only says whether to keep one
};
// A new member of RunOptions that is not a plain value (a string, a
// container) must be sent another way.
static_assert(std::is_trivially_copyable_v<RunOptions>);

// Every fork happens with fork_mutex held, and every socket end of a runner
// is listed in open_ends while it is open: a child closes the ends of the
// other runners (a child holding another runner's end would keep that
// runner's child from seeing the end of its jobs, or its parent the end of
// a result).
std::mutex fork_mutex;
std::vector<int> open_ends;  // guarded by fork_mutex

void close_end(int fd) {
  const std::lock_guard lock(fork_mutex);
  ::close(fd);
  open_ends.erase(std::find(open_ends.begin(), open_ends.end(), fd));
}

// Set in the child only: a plugin's exit() ends the child at once with its
// status, recorded for the parent, before the parent's atexit handlers and
// stdio buffers (which belong to the parent) are run or flushed.
RunPosition* child_position = nullptr;
std::once_flag exit_hook;

void on_child_exit(int status, void* /*unused*/) {
  if (child_position != nullptr) {
    child_position->exit_status.store(status, std::memory_order_relaxed);
    child_position->exit_called.store(1, std::memory_order_relaxed);
    ::_exit(status);
  }
}

// In the parent, a child that died gives EPIPE, not a SIGPIPE that would
// end mrtasim; in the child, the parent's death does end it.
bool write_all(int fd, const void* data, std::size_t size, int flags = 0) {
  const auto* bytes = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::send(fd, bytes, size, flags);
    if (n < 0 && errno == EINTR) {
      continue;
    }
    if (n <= 0) {
      return false;
    }
    bytes += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

// False at the end of the stream (or an error) before `size` bytes.
bool read_all(int fd, void* data, std::size_t size) {
  auto* bytes = static_cast<char*>(data);
  while (size > 0) {
    const ssize_t n = ::read(fd, bytes, size);
    if (n < 0 && errno == EINTR) {
      continue;
    }
    if (n <= 0) {
      return false;
    }
    bytes += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

// The child's wait status; false when it cannot be had (SIGCHLD ignored).
bool wait_for(pid_t child, int& status) {
  pid_t waited = 0;
  do {
    waited = ::waitpid(child, &status, 0);
  } while (waited < 0 && errno == EINTR);
  return waited == child;
}

// Ctrl-C and SIGTERM reach the whole process group. When the parent
// handles them (a sweep finishes the runs in progress), the child finishes
// its run too; should the parent die, PR_SET_PDEATHSIG ends the child.
void ignore_stop_signals() {
  for (const int number : {SIGINT, SIGTERM}) {
    struct sigaction current {};
    if (::sigaction(number, nullptr, &current) == 0 &&
        ((current.sa_flags & SA_SIGINFO) != 0 ||
         (current.sa_handler != SIG_DFL && current.sa_handler != SIG_IGN))) {
      ::signal(number, SIG_IGN);
    }
  }
}

// A crash of the child is reported by the parent, from the signal: a
// handler the parent installed (a test framework's, a sanitizer's, MPI's)
// would end the child its own way and hide the signal.
void default_crash_signals() {
  for (const int number : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT, SIGTRAP, SIGSYS}) {
    ::signal(number, SIG_DFL);
  }
}

// The child: only simulations and its socket. It is a copy of a process
// that may have other threads, so it takes no lock another thread may have
// held at the fork (glibc's malloc and stdio are reset for the child).
[[noreturn]] void serve(int fd, pid_t parent, RunPosition* position) noexcept {
  child_position = position;
  for (const int end : open_ends) {
    if (end != fd) {
      ::close(end);
    }
  }
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (::getppid() != parent) {
    ::_exit(1);  // the parent is gone already: nobody reads the results
  }
  ignore_stop_signals();
  default_crash_signals();
  // Output the parent had not flushed yet is the parent's to write.
  ::__fpurge(stdout);
  // The child's heap holds nothing but the current run, so glibc would give
  // it back to the system at the end of every run (and map large vectors
  // afresh), and the next run would fault every page in again; in mrtasim's
  // own process other data keep the heap in place. Keep up to 64 MiB.
  ::mallopt(M_MMAP_THRESHOLD, 32 << 20);
  ::mallopt(M_TRIM_THRESHOLD, 64 << 20);

  std::optional<Trace> generated;
  const Scenario* generated_for = nullptr;
  std::uint64_t generated_seed = 0;
  for (;;) {
    Job job;
    if (!read_all(fd, &job, sizeof job)) {
      ::_exit(0);  // the runner is done
    }
    if (job.magic != kJobMagic) {
      ::_exit(1);
    }
    Header header;
    std::optional<AllocatorResult> result;
    std::vector<std::string> log;
    std::string message;
    RunOptions options = job.options;
    options.event_log = options.event_log != nullptr ? &log : nullptr;
    options.position = position;
    try {
      const Trace* trace = job.trace;
      if (trace == nullptr && draw_as_it_runs(*job.scenario)) {
        generated.reset();
        result =
            simulate_generated(*job.scenario, job.trace_seed, *job.allocator, job.seed, options);
      } else if (trace == nullptr) {
        if (!generated || generated_for != job.scenario || generated_seed != job.trace_seed) {
          generated.reset();
          generated = generate_trace(*job.scenario, job.trace_seed);
          generated_for = job.scenario;
          generated_seed = job.trace_seed;
        }
        trace = &*generated;
      }
      if (!result) {
        result = simulate(*job.scenario, *trace, *job.allocator, job.seed, options);
      }
    } catch (const SimulationError& error) {
      header.kind = Kind::SimulationError;
      message = error.what();
    } catch (const RunCancelled& error) {
      header.kind = Kind::Cancelled;
      message = error.what();
    } catch (const std::bad_alloc&) {
      header.kind = Kind::OutOfMemory;
    } catch (const std::exception& error) {
      header.kind = Kind::OtherError;
      message = error.what();
    } catch (...) {
      header.kind = Kind::OtherError;
      message = "unknown exception";
    }
    std::fflush(stdout);  // what the plugin printed
    if (result) {
      header.name_size = result->name.size();
      header.n_cycles = result->cycles.size();
    }
    header.n_log_lines = log.size();
    header.message_size = message.size();
    bool ok = write_all(fd, &header, sizeof header);
    if (result) {
      ok = ok && write_all(fd, result->name.data(), result->name.size()) &&
           write_all(fd, result->cycles.data(), result->cycles.size() * sizeof(CycleRecord)) &&
           write_all(fd, &result->summary, sizeof(Summary)) &&
           write_all(fd, &result->diagnostics, sizeof(Diagnostics));
    }
    for (const std::string& line : log) {
      const std::uint64_t size = line.size();
      ok = ok && write_all(fd, &size, sizeof size) && write_all(fd, line.data(), line.size());
    }
    ok = ok && write_all(fd, message.data(), message.size()) &&
         write_all(fd, &kTrailer, sizeof kTrailer);
    if (!ok) {
      ::_exit(1);
    }
  }
}

// What came back: a complete frame, or nothing usable.
struct Received {
  Kind kind = Kind::Result;
  AllocatorResult result;
  std::vector<std::string> log;
  std::string message;
};

std::optional<Received> receive(int fd, const Scenario& scenario) {
  Header header;
  if (!read_all(fd, &header, sizeof header) || header.magic != kMagic ||
      header.cycle_record_size != sizeof(CycleRecord) || header.summary_size != sizeof(Summary) ||
      header.diagnostics_size != sizeof(Diagnostics) || header.kind > Kind::Cancelled ||
      header.name_size > kMaxName ||
      header.n_cycles > static_cast<std::uint64_t>(std::max<Time>(scenario.cycles, 0)) ||
      header.message_size > kMaxMessage) {
    return std::nullopt;
  }
  Received in;
  in.kind = header.kind;
  if (header.kind == Kind::Result) {
    in.result.name.resize(header.name_size);
    in.result.cycles.resize(header.n_cycles);
    if (!read_all(fd, in.result.name.data(), in.result.name.size()) ||
        !read_all(fd, in.result.cycles.data(), in.result.cycles.size() * sizeof(CycleRecord)) ||
        !read_all(fd, &in.result.summary, sizeof(Summary)) ||
        !read_all(fd, &in.result.diagnostics, sizeof(Diagnostics))) {
      return std::nullopt;
    }
  }
  for (std::uint64_t i = 0; i < header.n_log_lines; ++i) {
    std::uint64_t size = 0;
    if (!read_all(fd, &size, sizeof size) || size > kMaxLine) {
      return std::nullopt;
    }
    std::string& line = in.log.emplace_back(size, '\0');
    if (!read_all(fd, line.data(), line.size())) {
      return std::nullopt;
    }
  }
  in.message.resize(header.message_size);
  std::uint64_t trailer = 0;
  if (!read_all(fd, in.message.data(), in.message.size()) ||
      !read_all(fd, &trailer, sizeof trailer) || trailer != kTrailer) {
    return std::nullopt;
  }
  return in;
}

// "allocator 'x' at cycle 5: robot_turn of robot 2", from where the child was.
std::string where(const std::string& name, const RunPosition::Snapshot& at) {
  using Phase = RunPosition::Phase;
  const std::string in_cycle = fmt::format("allocator '{}' at cycle {}", name, at.cycle);
  switch (at.phase) {
    case Phase::Create: return fmt::format("allocator '{}': create", name);
    case Phase::LoadState: return fmt::format("allocator '{}': load_state", name);
    case Phase::CoordinatorTurn:
      return fmt::format("{}: coordinator_turn of area {}", in_cycle, at.area);
    case Phase::RobotTurn: return fmt::format("{}: robot_turn of robot {}", in_cycle, at.robot);
    case Phase::Answer:
      return fmt::format("{}: answer of robot {} to an offer of robot {}", in_cycle, at.robot,
                         at.offerer);
    case Phase::OnEvent:
      return fmt::format("{}: on_event (an event of robot {})", in_cycle, at.robot);
    case Phase::EndCycle: return fmt::format("{}: end_cycle", in_cycle);
    case Phase::SaveState:
      return fmt::format("allocator '{}' after the last cycle: save_state", name);
    case Phase::Destroy: return fmt::format("allocator '{}': destroy", name);
    case Phase::Host: break;
  }
  return fmt::format("allocator '{}': the host, outside any plugin call,", name);
}

// Appended to a crash: where to look next.
constexpr const char* kHint = " (to debug it: --in-process runs it inside mrtasim, e.g. under gdb)";

// The shared page the child writes its position to.
class SharedPosition {
 public:
  SharedPosition() {
    void* page = ::mmap(nullptr, sizeof(RunPosition), PROT_READ | PROT_WRITE,
                        MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (page == MAP_FAILED) {
      throw std::system_error(errno, std::generic_category(), "mmap of the run position");
    }
    position_ = new (page) RunPosition;
  }
  ~SharedPosition() { ::munmap(position_, sizeof(RunPosition)); }
  SharedPosition(const SharedPosition&) = delete;
  SharedPosition& operator=(const SharedPosition&) = delete;
  [[nodiscard]] RunPosition* get() const { return position_; }

 private:
  RunPosition* position_ = nullptr;
};

}  // namespace

struct ContainedRunner::Child {
  SharedPosition position;
  pid_t pid = -1;
  int fd = -1;  // the parent's end of the socket pair
  // The cancellation state the child was forked with: it shares that page
  // only, so a run with another token needs a new child.
  const CancellationToken::State* cancel = nullptr;
  std::uint64_t cancel_id = 0;
};

ContainedRunner::ContainedRunner() = default;

ContainedRunner::~ContainedRunner() {
  stop(false);
}

void ContainedRunner::start() {
  std::call_once(exit_hook, [] { ::on_exit(on_child_exit, nullptr); });
  auto child = std::make_unique<Child>();
  const std::lock_guard lock(fork_mutex);
  int ends[2] = {-1, -1};
  // Close-on-exec: a program another thread starts gets neither end.
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, ends) != 0) {
    throw std::system_error(errno, std::generic_category(), "socket pair for a run");
  }
  open_ends.push_back(ends[0]);
  open_ends.push_back(ends[1]);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid == 0) {
    serve(ends[1], parent, child->position.get());
  }
  const int fork_error = errno;
  for (const int end : {ends[1], pid < 0 ? ends[0] : -1}) {
    if (end >= 0) {
      ::close(end);
      open_ends.erase(std::find(open_ends.begin(), open_ends.end(), end));
    }
  }
  if (pid < 0) {
    throw std::system_error(fork_error, std::generic_category(), "fork for a run");
  }
  child->pid = pid;
  child->fd = ends[0];
  child_ = std::move(child);
}

// Ends the child (at once, or when it has read the end of its
// jobs) and reaps it.
void ContainedRunner::stop(bool at_once) {
  if (!child_) {
    return;
  }
  if (at_once) {
    ::kill(child_->pid, SIGKILL);
  }
  close_end(child_->fd);
  int status = 0;
  wait_for(child_->pid, status);
  child_.reset();
}

AllocatorResult ContainedRunner::simulate(const Scenario& scenario, const Trace* trace,
                                          std::uint64_t trace_seed,
                                          const PreparedAllocator& allocator, std::uint64_t seed,
                                          const RunOptions& options) {
  Job job;
  job.scenario = &scenario;
  job.trace = trace;
  job.trace_seed = trace_seed;
  job.allocator = &allocator;
  job.seed = seed;
  job.options = options;
  job.options.position = nullptr;
  // A child that died between runs (killed from outside) lost no run: a
  // new one takes the job.
  // A token made after the child was forked is not mapped in it (and one
  // at the same address would be another token's stale page).
  if (child_ && (child_->cancel != options.cancel ||
                 (options.cancel != nullptr && child_->cancel_id != options.cancel->id))) {
    stop(false);
  }
  for (int attempt = 0;; ++attempt) {
    if (!child_) {
      start();
      child_->cancel = options.cancel;
      child_->cancel_id = options.cancel != nullptr ? options.cancel->id : 0;
    }
    RunPosition* position = child_->position.get();
    position->store({0, RunPosition::Phase::Host, -1, -1, -1});
    position->exit_called.store(0, std::memory_order_relaxed);
    if (write_all(child_->fd, &job, sizeof job, MSG_NOSIGNAL)) {
      break;
    }
    stop(true);
    if (attempt > 0) {
      throw std::runtime_error("cannot hand a run to a child process (it dies at once)");
    }
  }
  // Read while the child writes: a result larger than the socket's buffer
  // cannot block it.
  std::optional<Received> received;
  try {
    received = receive(child_->fd, scenario);
  } catch (...) {
    stop(true);
    throw;
  }
  if (received) {
    if (options.event_log != nullptr) {
      options.event_log->insert(options.event_log->end(),
                                std::make_move_iterator(received->log.begin()),
                                std::make_move_iterator(received->log.end()));
    }
    switch (received->kind) {
      case Kind::Result: return std::move(received->result);
      case Kind::SimulationError: throw SimulationError(received->message);
      case Kind::OutOfMemory: throw std::bad_alloc();
      case Kind::OtherError: throw std::runtime_error(received->message);
      case Kind::Cancelled: throw RunCancelled(received->message);
    }
  }
  // The child died in the run. (Had it sent something broken instead, it
  // ends when it reads the end of its jobs or writes to the closed socket.)
  const pid_t pid = child_->pid;
  close_end(child_->fd);
  int status = 0;
  const bool waited = wait_for(pid, status);
  const RunPosition::Snapshot at = child_->position.get()->load();
  const bool called_exit = child_->position.get()->exit_called.load(std::memory_order_relaxed) != 0;
  child_.reset();

  const std::string& name = allocator.spec.name;
  if (waited && WIFSIGNALED(status)) {
    const int signal = WTERMSIG(status);
    const std::string text = signal_text(signal);
    if (signal == SIGKILL || signal == SIGTERM || signal == SIGINT || signal == SIGHUP) {
      throw RunKilled(fmt::format(
          "{} was interrupted: its process was killed by {} from outside (out of memory, or "
          "killed by a user or a batch system)",
          where(name, at), text));
    }
    throw SimulationError(fmt::format("{} crashed: {}{}", where(name, at), text, kHint));
  }
  if (waited && WIFEXITED(status)) {
    if (called_exit) {
      throw SimulationError(
          fmt::format("{} called exit({}){}", where(name, at), WEXITSTATUS(status), kHint));
    }
    throw SimulationError(
        fmt::format("{} ended the process with status {} before the run "
                    "finished{}",
                    where(name, at), WEXITSTATUS(status), kHint));
  }
  throw SimulationError(
      fmt::format("{}: the run's process ended without a result{}", where(name, at), kHint));
}

ContainedRunner& RunnerPool::local() {
  const std::lock_guard lock(mutex_);
  std::unique_ptr<ContainedRunner>& runner = runners_[std::this_thread::get_id()];
  if (!runner) {
    runner = std::make_unique<ContainedRunner>();
  }
  return *runner;
}

AllocatorResult simulate_contained(const Scenario& scenario, const Trace& trace,
                                   const PreparedAllocator& allocator, std::uint64_t seed,
                                   const RunOptions& options) {
  ContainedRunner runner;
  return runner.simulate(scenario, &trace, 0, allocator, seed, options);
}

}  // namespace mrta
