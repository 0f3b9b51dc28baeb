// The campaign of `mrtasim sweep` (sweep_spec.hpp): --vary values (lists and
// ranges), the --where expression (a recursive-descent parser and a tree
// walker), and the expansion of the axes into points.
#include "sweep_spec.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "toml.hpp"

namespace mrta::sweep {
namespace {

constexpr std::string_view kSpaces = " \t\r\n";

std::string_view trim(std::string_view text) {
  const auto first = text.find_first_not_of(kSpaces);
  if (first == std::string_view::npos) {
    return {};
  }
  const auto last = text.find_last_not_of(kSpaces);
  return text.substr(first, last - first + 1);
}

bool is_alpha(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_';
}
bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

// Segments of [A-Za-z_][A-Za-z0-9_]* (and '-' after the first character
// when `dashes`) joined by '.', none empty.
bool is_dotted_name(std::string_view text, bool dashes) {
  if (text.empty()) {
    return false;
  }
  bool segment_start = true;
  for (const char c : text) {
    if (c == '.') {
      if (segment_start) {
        return false;
      }
      segment_start = true;
    } else if (segment_start) {
      if (!is_alpha(c)) {
        return false;
      }
      segment_start = false;
    } else if (!is_alpha(c) && !is_digit(c) && !(dashes && c == '-')) {
      return false;
    }
  }
  return !segment_start;
}

std::string join(const std::vector<std::string>& parts, std::string_view separator) {
  std::string out;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (i > 0) {
      out += separator;
    }
    out += parts[i];
  }
  return out;
}

// ---------------------------------------------------------------- values

// The text as a TOML basic string.
std::string toml_quote(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\b': out += "\\b"; break;
      case '\t': out += "\\t"; break;
      case '\n': out += "\\n"; break;
      case '\f': out += "\\f"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
          out += fmt::format("\\u{:04X}", static_cast<unsigned>(static_cast<unsigned char>(c)));
        } else {
          out += c;
        }
    }
  }
  out += '"';
  return out;
}

Value integer_value(std::int64_t number) {
  Value value;
  value.toml = fmt::format("{}", number);
  value.display = value.toml;
  value.number = static_cast<double>(number);
  return value;
}

// A float as TOML text: 12 significant digits, always with a '.' or an
// exponent; `number` is the value of that text (what the scenario sees).
Value float_value(double number) {
  if (number == 0) {
    number = 0;  // no "-0.0"
  }
  std::string text = fmt::format("{:.12g}", number);
  if (text.find_first_of(".eni") == std::string::npos) {
    text += ".0";
  }
  Value value;
  value.toml = text;
  value.display = text;
  double parsed = number;
  std::from_chars(text.data(), text.data() + text.size(), parsed);
  value.number = parsed;
  return value;
}

// One element of a list: a TOML value, else a bare string.
Value list_value(std::string_view element) {
  Value value;
  value.toml = std::string(element);
  value.display = std::string(element);
  try {
    const std::string document = fmt::format("v = {}", element);
    const toml::table table = toml::parse(std::string_view(document), std::string_view("--vary"));
    const toml::node* node = table.get("v");
    if (table.size() == 1 && node != nullptr) {
      if (const auto* integer = node->as_integer()) {
        value.number = static_cast<double>(integer->get());
      } else if (const auto* floating = node->as_floating_point()) {
        value.number = floating->get();
      } else if (const auto* boolean = node->as_boolean()) {
        value.boolean = boolean->get();
        value.display = boolean->get() ? "true" : "false";
      } else if (const auto* string = node->as_string()) {
        value.display = string->get();
      }
      return value;
    }
  } catch (const toml::parse_error&) {
    // Not TOML: a bare string, as --set takes it.
  }
  value.toml = toml_quote(element);
  // An integer past the TOML range (a 64-bit seed from 2^63 up) is handed
  // over as its decimal string, which `seed` takes, and is still a number
  // for --where.
  if (const auto big = parse_seed(element)) {
    value.number = static_cast<double>(*big);
  }
  return value;
}

// The value as the scenario reads it, as text: equal for values that give
// the same scenario however they are written. An integer equals a float of
// the same value (a number parameter takes both); integers past 2^53 are
// kept exact.
std::string canonical(const Value& value) {
  try {
    const std::string document = fmt::format("v = {}", value.toml);
    const toml::table table = toml::parse(std::string_view(document), std::string_view("--vary"));
    const toml::node& node = *table.get("v");
    const auto number = [](double x) {
      return fmt::format("number {:.17g}", x == 0 ? 0.0 : x);  // -0.0 is 0.0
    };
    if (const auto* integer = node.as_integer()) {
      constexpr std::int64_t kExact = std::int64_t{1} << 53;
      const std::int64_t i = integer->get();
      return i >= -kExact && i <= kExact ? number(static_cast<double>(i))
                                         : fmt::format("integer {}", i);
    }
    if (const auto* floating = node.as_floating_point()) {
      return number(floating->get());
    }
    if (const auto* string = node.as_string()) {
      return "string " + string->get();
    }
    // Booleans, arrays, tables, dates: toml++'s own formatting.
    std::ostringstream out;
    out << toml::toml_formatter(table, toml::format_flags::none);
    return "toml " + out.str();
  } catch (const toml::parse_error&) {
    return "text " + value.toml;  // not reached: every value's toml parses
  }
}

