#include "csv.hpp"

namespace mrta {

std::string csv_field(std::string_view text) {
  // RFC 4180: a field with a comma, a quote or a line break (CR or LF) is
  // quoted; a plain one is written as is, so plain names give the same bytes.
  if (text.find_first_of(",\"\r\n") == std::string_view::npos) {
    return std::string(text);
  }
  std::string out = "\"";
  for (const char c : text) {
    out += c == '"' ? std::string("\"\"") : std::string(1, c);
  }
  return out + "\"";
}

}  // namespace mrta
