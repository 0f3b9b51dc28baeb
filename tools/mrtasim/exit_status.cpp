#include "exit_status.hpp"

#include <mrta/error.hpp>

#include <fmt/format.h>

#include <boost/program_options/errors.hpp>
#include <filesystem>
#include <iostream>
#include <new>

namespace mrtasim {

Failure describe_failure(const std::string& command, const std::exception_ptr& failure) {
  try {
    std::rethrow_exception(failure);
  } catch (const boost::program_options::error& error) {
    return {kExitBadInput, fmt::format("mrtasim {}: {} (see 'mrtasim {} --help')", command,
                                       error.what(), command)};
  } catch (const mrta::Error& error) {
    switch (error.code()) {
      case mrta::ErrorCode::BadInput:
        return {kExitBadInput, fmt::format("mrtasim: {}", error.what())};
      case mrta::ErrorCode::PluginFailure:
        return {kExitRunFailed, fmt::format("mrtasim: {}", error.what())};
      case mrta::ErrorCode::Io: return {kExitIoError, fmt::format("mrtasim: {}", error.what())};
      case mrta::ErrorCode::Cancelled:
        return {kExitInterrupted, fmt::format("mrtasim: {}", error.what())};
      case mrta::ErrorCode::Internal: break;
    }
    // The library's message says it is internal ("internal error: ...",
    // "out of memory ...").
    return {kExitIoError, fmt::format("mrtasim: {}", error.what())};
  } catch (const std::filesystem::filesystem_error& error) {
    return {kExitIoError, fmt::format("mrtasim: {}", error.what())};
  } catch (const std::bad_alloc&) {
    // The estimate that --max-memory checks is only an estimate (and leaves
    // out the allocators' own memory).
    return {kExitIoError,
            "mrtasim: out of memory (the run needed more than the estimate that --max-memory "
            "checks; see docs/scenarios.md, \"Memory\")"};
  } catch (const std::exception& error) {
    return {kExitIoError, fmt::format("mrtasim: internal error: {}", error.what())};
  } catch (...) {
    return {kExitIoError, "mrtasim: internal error"};
  }
}

int report_failure(const std::string& command, const std::exception_ptr& failure) {
  const Failure described = describe_failure(command, failure);
  std::cerr << described.message << "\n";
  return described.status;
}

}  // namespace mrtasim