// A number of a range, as written.
struct Number {
  double value = 0;
  std::int64_t integer = 0;
  bool is_integer = false;
};

// TOML-style: [+-]digits, optionally .digits, optionally [eE][+-]digits.
// Returns nullopt when malformed; throws `out_of_range` text via `error`.
std::optional<Number> parse_number(std::string_view text, std::string* error) {
  std::size_t i = 0;
  const auto digits = [&] {
    const std::size_t start = i;
    while (i < text.size() && is_digit(text[i])) {
      ++i;
    }
    return i > start;
  };
  if (i < text.size() && (text[i] == '+' || text[i] == '-')) {
    ++i;
  }
  if (!digits()) {
    return std::nullopt;
  }
  bool is_integer = true;
  if (i < text.size() && text[i] == '.') {
    ++i;
    if (!digits()) {
      return std::nullopt;
    }
    is_integer = false;
  }
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    if (i < text.size() && (text[i] == '+' || text[i] == '-')) {
      ++i;
    }
    if (!digits()) {
      return std::nullopt;
    }
    is_integer = false;
  }
  if (i != text.size()) {
    return std::nullopt;
  }
  // from_chars takes no '+'.
  const std::string_view body = text.front() == '+' ? text.substr(1) : text;
  const char* const first = body.data();
  const char* const last = body.data() + body.size();
  Number number;
  number.is_integer = is_integer;
  if (is_integer) {
    const auto result = std::from_chars(first, last, number.integer);
    if (result.ec != std::errc{}) {
      *error = fmt::format("'{}' is out of range", text);
      return std::nullopt;
    }
    number.value = static_cast<double>(number.integer);
  } else {
    const auto result = std::from_chars(first, last, number.value);
    if (result.ec != std::errc{} || !std::isfinite(number.value)) {
      *error = fmt::format("'{}' is out of range", text);
      return std::nullopt;
    }
  }
  return number;
}

// A --vary argument being parsed: the argument for messages.
class VaryParser {
 public:
  explicit VaryParser(std::string_view argument) : argument_(argument) {}

  Axis parse() {
    const auto equals = argument_.find('=');
    if (equals == std::string_view::npos) {
      fail("expected KEY=VALUES");
    }
    const std::string_view key = trim(argument_.substr(0, equals));
    const std::string_view values = trim(argument_.substr(equals + 1));
    if (key.empty()) {
      fail("no key");
    }
    if (!is_dotted_name(key, true)) {
      fail(fmt::format("'{}' is not a scenario key (dotted names of letters, digits, _ and -)",
                       key));
    }
    if (values.empty()) {
      fail("no values");
    }
    Axis axis;
    axis.key = std::string(key);
    const bool range = looks_like_range(values);
    axis.values = range ? parse_range(values) : parse_list(values);
    std::set<std::string, std::less<>> seen;
    for (const Value& value : axis.values) {
      if (!seen.insert(value.toml).second) {
        fail(range ? fmt::format("the range gives {} twice (finer than 12 significant digits)",
                                 value.display)
                   : fmt::format("value {} is given twice", value.toml));
      }
    }
    // Values written differently that the scenario reads as the same value
    // (7 and +7, 7 and 7.0, area and 'area', [1,2] and [1, 2]) would run
    // the same point twice under two names.
    std::map<std::string, std::size_t, std::less<>> same;
    for (std::size_t i = 0; i < axis.values.size(); ++i) {
      const auto [found, inserted] = same.emplace(canonical(axis.values[i]), i);
      if (!inserted) {
        fail(fmt::format("values {} and {} are the same point (duplicates are refused)",
                         axis.values[found->second].toml, axis.values[i].toml));
      }
    }
    return axis;
  }

 private:
  [[noreturn]] void fail(std::string_view message) const {
    throw SpecError(fmt::format("--vary '{}': {}", argument_, message));
  }

  // START..STOP[:...] when the text has ".." and nothing of a list, and
  // begins like a number (so a bare string like "a..b" stays a string).
  static bool looks_like_range(std::string_view values) {
    const auto dots = values.find("..");
    if (dots == std::string_view::npos || values.find_first_of(",\"'[]{}") != std::string::npos) {
      return false;
    }
    const std::string_view start = values.substr(0, dots);
    if (start.empty()) {
      return true;
    }
    const char c = start.front();
    return is_digit(c) || c == '+' || c == '-' || c == '.';
  }

  Number number(std::string_view text, std::string_view what) const {
    if (text.empty()) {
      fail(fmt::format("the range has no {}", what));
    }
    std::string error;
    const auto number = parse_number(text, &error);
    if (!number) {
      fail(error.empty() ? fmt::format("the {} '{}' is not a number", what, text) : error);
    }
    return *number;
  }

