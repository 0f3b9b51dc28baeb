// The syntax tree of a claim's expression (docs/claims.md, "Expressions"),
// and its parser: a recursive-descent parser over a small lexer, every node
// keeping the line and column of its first character for messages.
#ifndef MRTA_CLAIM_EXPRESSION_HPP
#define MRTA_CLAIM_EXPRESSION_HPP

#include <mrta/claims.hpp>

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace mrta::claims {

// Where a character of an expression is in its file.
struct Position {
  int line = 0;
  int column = 0;
};

// A per-replication quantity.
struct ValueNode {
  enum class Kind { number, metric, negate, add, subtract, multiply, divide, max, min };
  Kind kind = Kind::number;
  Position at;
  double number = 0;
  // metric: its index in summary_metrics(); the allocator ("" = the one
  // ranged over) and the scenario id ("" = the claim's).
  std::size_t metric = 0;
  std::string allocator;
  Position allocator_at;
  std::string scenario;
  Position scenario_at;
  // max, min: the allocators ranged over ("" list = every allocator of the
  // claim's scenario), with their positions.
  std::vector<std::string> over;
  std::vector<Position> over_at;
  std::vector<ValueNode> operands;
};

enum class Relation { less, less_equal, greater, greater_equal, equal, not_equal };
std::string_view relation_text(Relation relation);

// A claim: true or false per reading.
struct ClaimNode {
  enum class Kind { compare, rank, all, any, conjunction, disjunction, negation };
  Kind kind = Kind::compare;
  Position at;
  // compare: left relation right.
  Relation relation = Relation::greater;
  std::vector<ValueNode> values;  // compare: {left, right}; rank: {ranked value}
  // rank: argmax (true) or argmin; `allocator` the one claimed best
  // (relation equal) or not (not_equal); `over` the allocators ranked.
  bool argmax = true;
  std::string allocator;
  Position allocator_at;
  std::vector<std::string> over;  // rank, all, any
  std::vector<Position> over_at;
  std::vector<ClaimNode> children;  // all, any: {body}; and, or: the parts; not: {operand}
};

}  // namespace mrta::claims

namespace mrta {

class ClaimExpression {
 public:
  std::string text;
  std::string file;  // for messages
  claims::ClaimNode root;
};

}  // namespace mrta

namespace mrta::claims {

// Parses `text`; positions[i] is where character i is (one more entry for
// the end). Throws ScenarioError "file:line:col: key: what".
std::shared_ptr<const ClaimExpression> parse(std::string_view text, const std::string& file,
                                             const std::string& key,
                                             const std::vector<Position>& positions);

// "file:line:col: key: what", as every claims message starts.
[[noreturn]] void fail_at(const std::string& file, Position at, std::string_view key,
                          std::string_view what);

// The summary metric names, for "did you mean".
std::string suggest_metric(std::string_view name);

}  // namespace mrta::claims

#endif  // MRTA_CLAIM_EXPRESSION_HPP
