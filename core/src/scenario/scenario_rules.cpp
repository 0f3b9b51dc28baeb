#include "scenario_rules.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace mrta {

std::string range_text(std::int64_t value, IntRange range) {
  if (range.max == std::numeric_limits<std::int64_t>::max()) {
    return fmt::format("{} is out of range (must be >= {})", value, range.min);
  }
  return fmt::format("{} is out of range (must be {}..{})", value, range.min, range.max);
}

std::string text_problem(std::string_view text) {
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c == 0x7f) {
      return fmt::format("contains a control character (U+{:04X})", c);
    }
    // The length of a UTF-8 sequence from its lead byte; overlong forms,
    // surrogates and code points past U+10FFFF are invalid too.
    std::size_t length = c < 0x80           ? 1
                         : (c >> 5) == 0x6  ? 2
                         : (c >> 4) == 0xE  ? 3
                         : (c >> 3) == 0x1E ? 4
                                            : 0;
    if (length == 0 || i + length > text.size()) {
      return "is not valid UTF-8";
    }
    std::uint32_t point = length == 1 ? c : c & (0x7F >> length);
    for (std::size_t k = 1; k < length; ++k) {
      const auto next = static_cast<unsigned char>(text[i + k]);
      if ((next & 0xC0) != 0x80) {
        return "is not valid UTF-8";
      }
      point = (point << 6) | (next & 0x3F);
    }
    constexpr std::uint32_t kSmallest[] = {0, 0, 0x80, 0x800, 0x10000};
    if (point < kSmallest[length] || point > 0x10FFFF || (point >= 0xD800 && point <= 0xDFFF)) {
      return "is not valid UTF-8";
    }
    i += length;
  }
  return "";
}

std::string printable(std::string_view text) {
  const bool utf8 = text_problem(text) != "is not valid UTF-8";
  std::string out;
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte < 0x20 || byte == 0x7f || (byte >= 0x80 && !utf8)) {
      out += fmt::format("\\x{:02X}", byte);
    } else {
      out += c;
    }
  }
  return out;
}

std::string scenario_name_problem(std::string_view name) {
  if (name.empty()) {
    return "is empty";
  }
  if (name == "." || name == "..") {
    return "is not a directory name";
  }
  if (name.find_first_of("/\\") != std::string_view::npos) {
    return "contains a path separator";
  }
  return text_problem(name);
}

std::string probabilities_problem(const std::vector<double>& probabilities, int n_areas) {
  if (static_cast<std::int64_t>(probabilities.size()) != n_areas) {
    return fmt::format("has {} entries but areas.count is {}", probabilities.size(), n_areas);
  }
  double sum = 0;
  for (const double p : probabilities) {
    // The loader reads only finite numbers; a NaN would pass every
    // comparison below.
    if (!std::isfinite(p)) {
      return "probabilities must be finite numbers";
    }
    if (p < 0) {
      return "probabilities must be >= 0";
    }
    sum += p;
  }
  if (std::abs(sum - 1.0) > kProbabilitySumTolerance) {
    return fmt::format("must sum to 1, they sum to {}", sum);
  }
  return "";
}

const TaskType* task_larger_than_every_robot(const Scenario& scenario) {
  for (const TaskType& type : scenario.task_types) {
    const bool fits_somewhere =
        std::any_of(scenario.robots.begin(), scenario.robots.end(), [&](const RobotSpec& robot) {
          return type.cpu <= robot.cpu_capacity && type.mem <= robot.mem_capacity;
        });
    if (!fits_somewhere) {
      return &type;
    }
  }
  return nullptr;
}

std::string task_too_large_text(const TaskType& type) {
  return fmt::format("task type {} ({} cpu, {} mem) is larger than every robot", type.id, type.cpu,
                     type.mem);
}

const std::set<std::string, std::less<>>& host_allocator_keys() {
  static const std::set<std::string, std::less<>> keys = {"plugin", "load", "save"};
  return keys;
}

}  // namespace mrta