  [[noreturn]] void too_many(std::string_view count) const {
    fail(fmt::format("the range has {} values, more than the limit of {}", count, kMaxPoints));
  }

  // An exact count (integer ranges and log ranges).
  void check_count(std::uint64_t count) const {
    if (count > kMaxPoints) {
      too_many(fmt::format("{}", count));
    }
  }

  // A count computed in floating point (float and geometric ranges):
  // exact while a double holds it, else its magnitude.
  void check_count(double count) const {
    if (count <= static_cast<double>(kMaxPoints)) {
      return;
    }
    if (!std::isfinite(count)) {
      fail(
          fmt::format("the range has more values than a double can count (over 1.8e308), the "
                      "limit is {}",
                      kMaxPoints));
    }
    if (count < 9007199254740992.0) {  // 2^53: every integer is exact
      too_many(fmt::format("{}", static_cast<std::uint64_t>(count)));
    }
    too_many(fmt::format("about {:.3g}", count));
  }

  std::vector<Value> parse_range(std::string_view values) const {
    const auto dots = values.find("..");
    const std::string_view start_text = trim(values.substr(0, dots));
    std::string_view rest = values.substr(dots + 2);
    std::string_view suffix;
    bool has_suffix = false;
    if (const auto colon = rest.find(':'); colon != std::string_view::npos) {
      suffix = trim(rest.substr(colon + 1));
      rest = rest.substr(0, colon);
      has_suffix = true;
    }
    const Number start = number(start_text, "start");
    const Number stop = number(trim(rest), "stop");
    if (stop.value < start.value) {
      fail("the stop is below the start");
    }
    if (has_suffix && !suffix.empty() && suffix.front() == '*') {
      return geometric(start, stop, number(trim(suffix.substr(1)), "factor"));
    }
    if (has_suffix && suffix.starts_with("log")) {
      return logarithmic(start, stop, suffix.substr(3));
    }
    Number step;
    step.value = 1;
    step.integer = 1;
    step.is_integer = true;
    if (has_suffix) {
      step = number(suffix, "step");
    }
    if (!(step.value > 0)) {
      fail("the step must be > 0");
    }
    return start.is_integer && step.is_integer ? integer_steps(start, stop, step)
                                               : float_steps(start, stop, step);
  }

  std::vector<Value> integer_steps(const Number& start, const Number& stop,
                                   const Number& step) const {
    std::int64_t last = stop.integer;
    if (!stop.is_integer) {
      // A float stop: the last integer not above it. Past the integer range
      // the count is far over the limit (the stop is >= the start).
      const double floor = std::floor(stop.value);
      if (!(floor < 9.2e18)) {
        check_count((floor - start.value) / step.value + 1);
      }
      last = static_cast<std::int64_t>(floor);
    }
    // stop >= start, so the span fits 64 unsigned bits; the count may not
    // (the whole int64 range with step 1 has 2^64 values).
    const auto span = static_cast<std::uint64_t>(last) - static_cast<std::uint64_t>(start.integer);
    const std::uint64_t steps = span / static_cast<std::uint64_t>(step.integer);
    if (steps == std::numeric_limits<std::uint64_t>::max()) {
      too_many("18446744073709551616");
    }
    const std::uint64_t count = steps + 1;
    check_count(count);
    std::vector<Value> out;
    out.reserve(count);
    for (std::uint64_t i = 0; i < count; ++i) {
      // In unsigned arithmetic: i * step may exceed the int64 range when START < 0.
      out.push_back(
          integer_value(static_cast<std::int64_t>(static_cast<std::uint64_t>(start.integer) +
                                                  i * static_cast<std::uint64_t>(step.integer))));
    }
    return out;
  }

  std::vector<Value> float_steps(const Number& start, const Number& stop,
                                 const Number& step) const {
    const double steps = (stop.value - start.value) / step.value;
    check_count(steps + 1);
    const double count = std::floor(steps * (1 + 1e-12) + 1e-9) + 1;
    check_count(count);
    std::vector<Value> out;
    out.reserve(static_cast<std::size_t>(count));
    for (std::size_t i = 0; i < static_cast<std::size_t>(count); ++i) {
      const double value = start.value + static_cast<double>(i) * step.value;
      if (!std::isfinite(value)) {
        fail("the values overflow");
      }
      out.push_back(float_value(value));
    }
    return out;
  }

  // START * FACTOR^i up to STOP; integers when START and FACTOR are.
  std::vector<Value> geometric(const Number& start, const Number& stop,
                               const Number& factor) const {
    if (!(start.value > 0)) {
      fail("the start must be > 0 for a geometric range");
    }
    if (!(factor.value > 1)) {
      fail("the factor must be > 1");
    }
    std::vector<Value> out;
    if (start.is_integer && factor.is_integer) {
      std::int64_t value = start.integer;
      for (;;) {
        if (static_cast<double>(value) > stop.value) {
          break;
        }
        out.push_back(integer_value(value));
        std::int64_t next = 0;
        if (__builtin_mul_overflow(value, factor.integer, &next)) {
          break;
        }
        value = next;
      }
      return out;
    }
    const double limit = stop.value * (1 + 1e-9);
    // The count of START * FACTOR^i <= STOP, known before making them.
    check_count(std::floor(std::log(limit / start.value) / std::log(factor.value)) + 1);
    for (std::size_t i = 0;; ++i) {
      const double value = start.value * std::pow(factor.value, static_cast<double>(i));
      if (!(value <= limit)) {
        break;
      }
      if (out.size() == kMaxPoints) {
        fail(fmt::format("the range has more values than the limit of {}", kMaxPoints));
      }
      out.push_back(float_value(value));
    }
    return out;
  }

