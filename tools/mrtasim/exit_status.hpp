// The tool's exit statuses, the same for every command (README, "Exit
// status"): what went wrong decides the status, not which command it was.
// The one place where the library's error codes become exit statuses.
#ifndef MRTASIM_EXIT_STATUS_HPP
#define MRTASIM_EXIT_STATUS_HPP

#include <exception>
#include <string>

namespace mrtasim {

//   1: an allocator's run failed; the others' results are written.
//   2: bad input; nothing ran and nothing was written.
//   3: a file could not be written or read, or an internal error.
//   130: stopped by SIGINT or SIGTERM (128 + SIGINT, as a shell reports it).
inline constexpr int kExitOk = 0;
inline constexpr int kExitRunFailed = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitIoError = 3;
inline constexpr int kExitInterrupted = 130;

// The exit status for an exception that left a command, and its message:
// mrta::Error by its code (BadInput 2, PluginFailure 1, Io and Internal 3,
// Cancelled 130), option errors 2; file system errors, exhausted memory
// and anything else 3.
struct Failure {
  int status = kExitIoError;
  std::string message;  // one line, "mrtasim: ..."
};
Failure describe_failure(const std::string& command, const std::exception_ptr& failure);
// describe_failure, printed to stderr; returns the status.
int report_failure(const std::string& command, const std::exception_ptr& failure);

}  // namespace mrtasim

#endif  // MRTASIM_EXIT_STATUS_HPP
