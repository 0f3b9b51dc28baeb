#include "child_call.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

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

void call_in_child(const std::function<void()>& body, const std::string& who,
                   const std::string& what) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    throw ScenarioError(
        fmt::format("{}: cannot check {}: pipe: {}", who, what, std::strerror(errno)));
  }
  // Buffered output must not be written twice, by the parent and by a child
  // whose plugin calls exit().
  std::fflush(nullptr);
  const pid_t child = ::fork();
  if (child < 0) {
    const int code = errno;
    ::close(fds[0]);
    ::close(fds[1]);
    throw ScenarioError(
        fmt::format("{}: cannot check {}: fork: {}", who, what, std::strerror(code)));
  }
  if (child == 0) {
    ::close(fds[0]);
    // Crash signals take their default action, whatever handlers the
    // parent (a test framework, a sanitizer) installed: the parent names it.
    for (const int signal : {SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGABRT}) {
      std::signal(signal, SIG_DFL);
    }
    std::string verdict(1, kReturned);
    try {
      body();
    } catch (const std::exception& error) {
      verdict = std::string(1, kThrew) + error.what();
    } catch (...) {
      verdict = std::string(1, kThrew) + who + ": " + what + " failed";
    }
    const bool sent = write_all(fds[1], verdict.data(), verdict.size());
    ::_exit(sent ? 0 : 1);
  }
  ::close(fds[1]);
  std::string verdict;
  char buffer[4096];
  for (;;) {
    const ::ssize_t n = ::read(fds[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) {
      continue;
    }
    if (n <= 0) {
      break;
    }
    verdict.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(child, &status, 0) < 0 && errno == EINTR) {
  }
  if (!verdict.empty() && verdict[0] == kReturned && WIFEXITED(status) &&
      WEXITSTATUS(status) == 0) {
    return;
  }
  if (!verdict.empty() && verdict[0] == kThrew) {
    throw ScenarioError(verdict.substr(1));
  }
  if (WIFSIGNALED(status)) {
    throw ScenarioError(fmt::format("{}: {} crashed: {} (to debug it: --in-process)", who, what,
                                    signal_text(WTERMSIG(status))));
  }
  throw ScenarioError(fmt::format("{}: the plugin called exit({}) during {}", who,
                                  WIFEXITED(status) ? WEXITSTATUS(status) : -1, what));
}

}  // namespace mrta