  // N log-spaced floats from START to STOP, both ends exact.
  std::vector<Value> logarithmic(const Number& start, const Number& stop,
                                 std::string_view count_text) const {
    std::uint64_t count = 0;
    const char* const last = count_text.data() + count_text.size();
    const auto result = std::from_chars(count_text.data(), last, count);
    if (count_text.empty() || !is_digit(count_text.front()) || result.ptr != last ||
        (result.ec != std::errc{} && result.ec != std::errc::result_out_of_range)) {
      fail(fmt::format("'log{}' is not logN with N a number of points", count_text));
    }
    if (result.ec == std::errc::result_out_of_range) {
      too_many(count_text);  // past 2^64 - 1: as written
    }
    if (count < 2) {
      fail("a log range needs N >= 2 points");
    }
    check_count(count);
    if (!(start.value > 0)) {
      fail("the start must be > 0 for a log range");
    }
    if (!(stop.value > start.value)) {
      fail("the stop must be above the start for a log range");
    }
    const double low = std::log(start.value);
    const double step = (std::log(stop.value) - low) / static_cast<double>(count - 1);
    std::vector<Value> out;
    out.reserve(count);
    for (std::uint64_t i = 0; i < count; ++i) {
      const double value = i == 0           ? start.value
                           : i == count - 1 ? stop.value
                                            : std::exp(low + static_cast<double>(i) * step);
      out.push_back(float_value(value));
    }
    return out;
  }

  // Elements split at commas outside brackets, braces and quotes.
  std::vector<Value> parse_list(std::string_view values) const {
    std::vector<std::string_view> elements;
    std::string closers;  // the brackets open, innermost last
    std::size_t element_start = 0;
    for (std::size_t i = 0; i < values.size(); ++i) {
      const char c = values[i];
      if (c == '"' || c == '\'') {
        std::size_t j = i + 1;
        while (j < values.size() && values[j] != c) {
          j += (c == '"' && values[j] == '\\') ? 2 : 1;
        }
        if (j >= values.size()) {
          fail(fmt::format("unterminated string {}", values.substr(i)));
        }
        i = j;
      } else if (c == '[' || c == '{') {
        closers += c == '[' ? ']' : '}';
      } else if (c == ']' || c == '}') {
        if (closers.empty() || closers.back() != c) {
          fail(fmt::format("unmatched '{}'", c));
        }
        closers.pop_back();
      } else if (c == ',' && closers.empty()) {
        elements.push_back(values.substr(element_start, i - element_start));
        element_start = i + 1;
      }
    }
    if (!closers.empty()) {
      fail(fmt::format("unterminated '{}'", closers.back() == ']' ? '[' : '{'));
    }
    elements.push_back(values.substr(element_start));
    std::vector<Value> out;
    out.reserve(elements.size());
    for (std::size_t i = 0; i < elements.size(); ++i) {
      const std::string_view element = trim(elements[i]);
      if (element.empty()) {
        fail(fmt::format("empty value {}", i + 1));
      }
      out.push_back(list_value(element));
    }
    return out;
  }

  std::string_view argument_;
};

}  // namespace

Axis parse_vary(std::string_view argument) {
  return VaryParser(argument).parse();
}

// ------------------------------------------------------------- condition

struct Condition::Node {
  enum class Kind { kNumber, kString, kBoolean, kName, kNegate, kNot, kAnd, kOr, kCompare, kArith };
  Kind kind = Kind::kNumber;
  std::string op;      // kCompare: == != < <= > >=; kArith: + - * / %
  double number = 0;   // kNumber
  std::string string;  // kString
  bool boolean = false;
  std::size_t index = 0;  // kName: into the keys / values
  std::unique_ptr<const Node> left;
  std::unique_ptr<const Node> right;
};

namespace {

using Node = Condition::Node;
using Kind = Condition::Node::Kind;

constexpr int kMaxDepth = 200;

struct Token {
  enum class Type { kNumber, kString, kName, kOp, kEnd };
  Type type = Type::kEnd;
  std::string text;    // as written (for messages); the operator or name
  std::string string;  // kString: the content
  double number = 0;
  std::size_t column = 0;  // 1-based
};

class ExpressionParser {
 public:
  ExpressionParser(std::string_view expression, const std::vector<std::string>& keys)
      : expression_(expression), keys_(keys) {}

  std::unique_ptr<const Node> parse() {
    tokenize();
    if (tokens_.size() == 1) {
      fail("the expression is empty");
    }
    auto root = parse_or(0);
    if (peek().type != Token::Type::kEnd) {
      syntax(peek(), "an operator or the end");
    }
    return root;
  }

