// The campaign of `mrtasim sweep`: the --vary axes, zipped keys and the
// --where filter, expanded into the list of points (docs/sweeps.md,
// "Grammar"). Pure functions of the command line; no file is read.
#ifndef MRTA_SWEEP_SPEC_HPP
#define MRTA_SWEEP_SPEC_HPP

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "scenario.hpp"

namespace mrta::sweep {

// Bad --vary, --zip or --where: the message quotes the argument and says
// what is wrong, and where (column) for an expression.
class SpecError : public ScenarioError {
 public:
  using ScenarioError::ScenarioError;
};

// One value of a varied key.
struct Value {
  std::string toml;              // the TOML text handed to the scenario as `--set key=<toml>`
  std::string display;           // how it is shown in tables: numbers as written, strings unquoted
  std::optional<double> number;  // when the value is a TOML integer or float
  std::optional<bool> boolean;   // when it is `true` or `false`
  // Otherwise it is a string (display holds its content).
};

// One --vary KEY=VALUES.
struct Axis {
  std::string key;  // a dotted scenario key, e.g. tasks.max_per_cycle or dqn.learning_rate
  std::vector<Value> values;
};

// Parses "KEY=VALUES" where VALUES is
//   a list     7,14,20   or  "area","all"  or  area,all  (TOML values or bare strings;
//              commas inside [...] , {...} or quotes do not split)
//   a range    START..STOP:STEP   (STOP included when reached; STEP > 0;
//              integers when START and STEP are integers; "START..STOP" means STEP 1)
//   a geometric range  START..STOP:*FACTOR  (FACTOR > 1, START > 0)
//   a log range        START..STOP:logN     (N >= 2 points, log-spaced, both ends included)
// Throws SpecError.
Axis parse_vary(std::string_view argument);

// A boolean expression over the varied keys of a point (--where):
//   || or  && and  ! not   == != < <= > >=   + - * / %   unary -   ( )
//   numbers, "strings" or 'strings', true, false, and key names.
class Condition {
 public:
  // Throws SpecError (with the column) on a syntax error, or when a name is
  // not one of `keys`.
  static Condition parse(std::string_view expression, const std::vector<std::string>& keys);

  // `values[i]` is the value of keys[i]. Throws SpecError on a type error
  // (e.g. a string compared with <, or a number added to a string) or a
  // division by zero.
  [[nodiscard]] bool evaluate(const std::vector<const Value*>& values) const;

  [[nodiscard]] const std::string& text() const { return text_; }

  struct Node;

 private:
  std::string text_;
  std::shared_ptr<const Node> root_;
};

// One point of the campaign: a value for every axis, in axis order.
struct Point {
  std::vector<std::pair<std::string, Value>> assignments;
};

// The cartesian product of the axes, first axis outermost (as nested loops
// in the order given). Each `zips` entry "a,b,..." names axes that vary
// together (same length, taken element by element) and take the place of
// the first of them. Points where `where` is false are left out.
// Throws SpecError: a key given twice, a zip naming an unknown key or a key
// of another zip, zipped axes of different lengths, no point left, or more
// than kMaxPoints points.
inline constexpr std::size_t kMaxPoints = 1'000'000;
std::vector<Point> expand(const std::vector<Axis>& axes, const std::vector<std::string>& zips,
                          const std::optional<Condition>& where);

}  // namespace mrta::sweep

#endif  // MRTA_SWEEP_SPEC_HPP
