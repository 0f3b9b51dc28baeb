#include "errors.hpp"

#include <charconv>

namespace mrta {

std::string_view error_code_name(ErrorCode code) {
  switch (code) {
    case ErrorCode::BadInput: return "bad input";
    case ErrorCode::PluginFailure: return "plugin failure";
    case ErrorCode::Io: return "I/O error";
    case ErrorCode::Cancelled: return "cancelled";
    case ErrorCode::Internal: break;
  }
  return "internal error";
}

Error::Error(ErrorCode code, const std::string& message, SourceLocation location)
    : std::runtime_error(message), code_(code), location_(std::move(location)) {}

SourceLocation location_of(std::string_view where, std::string_view key) {
  SourceLocation location;
  location.key = std::string(key);
  // The file name may hold ':' itself: the line and column are the last two
  // fields.
  const auto number = [](std::string_view text, int& out) {
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), out);
    return error == std::errc() && end == text.data() + text.size() && out > 0;
  };
  const std::size_t second = where.rfind(':');
  const std::size_t first = second == std::string_view::npos || second == 0
                                ? std::string_view::npos
                                : where.rfind(':', second - 1);
  if (first != std::string_view::npos && number(where.substr(second + 1), location.column) &&
      number(where.substr(first + 1, second - first - 1), location.line)) {
    location.file = std::string(where.substr(0, first));
  } else {
    location.line = 0;
    location.column = 0;
    location.file = std::string(where);
  }
  return location;
}

}  // namespace mrta