 private:
  [[noreturn]] void fail(std::string_view message) const {
    throw SpecError(fmt::format("--where '{}': {}", expression_, message));
  }

  [[noreturn]] void fail_at(std::size_t column, std::string_view message) const {
    fail(fmt::format("column {}: {}", column, message));
  }

  [[noreturn]] void syntax(const Token& found, std::string_view expected) const {
    fail_at(found.column,
            fmt::format("expected {}, found {}", expected,
                        found.type == Token::Type::kEnd ? std::string("the end")
                                                        : fmt::format("'{}'", found.text)));
  }

  // ---- lexer

  void tokenize() {
    std::size_t i = 0;
    const std::string_view s = expression_;
    while (i < s.size()) {
      const char c = s[i];
      if (kSpaces.find(c) != std::string_view::npos) {
        ++i;
        continue;
      }
      Token token;
      token.column = i + 1;
      const std::size_t start = i;
      if (is_digit(c)) {
        while (i < s.size() && is_digit(s[i])) {
          ++i;
        }
        if (i + 1 < s.size() && s[i] == '.' && is_digit(s[i + 1])) {
          ++i;
          while (i < s.size() && is_digit(s[i])) {
            ++i;
          }
        }
        if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
          std::size_t j = i + 1;
          if (j < s.size() && (s[j] == '+' || s[j] == '-')) {
            ++j;
          }
          if (j < s.size() && is_digit(s[j])) {
            i = j;
            while (i < s.size() && is_digit(s[i])) {
              ++i;
            }
          }
        }
        token.type = Token::Type::kNumber;
        token.text = std::string(s.substr(start, i - start));
        const auto result =
            std::from_chars(token.text.data(), token.text.data() + token.text.size(), token.number);
        if (result.ec != std::errc{} || !std::isfinite(token.number)) {
          fail_at(token.column, fmt::format("the number {} is out of range", token.text));
        }
      } else if (c == '"' || c == '\'') {
        ++i;
        bool closed = false;
        while (i < s.size()) {
          if (s[i] == c) {
            closed = true;
            ++i;
            break;
          }
          if (c == '"' && s[i] == '\\' && i + 1 < s.size()) {
            const char escaped = s[i + 1];
            token.string += escaped == 'n' ? '\n' : escaped == 't' ? '\t' : escaped;
            i += 2;
          } else {
            token.string += s[i];
            ++i;
          }
        }
        if (!closed) {
          fail_at(token.column, "unterminated string");
        }
        token.type = Token::Type::kString;
        token.text = std::string(s.substr(start, i - start));
      } else if (is_alpha(c)) {
        for (;;) {
          while (i < s.size() && (is_alpha(s[i]) || is_digit(s[i]))) {
            ++i;
          }
          if (i + 1 < s.size() && s[i] == '.' && is_alpha(s[i + 1])) {
            ++i;
          } else {
            break;
          }
        }
        token.text = std::string(s.substr(start, i - start));
        token.type = (token.text == "and" || token.text == "or" || token.text == "not")
                         ? Token::Type::kOp
                         : Token::Type::kName;
      } else {
        const std::string_view two = s.substr(i, 2);
        if (two == "||" || two == "&&" || two == "==" || two == "!=" || two == "<=" ||
            two == ">=") {
          token.text = std::string(two);
        } else if (std::string_view("!<>+-*/%()").find(c) != std::string_view::npos) {
          token.text = std::string(1, c);
        } else if (c == '=') {
          fail_at(token.column, "unexpected '=' (compare with '==')");
        } else if (c == '|' || c == '&') {
          fail_at(token.column, fmt::format("unexpected '{}' (use '{}{}')", c, c, c));
        } else {
          fail_at(token.column, fmt::format("unexpected character '{}'", c));
        }
        token.type = Token::Type::kOp;
        i += token.text.size();
      }
      tokens_.push_back(std::move(token));
    }
    Token end;
    end.column = s.size() + 1;
    tokens_.push_back(std::move(end));
  }

  // ---- parser

  [[nodiscard]] const Token& peek() const { return tokens_[position_]; }

  bool accept(std::string_view op1, std::string_view op2 = {}) {
    const Token& token = peek();
    if (token.type == Token::Type::kOp &&
        (token.text == op1 || (!op2.empty() && token.text == op2))) {
      ++position_;
      return true;
    }
    return false;
  }

  static std::unique_ptr<const Node> binary(Kind kind, std::string op,
                                            std::unique_ptr<const Node> left,
                                            std::unique_ptr<const Node> right) {
    auto node = std::make_unique<Node>();
    node->kind = kind;
    node->op = std::move(op);
    node->left = std::move(left);
    node->right = std::move(right);
    return node;
  }

  void descend(int depth) const {
    if (depth > kMaxDepth) {
      fail_at(peek().column, "the expression is nested too deeply");
    }
  }

