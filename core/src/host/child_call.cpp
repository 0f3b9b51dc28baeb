#include "child_call.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <exception>

#include "scenario.hpp"

namespace mrta {
namespace {

// The child's verdict on the pipe: 'K' for a call that returned, 'E' and
// the message for one that threw. Nothing at all means it died.
constexpr char kReturned = 'K';
constexpr char kThrew = 'E';

bool write_all(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ::ssize_t n = ::write(fd, data, size);
    if (n < 0 && errno == EINTR) {
      continue;
    }
    if (n <= 0) {
      return false;
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

std::string signal_text(int signal) {
  const char* abbreviation = ::sigabbrev_np(signal);
  const char* description = ::sigdescr_np(signal);
  if (abbreviation == nullptr || description == nullptr) {
    return fmt::format("signal {}", signal);
  }
  std::string text = description;
  if (!text.empty()) {
    text[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(text[0])));
  }
  return fmt::format("SIG{} ({})", abbreviation, text);
}

namespace {

// "<who>: <what> crashed: ..." or "<who>: the plugin called exit(N) during
// <what>", from the wait status of a child that gave no verdict.
std::string death_message(int status, const std::string& who, const std::string& what) {
  if (WIFSIGNALED(status)) {
    return fmt::format("{}: {} crashed: {} (to debug it: --in-process)", who, what,
                       signal_text(WTERMSIG(status)));
  }
  return fmt::format("{}: the plugin called exit({}) during {}", who,
                     WIFEXITED(status) ? WEXITSTATUS(status) : -1, what);
}

}  // namespace

ChildCallsOutcome call_each_in_child(std::span<const ChildCall> calls) {
  ChildCallsOutcome outcome;
  if (calls.empty()) {
    return outcome;
  }
  const auto cannot = [&](const char* step, int code) {
    outcome.died = true;
    outcome.death = fmt::format("{}: cannot check {}: {}: {}", calls.front().who,
                                calls.front().what, step, std::strerror(code));
    return outcome;
  };
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    return cannot("pipe", errno);
  }
  // Buffered output must not be written twice, by the parent and by a child
  // whose plugin calls exit().
  std::fflush(nullptr);
  const pid_t child = ::fork();
  if (child < 0) {
    const int code = errno;
    ::close(fds[0]);
    ::close(fds[1]);
    return cannot("fork", code);
  }
  if (child == 0) {
    ::close(fds[0]);
    // Crash signals take their default action, whatever handlers the
    // parent (a test framework, a sanitizer) installed: the parent names it.
    for (const int signal : {SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGABRT}) {
      std::signal(signal, SIG_DFL);
    }
    // One byte per call that returned, sent at once: what a later call
    // does to the process cannot take back an earlier one's verdict.
    for (const ChildCall& call : calls) {
      std::string verdict;
      try {
        call.body();
        verdict = std::string(1, kReturned);
      } catch (const std::exception& error) {
        verdict = std::string(1, kThrew) + error.what();
      } catch (...) {
        verdict = std::string(1, kThrew) + call.who + ": " + call.what + " failed";
      }
      if (!write_all(fds[1], verdict.data(), verdict.size())) {
        ::_exit(1);
      }
      if (verdict[0] == kThrew) {
        ::_exit(0);
      }
    }
    ::_exit(0);
  }
  ::close(fds[1]);
  std::string verdicts;
  char buffer[4096];
  for (;;) {
    const ::ssize_t n = ::read(fds[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) {
      continue;
    }
    if (n <= 0) {
      break;
    }
    verdicts.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(child, &status, 0) < 0 && errno == EINTR) {
  }
  const std::size_t returned = std::min(verdicts.find_first_not_of(kReturned), verdicts.size());
  if (returned < verdicts.size() && verdicts[returned] == kThrew && returned < calls.size()) {
    outcome.returned = returned;
    outcome.thrown = verdicts.substr(returned + 1);
    return outcome;
  }
  const bool exited_cleanly = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  if (returned >= calls.size() && exited_cleanly) {
    outcome.returned = calls.size();
    return outcome;
  }
  outcome.died = true;
  if (returned < calls.size()) {
    outcome.returned = returned;
  }
  // Anything else ran in that child before the call, or after it, may
  // have killed it: only a lone call's death is surely its own.
  if (outcome.returned == 0 && (returned == 0 || calls.size() == 1)) {
    outcome.death = death_message(status, calls.front().who, calls.front().what);
  }
  return outcome;
}

void call_in_child(const std::function<void()>& body, const std::string& who,
                   const std::string& what) {
  const ChildCall call{body, who, what};
  const ChildCallsOutcome outcome = call_each_in_child({&call, 1});
  if (outcome.thrown) {
    throw ScenarioError(*outcome.thrown);
  }
  if (outcome.died) {
    throw ScenarioError(outcome.death);
  }
}

}  // namespace mrta
