// CSV text fields (RFC 4180): writing them, shared by every CSV the project
// writes, and splitting a line into them, for the readers of trace and
// workload files.
#ifndef MRTA_CSV_HPP
#define MRTA_CSV_HPP

#include <algorithm>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mrta {

// A CSV field, quoted (RFC 4180) when it holds a comma, a quote, a carriage
// return or a line feed; as is otherwise.
std::string csv_field(std::string_view text);

// The fields of one line (inline: the kernel's readers and their fuzz
// targets use it).
// Nullopt when a quoted field is not closed or is followed by more than a
// comma. A quote inside an unquoted field is taken as it is (as traces
// written before ids were quoted have it).
inline std::optional<std::vector<std::string>> csv_fields(std::string_view line) {
  std::vector<std::string> fields;
  std::size_t i = 0;
  for (;;) {
    std::string field;
    if (i < line.size() && line[i] == '"') {
      for (++i;; ++i) {
        if (i >= line.size()) {
          return std::nullopt;  // no closing quote
        }
        if (line[i] == '"') {
          if (i + 1 < line.size() && line[i + 1] == '"') {
            field += '"';
            ++i;
          } else {
            break;
          }
        } else {
          field += line[i];
        }
      }
      ++i;  // the closing quote
      if (i < line.size() && line[i] != ',') {
        return std::nullopt;  // text after the closing quote
      }
    } else {
      const std::size_t comma = std::min(line.find(',', i), line.size());
      field = line.substr(i, comma - i);
      i = comma;
    }
    fields.push_back(std::move(field));
    if (i >= line.size()) {
      return fields;
    }
    ++i;  // the comma
  }
}

}  // namespace mrta

#endif  // MRTA_CSV_HPP