  std::unique_ptr<const Node> parse_or(int depth) {
    descend(depth);
    auto left = parse_and(depth + 1);
    while (accept("||", "or")) {
      left = binary(Kind::kOr, "or", std::move(left), parse_and(depth + 1));
    }
    return left;
  }

  std::unique_ptr<const Node> parse_and(int depth) {
    auto left = parse_not(depth);
    while (accept("&&", "and")) {
      left = binary(Kind::kAnd, "and", std::move(left), parse_not(depth));
    }
    return left;
  }

  std::unique_ptr<const Node> parse_not(int depth) {
    descend(depth);
    if (accept("!", "not")) {
      auto node = std::make_unique<Node>();
      node->kind = Kind::kNot;
      node->left = parse_not(depth + 1);
      return node;
    }
    return parse_comparison(depth);
  }

  static bool is_comparison(const Token& token) {
    return token.type == Token::Type::kOp &&
           (token.text == "==" || token.text == "!=" || token.text == "<" || token.text == "<=" ||
            token.text == ">" || token.text == ">=");
  }

  std::unique_ptr<const Node> parse_comparison(int depth) {
    auto left = parse_additive(depth);
    if (!is_comparison(peek())) {
      return left;
    }
    std::string op = peek().text;
    ++position_;
    auto node = binary(Kind::kCompare, std::move(op), std::move(left), parse_additive(depth));
    if (is_comparison(peek())) {
      fail_at(
          peek().column,
          fmt::format("comparisons do not chain: expected 'and' or 'or', found '{}'", peek().text));
    }
    return node;
  }

  std::unique_ptr<const Node> parse_additive(int depth) {
    auto left = parse_multiplicative(depth);
    for (;;) {
      const std::string op = peek().text;
      if (!accept("+", "-")) {
        return left;
      }
      left = binary(Kind::kArith, op, std::move(left), parse_multiplicative(depth));
    }
  }

  std::unique_ptr<const Node> parse_multiplicative(int depth) {
    auto left = parse_unary(depth);
    for (;;) {
      const std::string op = peek().text;
      if (!accept("*", "/") && !accept("%")) {
        return left;
      }
      left = binary(Kind::kArith, op, std::move(left), parse_unary(depth));
    }
  }

  std::unique_ptr<const Node> parse_unary(int depth) {
    descend(depth);
    if (accept("-")) {
      auto node = std::make_unique<Node>();
      node->kind = Kind::kNegate;
      node->left = parse_unary(depth + 1);
      return node;
    }
    return parse_primary(depth);
  }

  std::unique_ptr<const Node> parse_primary(int depth) {
    const Token& token = peek();
    auto node = std::make_unique<Node>();
    switch (token.type) {
      case Token::Type::kNumber:
        node->kind = Kind::kNumber;
        node->number = token.number;
        break;
      case Token::Type::kString:
        node->kind = Kind::kString;
        node->string = token.string;
        break;
      case Token::Type::kName:
        if (token.text == "true" || token.text == "false") {
          node->kind = Kind::kBoolean;
          node->boolean = token.text == "true";
        } else {
          node->kind = Kind::kName;
          node->index = key_index(token.text);
        }
        break;
      case Token::Type::kOp:
        if (token.text == "(") {
          ++position_;
          auto inner = parse_or(depth + 1);
          if (!accept(")")) {
            syntax(peek(), "an operator or ')'");
          }
          return inner;
        }
        syntax(token, "a value");
      case Token::Type::kEnd: syntax(token, "a value");
    }
    ++position_;
    return node;
  }

  std::size_t key_index(const std::string& name) const {
    for (std::size_t i = 0; i < keys_.size(); ++i) {
      if (keys_[i] == name) {
        return i;
      }
    }
    fail(fmt::format("'{}' is not a varied key (varied: {})", name,
                     keys_.empty() ? std::string("none") : join(keys_, ", ")));
  }

  std::string_view expression_;
  const std::vector<std::string>& keys_;
  std::vector<Token> tokens_;
  std::size_t position_ = 0;
};

// A value during evaluation.
struct Result {
  enum class Type { kNumber, kString, kBoolean };
  Type type = Type::kNumber;
  double number = 0;
  bool boolean = false;
  std::string_view string;
};

const char* type_name(Result::Type type) {
  switch (type) {
    case Result::Type::kNumber: return "a number";
    case Result::Type::kString: return "a string";
    case Result::Type::kBoolean: return "a boolean";
  }
  return "a value";
}

class Evaluator {
 public:
  Evaluator(const std::string& text, const std::vector<const Value*>& values)
      : text_(text), values_(values) {}

  Result evaluate(const Node& node) const {
    switch (node.kind) {
      case Kind::kNumber: return number(node.number);
      case Kind::kString: return string(node.string);
      case Kind::kBoolean: return boolean(node.boolean);
      case Kind::kName: return name(node.index);
      case Kind::kNegate: {
        const Result operand = evaluate(*node.left);
        if (operand.type != Result::Type::kNumber) {
          fail(fmt::format("cannot negate {} (-)", type_name(operand.type)));
        }
        return number(-operand.number);
      }
      case Kind::kNot: return boolean(!truth(evaluate(*node.left), "not"));
      case Kind::kAnd:
        return boolean(truth(evaluate(*node.left), "and") && truth(evaluate(*node.right), "and"));
      case Kind::kOr:
        return boolean(truth(evaluate(*node.left), "or") || truth(evaluate(*node.right), "or"));
      case Kind::kCompare: return compare(node);
      case Kind::kArith: return arithmetic(node);
    }
    return boolean(false);
  }

