// The one error type of the library. Every function of the public API that
// can fail throws mrta::Error (or a type derived from it); its code says
// what kind of failure it was, so that a front end can react to the kind
// without parsing the message (the mrtasim tool maps codes to its exit
// statuses in one place, tools/mrtasim/exit_status.cpp).
#ifndef MRTA_ERROR_HPP
#define MRTA_ERROR_HPP

#include <mrta/export.hpp>

#include <stdexcept>
#include <string>
#include <string_view>

namespace mrta {

enum class ErrorCode {
  // The input cannot be used: a scenario, trace, sweep or claims file, a
  // --set override, an option, a plugin that cannot be found or loaded or
  // that refuses its parameters. Nothing ran.
  BadInput,
  // An allocator's run could not finish: the plugin reported an error,
  // crashed, let an exception escape or broke an invariant of the model.
  // Only that run is lost.
  PluginFailure,
  // A file could not be read or written for reasons outside the input (a
  // full disk, permissions, a vanished directory).
  Io,
  // The work was cancelled (CancellationToken) before it finished.
  Cancelled,
  // Anything else: a bug of mrtasim, exhausted memory.
  Internal,
};

// "bad input", "plugin failure", "I/O error", "cancelled", "internal error".
MRTA_API std::string_view error_code_name(ErrorCode code);

// Where in an input file an error is: all fields are empty or 0 when
// unknown. `file` may also be "--set" for a command-line override.
struct SourceLocation {
  std::string file;
  int line = 0;     // 1-based
  int column = 0;   // 1-based
  std::string key;  // the dotted key, e.g. "tasks.max_per_cycle"

  [[nodiscard]] bool known() const { return !file.empty() || !key.empty(); }
};

class MRTA_API Error : public std::runtime_error {
 public:
  // `message` is complete on its own: it already names the file, line,
  // column and key where they are known (what() is what a user reads).
  Error(ErrorCode code, const std::string& message, SourceLocation location = {});

  [[nodiscard]] ErrorCode code() const noexcept { return code_; }
  [[nodiscard]] const SourceLocation& location() const noexcept { return location_; }

 private:
  ErrorCode code_;
  SourceLocation location_;
};

}  // namespace mrta

#endif  // MRTA_ERROR_HPP
