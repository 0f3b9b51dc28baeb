// The library's internal error types, each an mrta::Error (mrta/error.hpp)
// with a fixed code, so that whatever reaches a front end carries its kind.
#ifndef MRTA_ERRORS_HPP
#define MRTA_ERRORS_HPP

#include <mrta/error.hpp>

#include <exception>
#include <filesystem>
#include <new>
#include <string>
#include <string_view>
#include <utility>

namespace mrta {

// A bad scenario, trace or sweep input: the message names the file, line,
// column and key.
class ScenarioError : public Error {
 public:
  explicit ScenarioError(const std::string& message, SourceLocation location = {})
      : Error(ErrorCode::BadInput, message, std::move(location)) {}
};

// A plugin that cannot be found or loaded, or whose table is unusable:
// bad input, found before anything runs.
class PluginError : public Error {
 public:
  explicit PluginError(const std::string& message) : Error(ErrorCode::BadInput, message) {}
};

// A file could not be read or written for reasons outside the input.
class IoError : public Error {
 public:
  explicit IoError(const std::string& message) : Error(ErrorCode::Io, message) {}
};

// A run that could not finish: the plugin reported an error, let a C++
// exception escape through the C ABI, used a turn handle after its turn, or
// an invariant of the model broke. The message names the allocator, the
// cycle and the call.
class SimulationError : public Error {
 public:
  explicit SimulationError(const std::string& message) : Error(ErrorCode::PluginFailure, message) {}
};

// The run was abandoned because its CancellationToken was cancelled: not a
// result, and not the allocator's failure.
class RunCancelled : public Error {
 public:
  explicit RunCancelled(const std::string& message) : Error(ErrorCode::Cancelled, message) {}
};

// Runs `body` and turns whatever else it throws into an mrta::Error, so that
// nothing but mrta::Error leaves the public API (docs/api.md, "Errors"):
// exhausted memory is Internal with the message below, a file system error
// Io, any other exception Internal ("internal error: ...").
inline constexpr const char* kOutOfMemoryMessage =
    "out of memory (the run needed more than the estimate that --max-memory checks; see "
    "docs/scenarios.md, \"Memory\")";
template <class Body>
decltype(auto) guarded(Body&& body) {
  try {
    return body();
  } catch (const Error&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw Error(ErrorCode::Internal, kOutOfMemoryMessage);
  } catch (const std::filesystem::filesystem_error& error) {
    throw Error(ErrorCode::Io, error.what());
  } catch (const std::exception& error) {
    throw Error(ErrorCode::Internal, std::string("internal error: ") + error.what());
  }
}

// "file:line:col" (as a Param's or an AllocatorSpec's `where`) as a
// location with `key`; a text of another form (e.g. "--set") is its file.
SourceLocation location_of(std::string_view where, std::string_view key = {});

}  // namespace mrta

#endif  // MRTA_ERRORS_HPP