  [[noreturn]] void fail(std::string_view message) const {
    throw SpecError(fmt::format("--where '{}': {}", text_, message));
  }

 private:
  static Result number(double value) {
    Result result;
    result.type = Result::Type::kNumber;
    result.number = value;
    return result;
  }
  static Result string(std::string_view value) {
    Result result;
    result.type = Result::Type::kString;
    result.string = value;
    return result;
  }
  static Result boolean(bool value) {
    Result result;
    result.type = Result::Type::kBoolean;
    result.boolean = value;
    return result;
  }

  Result name(std::size_t index) const {
    if (index >= values_.size() || values_[index] == nullptr) {
      throw std::invalid_argument(
          fmt::format("--where '{}': no value for varied key {}", text_, index + 1));
    }
    const Value& value = *values_[index];
    if (value.number) {
      return number(*value.number);
    }
    if (value.boolean) {
      return boolean(*value.boolean);
    }
    return string(value.display);
  }

  bool truth(const Result& result, std::string_view op) const {
    if (result.type != Result::Type::kBoolean) {
      fail(fmt::format("'{}' needs true/false, not {}", op, type_name(result.type)));
    }
    return result.boolean;
  }

  Result compare(const Node& node) const {
    const Result left = evaluate(*node.left);
    const Result right = evaluate(*node.right);
    const std::string& op = node.op;
    const bool equality = op == "==" || op == "!=";
    const bool same = left.type == right.type;
    if (!same || (!equality && left.type == Result::Type::kBoolean)) {
      fail(fmt::format("cannot compare {} with {} ({})", type_name(left.type),
                       type_name(right.type), op));
    }
    int order = 0;  // <0, 0, >0; for numbers NaN compares unequal to all
    bool unordered = false;
    switch (left.type) {
      case Result::Type::kNumber:
        if (left.number < right.number) {
          order = -1;
        } else if (left.number > right.number) {
          order = 1;
        } else if (left.number != right.number) {
          unordered = true;
        }
        break;
      case Result::Type::kString: {
        const int c = left.string.compare(right.string);
        order = c < 0 ? -1 : c > 0 ? 1 : 0;
        break;
      }
      case Result::Type::kBoolean: order = left.boolean == right.boolean ? 0 : 1; break;
    }
    if (unordered) {
      return boolean(op == "!=");
    }
    if (op == "==") {
      return boolean(order == 0);
    }
    if (op == "!=") {
      return boolean(order != 0);
    }
    if (op == "<") {
      return boolean(order < 0);
    }
    if (op == "<=") {
      return boolean(order <= 0);
    }
    if (op == ">") {
      return boolean(order > 0);
    }
    return boolean(order >= 0);
  }

  Result arithmetic(const Node& node) const {
    const Result left = evaluate(*node.left);
    const Result right = evaluate(*node.right);
    const std::string& op = node.op;
    if (left.type != Result::Type::kNumber || right.type != Result::Type::kNumber) {
      fail(fmt::format("cannot compute {} {} {}", type_name(left.type), op, type_name(right.type)));
    }
    if ((op == "/" || op == "%") && right.number == 0) {
      fail(fmt::format("division by zero ({})", op));
    }
    if (op == "+") {
      return number(left.number + right.number);
    }
    if (op == "-") {
      return number(left.number - right.number);
    }
    if (op == "*") {
      return number(left.number * right.number);
    }
    if (op == "/") {
      return number(left.number / right.number);
    }
    return number(std::fmod(left.number, right.number));
  }

  const std::string& text_;
  const std::vector<const Value*>& values_;
};

// The type of `node` when it is known without the values.
std::optional<Result::Type> static_type(const Node& node) {
  switch (node.kind) {
    case Kind::kNumber:
    case Kind::kNegate:
    case Kind::kArith: return Result::Type::kNumber;
    case Kind::kString: return Result::Type::kString;
    case Kind::kName: return std::nullopt;
    case Kind::kBoolean:
    case Kind::kNot:
    case Kind::kAnd:
    case Kind::kOr:
    case Kind::kCompare: return Result::Type::kBoolean;
  }
  return std::nullopt;
}

[[noreturn]] void not_boolean(const std::string& text, Result::Type type) {
  throw SpecError(fmt::format("--where '{}' gives {}, not true/false", text, type_name(type)));
}

}  // namespace

Condition Condition::parse(std::string_view expression, const std::vector<std::string>& keys) {
  Condition condition;
  condition.text_ = std::string(expression);
  std::unique_ptr<const Node> root = ExpressionParser(expression, keys).parse();
  if (const auto type = static_type(*root); type && *type != Result::Type::kBoolean) {
    not_boolean(condition.text_, *type);
  }
  condition.root_ = std::move(root);
  return condition;
}

bool Condition::evaluate(const std::vector<const Value*>& values) const {
  if (!root_) {
    return true;
  }
  const Result result = Evaluator(text_, values).evaluate(*root_);
  if (result.type != Result::Type::kBoolean) {
    not_boolean(text_, result.type);
  }
  return result.boolean;
}

// ---------------------------------------------------------------- expand

std::vector<Point> expand(const std::vector<Axis>& axes, const std::vector<std::string>& zips,
                          const std::optional<Condition>& where) {
  if (axes.empty()) {
    throw SpecError("give at least one --vary KEY=VALUES");
  }
  std::vector<std::string> keys;
  keys.reserve(axes.size());
  for (const Axis& axis : axes) {
    for (const std::string& key : keys) {
      if (key == axis.key) {
        throw SpecError(fmt::format("--vary '{}' is given twice", axis.key));
      }
    }
    if (axis.values.empty()) {
      throw SpecError(fmt::format("--vary '{}' has no values", axis.key));
    }
    keys.push_back(axis.key);
  }
  const auto axis_index = [&](std::string_view key) -> std::optional<std::size_t> {
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (keys[i] == key) {
        return i;
      }
    }
    return std::nullopt;
  };

  // zip_of[i]: the zip group of axis i, or npos.
  constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  std::vector<std::size_t> zip_of(axes.size(), kNone);
  std::vector<std::vector<std::size_t>> groups;
  for (const std::string& zip : zips) {
    const auto fail = [&](std::string_view message) {
      throw SpecError(fmt::format("--zip '{}': {}", zip, message));
    };
    std::vector<std::size_t> members;
    std::string_view rest = zip;
    for (;;) {
      const auto comma = rest.find(',');
      const std::string_view name = trim(rest.substr(0, comma));
      if (name.empty()) {
        fail("empty key");
      }
      const auto index = axis_index(name);
      if (!index) {
        fail(fmt::format("'{}' is not a varied key (varied: {})", name, join(keys, ", ")));
      }
      for (const std::size_t member : members) {
        if (member == *index) {
          fail(fmt::format("'{}' is named twice", name));
        }
      }
      if (zip_of[*index] != kNone) {
        fail(fmt::format("'{}' is already in --zip '{}'", name, zips[zip_of[*index]]));
      }
      members.push_back(*index);
      if (comma == std::string_view::npos) {
        break;
      }
      rest = rest.substr(comma + 1);
    }
    if (members.size() < 2) {
      fail("name at least two varied keys, separated by commas");
    }
    for (const std::size_t member : members) {
      if (axes[member].values.size() != axes[members.front()].values.size()) {
        fail(fmt::format("zipped keys need as many values each: {} has {}, {} has {}",
                         keys[members.front()], axes[members.front()].values.size(), keys[member],
                         axes[member].values.size()));
      }
    }
    for (const std::size_t member : members) {
      zip_of[member] = groups.size();
    }
    groups.push_back(std::move(members));
  }

  // The dimensions, in the order of their first axis; dimension_of[i] is
  // the dimension of axis i.
  std::vector<std::size_t> dimension_of(axes.size(), kNone);
  std::vector<std::size_t> lengths;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    if (dimension_of[i] != kNone) {
      continue;
    }
    if (zip_of[i] == kNone) {
      dimension_of[i] = lengths.size();
    } else {
      for (const std::size_t member : groups[zip_of[i]]) {
        dimension_of[member] = lengths.size();
      }
    }
    lengths.push_back(axes[i].values.size());
  }
  std::size_t total = 1;
  for (const std::size_t length : lengths) {
    if (__builtin_mul_overflow(total, length, &total)) {
      throw SpecError(fmt::format(
          "the campaign has too many points to count, more than the limit of {}", kMaxPoints));
    }
  }
  if (total > kMaxPoints) {
    throw SpecError(
        fmt::format("the campaign has {} points, more than the limit of {}", total, kMaxPoints));
  }

  std::vector<Point> points;
  std::vector<std::size_t> counter(lengths.size(), 0);  // the last dimension moves fastest
  std::vector<const Value*> values(axes.size(), nullptr);
  for (std::size_t n = 0; n < total; ++n) {
    for (std::size_t i = 0; i < axes.size(); ++i) {
      values[i] = &axes[i].values[counter[dimension_of[i]]];
    }
    if (!where || where->evaluate(values)) {
      Point point;
      point.assignments.reserve(axes.size());
      for (std::size_t i = 0; i < axes.size(); ++i) {
        point.assignments.emplace_back(keys[i], *values[i]);
      }
      points.push_back(std::move(point));
    }
    for (std::size_t d = lengths.size(); d-- > 0;) {
      if (++counter[d] < lengths[d]) {
        break;
      }
      counter[d] = 0;
    }
  }
  if (points.empty()) {
    throw SpecError(fmt::format("--where '{}' leaves no point of the {}",
                                where ? where->text() : std::string(), total));
  }
  return points;
}

}  // namespace mrta::sweep
