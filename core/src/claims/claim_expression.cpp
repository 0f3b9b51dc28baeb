#include "claim_expression.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <optional>
#include <utility>

#include <mrta/results.hpp>

#include "errors.hpp"

namespace mrta::claims {

std::string_view relation_text(Relation relation) {
  switch (relation) {
    case Relation::less: return "<";
    case Relation::less_equal: return "<=";
    case Relation::greater: return ">";
    case Relation::greater_equal: return ">=";
    case Relation::equal: return "==";
    case Relation::not_equal: return "!=";
  }
  return "?";
}

void fail_at(const std::string& file, Position at, std::string_view key, std::string_view what) {
  const std::string where = at.line > 0 ? fmt::format("{}:{}:{}", file, at.line, at.column) : file;
  SourceLocation location{file, at.line, at.column, std::string(key)};
  throw ScenarioError(fmt::format("{}: {}: {}", where, key, what), std::move(location));
}

namespace {

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) {
    row[j] = j;
  }
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

}  // namespace

std::string suggest_metric(std::string_view name) {
  std::string best;
  std::size_t best_distance = std::string::npos;
  for (const MetricInfo& info : summary_metrics()) {
    const std::string_view candidate = info.name;
    // A prefix ("completed" for "completed_window") is the likeliest slip.
    const std::size_t distance = candidate.starts_with(name) ? 1 : edit_distance(name, candidate);
    if (distance < best_distance) {
      best_distance = distance;
      best = candidate;
    }
  }
  return best_distance <= std::max<std::size_t>(2, name.size() / 3) ? best : std::string();
}

namespace {

constexpr std::array<std::string_view, 9> kKeywords = {"and",    "or",     "not", "all", "any",
                                                       "argmax", "argmin", "max", "min"};

bool is_keyword(std::string_view word) {
  return std::find(kKeywords.begin(), kKeywords.end(), word) != kKeywords.end();
}

bool word_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_';
}

// An allocator's name, as the scenario's `allocators` list allows it.
bool allocator_char(char c) {
  return word_char(c) || c == '-' || c == '.';
}

// A recursive-descent parser with one token of look-ahead read from the
// text on demand; a parenthesis that may open a claim or a value is tried
// as a claim first, then as a value (whichever gets further reports).
class Parser {
 public:
  Parser(std::string_view text, const std::string& file, const std::string& key,
         const std::vector<Position>& positions)
      : text_(text), file_(file), key_(key), positions_(positions) {}

  ClaimNode parse_all() {
    ClaimNode root = parse_or();
    skip_space();
    if (pos_ < text_.size()) {
      fail(pos_, fmt::format("unexpected '{}' after the claim", token_text()));
    }
    return root;
  }

 private:
  struct Failure {
    std::size_t pos;
    std::string what;
  };

  [[noreturn]] void fail(std::size_t pos, std::string what) { throw Failure{pos, std::move(what)}; }

  // One level of the recursion: an expression nested deeper than a person
  // writes is refused before it exhausts the stack.
  static constexpr int kMaxDepth = 100;
  class Nested {
   public:
    Nested(Parser& parser, std::size_t pos) : parser_(parser) {
      if (parser.depth_ >= kMaxDepth) {
        parser.fail(pos, fmt::format("the expression nests deeper than {} levels", kMaxDepth));
      }
      ++parser.depth_;
    }
    ~Nested() { --parser_.depth_; }
    Nested(const Nested&) = delete;
    Nested& operator=(const Nested&) = delete;

   private:
    Parser& parser_;
  };

 public:
  [[noreturn]] void report(const Failure& failure) const {
    fail_at(file_, at(failure.pos), key_, failure.what);
  }
  ClaimNode parse_checked() {
    try {
      return parse_all();
    } catch (const Failure& failure) {
      report(failure);
    }
  }

 private:
  [[nodiscard]] Position at(std::size_t pos) const {
    return pos < positions_.size() ? positions_[pos] : positions_.back();
  }

  void skip_space() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_])) != 0) {
      ++pos_;
    }
  }

  [[nodiscard]] std::string token_text() const {
    if (pos_ >= text_.size()) {
      return "end of expression";
    }
    std::size_t end = pos_;
    while (end < text_.size() && word_char(text_[end])) {
      ++end;
    }
    return std::string(text_.substr(pos_, std::max<std::size_t>(end - pos_, 1)));
  }

  // The next word, without consuming it ("" when the next token is no word).
  std::string_view peek_word() {
    skip_space();
    std::size_t end = pos_;
    if (end < text_.size() && std::isalpha(static_cast<unsigned char>(text_[end])) == 0 &&
        text_[end] != '_') {
      return {};
    }
    while (end < text_.size() && word_char(text_[end])) {
      ++end;
    }
    return text_.substr(pos_, end - pos_);
  }

  bool accept_word(std::string_view word) {
    if (peek_word() == word) {
      pos_ += word.size();
      return true;
    }
    return false;
  }

  bool accept(std::string_view symbol) {
    skip_space();
    if (text_.substr(pos_).starts_with(symbol)) {
      pos_ += symbol.size();
      return true;
    }
    return false;
  }

  void expect(std::string_view symbol, std::string_view context) {
    if (!accept(symbol)) {
      fail(pos_, fmt::format("expected '{}' {}, found {}", symbol, context, quoted_token()));
    }
  }

  [[nodiscard]] std::string quoted_token() const {
    return pos_ >= text_.size() ? "the end of the expression" : fmt::format("'{}'", token_text());
  }

  std::optional<Relation> accept_relation() {
    skip_space();
    const std::string_view rest = text_.substr(pos_);
    static constexpr std::array<std::pair<std::string_view, Relation>, 6> kRelations = {{
        {"<=", Relation::less_equal},
        {">=", Relation::greater_equal},
        {"==", Relation::equal},
        {"!=", Relation::not_equal},
        {"<", Relation::less},
        {">", Relation::greater},
    }};
    for (const auto& [symbol, relation] : kRelations) {
      if (rest.starts_with(symbol)) {
        pos_ += symbol.size();
        return relation;
      }
    }
    return std::nullopt;
  }

  ClaimNode parse_or() {
    ClaimNode first = parse_and();
    if (!at_or()) {
      return first;
    }
    ClaimNode node;
    node.kind = ClaimNode::Kind::disjunction;
    node.at = first.at;
    node.children.push_back(std::move(first));
    while (accept_or()) {
      node.children.push_back(parse_and());
    }
    return node;
  }
  bool at_or() {
    const std::size_t saved = pos_;
    const bool found = accept_or();
    pos_ = saved;
    return found;
  }
  bool accept_or() { return accept_word("or") || accept("||"); }
  bool accept_and() { return accept_word("and") || accept("&&"); }

  ClaimNode parse_and() {
    ClaimNode first = parse_not();
    const std::size_t saved = pos_;
    if (!accept_and()) {
      return first;
    }
    pos_ = saved;
    ClaimNode node;
    node.kind = ClaimNode::Kind::conjunction;
    node.at = first.at;
    node.children.push_back(std::move(first));
    while (accept_and()) {
      node.children.push_back(parse_not());
    }
    return node;
  }

  ClaimNode parse_not() {
    skip_space();
    const std::size_t start = pos_;
    const Nested nested(*this, start);
    if (accept_word("not") || (!text_.substr(pos_).starts_with("!=") && accept("!"))) {
      ClaimNode node;
      node.kind = ClaimNode::Kind::negation;
      node.at = at(start);
      node.children.push_back(parse_not());
      return node;
    }
    if (text_.substr(pos_).starts_with("(")) {
      // A claim in parentheses, unless what follows the ')' makes it a value.
      std::optional<Failure> as_claim;
      try {
        ++pos_;
        ClaimNode inner = parse_or();
        expect(")", "to close the '(' of the claim");
        skip_space();
        const std::string_view rest = text_.substr(pos_);
        const bool continues_as_value =
            !rest.empty() && std::string_view("<>=!+-*/").find(rest[0]) != std::string_view::npos &&
            !rest.starts_with("||");
        if (!continues_as_value) {
          return inner;
        }
        pos_ = start;
      } catch (const Failure& failure) {
        as_claim = failure;
        pos_ = start;
      }
      try {
        return parse_comparison();
      } catch (const Failure& failure) {
        if (as_claim && as_claim->pos > failure.pos) {
          throw *as_claim;
        }
        throw;
      }
    }
    const std::string_view word = peek_word();
    if (word == "all" || word == "any") {
      return parse_quantified(word == "all");
    }
    return parse_comparison();
  }

  // "[" ALLOCATOR {"," ALLOCATOR} "]", the '[' already consumed.
  void parse_allocator_list(std::vector<std::string>& names, std::vector<Position>& where) {
    do {
      skip_space();
      const std::size_t start = pos_;
      while (pos_ < text_.size() && allocator_char(text_[pos_])) {
        ++pos_;
      }
      if (pos_ == start) {
        fail(start, fmt::format("expected an allocator name, found {}", quoted_token()));
      }
      names.emplace_back(text_.substr(start, pos_ - start));
      where.push_back(at(start));
      for (std::size_t i = 0; i + 1 < names.size(); ++i) {
        if (names[i] == names.back()) {
          fail(start, fmt::format("allocator '{}' is listed twice", names.back()));
        }
      }
    } while (accept(","));
    expect("]", "to close the list of allocators");
  }

  std::string parse_allocator_name(Position& where) {
    skip_space();
    const std::size_t start = pos_;
    while (pos_ < text_.size() && allocator_char(text_[pos_])) {
      ++pos_;
    }
    if (pos_ == start) {
      fail(start, fmt::format("expected an allocator name, found {}", quoted_token()));
    }
    where = at(start);
    return std::string(text_.substr(start, pos_ - start));
  }

  ClaimNode parse_quantified(bool all) {
    skip_space();
    ClaimNode node;
    node.kind = all ? ClaimNode::Kind::all : ClaimNode::Kind::any;
    node.at = at(pos_);
    pos_ += 3;
    if (!accept("[")) {
      fail(pos_, fmt::format("expected '[' and the allocators after '{}', e.g. {}[auction, "
                             "pauction](...)",
                             all ? "all" : "any", all ? "all" : "any"));
    }
    parse_allocator_list(node.over, node.over_at);
    expect("(", fmt::format("after {}[...]", all ? "all" : "any"));
    ++bound_;
    node.children.push_back(parse_or());
    --bound_;
    expect(")", "to close the quantified claim");
    return node;
  }

  ClaimNode parse_comparison() {
    skip_space();
    const std::size_t start = pos_;
    const std::string_view word = peek_word();
    if (word == "argmax" || word == "argmin") {
      ClaimNode node;
      node.kind = ClaimNode::Kind::rank;
      node.at = at(start);
      node.argmax = word == "argmax";
      pos_ += word.size();
      if (accept("[")) {
        parse_allocator_list(node.over, node.over_at);
      }
      expect("(", fmt::format("after {}", word));
      ++bound_;
      node.values.push_back(parse_value());
      --bound_;
      expect(")", fmt::format("to close {}(...)", word));
      skip_space();
      const std::size_t relation_at = pos_;
      const std::optional<Relation> relation = accept_relation();
      if (relation != Relation::equal && relation != Relation::not_equal) {
        fail(relation ? relation_at : pos_,
             fmt::format("{}(...) is an allocator: compare it with == or != and an allocator "
                         "name, e.g. {}(completed_window) == auction",
                         word, word));
      }
      node.relation = *relation;
      node.allocator = parse_allocator_name(node.allocator_at);
      return node;
    }
    ClaimNode node;
    node.kind = ClaimNode::Kind::compare;
    node.at = at(start);
    node.values.push_back(parse_value());
    skip_space();
    const std::size_t relation_at = pos_;
    const std::optional<Relation> relation = accept_relation();
    if (!relation) {
      fail(relation_at,
           fmt::format("expected a comparison (<, <=, >, >=, ==, !=), found {}", quoted_token()));
    }
    node.relation = *relation;
    node.values.push_back(parse_value());
    return node;
  }

  ValueNode binary(ValueNode::Kind kind, ValueNode left, ValueNode right) {
    ValueNode node;
    node.kind = kind;
    node.at = left.at;
    node.operands.push_back(std::move(left));
    node.operands.push_back(std::move(right));
    return node;
  }

  ValueNode parse_value() {
    ValueNode left = parse_product();
    for (;;) {
      skip_space();
      if (accept("+")) {
        left = binary(ValueNode::Kind::add, std::move(left), parse_product());
      } else if (accept("-")) {
        left = binary(ValueNode::Kind::subtract, std::move(left), parse_product());
      } else {
        return left;
      }
    }
  }

  ValueNode parse_product() {
    ValueNode left = parse_sign();
    for (;;) {
      if (accept("*")) {
        left = binary(ValueNode::Kind::multiply, std::move(left), parse_sign());
      } else if (accept("/")) {
        left = binary(ValueNode::Kind::divide, std::move(left), parse_sign());
      } else {
        return left;
      }
    }
  }

  ValueNode parse_sign() {
    skip_space();
    const std::size_t start = pos_;
    const Nested nested(*this, start);
    if (accept("-")) {
      ValueNode node;
      node.kind = ValueNode::Kind::negate;
      node.at = at(start);
      node.operands.push_back(parse_sign());
      return node;
    }
    return parse_primary();
  }

  ValueNode parse_primary() {
    skip_space();
    const std::size_t start = pos_;
    ValueNode node;
    node.at = at(start);
    if (pos_ >= text_.size()) {
      fail(pos_, "expected a value, found the end of the expression");
    }
    const char c = text_[pos_];
    if (std::isdigit(static_cast<unsigned char>(c)) != 0 || c == '.') {
      node.kind = ValueNode::Kind::number;
      std::size_t end = pos_;
      while (end < text_.size() && (std::isdigit(static_cast<unsigned char>(text_[end])) != 0 ||
                                    text_[end] == '.' || text_[end] == 'e' || text_[end] == 'E' ||
                                    ((text_[end] == '+' || text_[end] == '-') && end > pos_ &&
                                     (text_[end - 1] == 'e' || text_[end - 1] == 'E')))) {
        ++end;
      }
      const std::string_view literal = text_.substr(pos_, end - pos_);
      const auto [ptr, ec] =
          std::from_chars(literal.data(), literal.data() + literal.size(), node.number);
      if (ec != std::errc() || ptr != literal.data() + literal.size() ||
          !std::isfinite(node.number)) {
        fail(start, fmt::format("'{}' is not a number", literal));
      }
      pos_ = end;
      return node;
    }
    if (c == '(') {
      ++pos_;
      node = parse_value();
      expect(")", "to close the '('");
      return node;
    }
    const std::string_view word = peek_word();
    if (word.empty()) {
      fail(start, fmt::format("expected a value, found {}", quoted_token()));
    }
    if (word == "max" || word == "min") {
      node.kind = word == "max" ? ValueNode::Kind::max : ValueNode::Kind::min;
      pos_ += word.size();
      if (accept("[")) {
        parse_allocator_list(node.over, node.over_at);
      }
      expect("(", fmt::format("after {}", word));
      ++bound_;
      node.operands.push_back(parse_value());
      --bound_;
      expect(")", fmt::format("to close {}(...)", word));
      return node;
    }
    if (is_keyword(word)) {
      fail(start, fmt::format("'{}' is a keyword: expected a value here", word));
    }
    node.kind = ValueNode::Kind::metric;
    const std::optional<std::size_t> index = metric_index(word);
    if (!index) {
      const std::string suggestion = suggest_metric(word);
      fail(start, fmt::format("unknown metric '{}'{}", word,
                              suggestion.empty()
                                  ? std::string(" (the metrics are the columns of runs.csv, "
                                                "docs/scenarios.md \"Outputs\")")
                                  : fmt::format(" (did you mean '{}'?)", suggestion)));
    }
    node.metric = *index;
    pos_ += word.size();
    if (accept("[")) {
      node.allocator = parse_allocator_name(node.allocator_at);
      expect("]", "after the allocator");
    } else if (bound_ == 0) {
      fail(start, fmt::format("metric '{}' needs an allocator here: {}[ALLOCATOR] (an allocator "
                              "may be left out only inside argmax, argmin, max, min, all or any)",
                              word, word));
    }
    if (accept("@")) {
      skip_space();
      const std::size_t id_start = pos_;
      while (pos_ < text_.size() && word_char(text_[pos_])) {
        ++pos_;
      }
      if (pos_ == id_start) {
        fail(id_start, fmt::format("expected a scenario id after '@', found {}", quoted_token()));
      }
      node.scenario = std::string(text_.substr(id_start, pos_ - id_start));
      node.scenario_at = at(id_start);
    }
    return node;
  }

  std::string_view text_;
  const std::string& file_;
  const std::string& key_;
  const std::vector<Position>& positions_;
  std::size_t pos_ = 0;
  int bound_ = 0;  // how many ranging constructs enclose the position
  int depth_ = 0;  // how deep the recursion is (parentheses, operators, functions)
};

}  // namespace

std::shared_ptr<const ClaimExpression> parse(std::string_view text, const std::string& file,
                                             const std::string& key,
                                             const std::vector<Position>& positions) {
  auto expression = std::make_shared<ClaimExpression>();
  expression->text = std::string(text);
  expression->file = file;
  Parser parser(text, file, key, positions);
  bool blank = true;
  for (const char c : text) {
    blank = blank && std::isspace(static_cast<unsigned char>(c)) != 0;
  }
  if (blank) {
    fail_at(file, positions.front(), key, "the expression is empty");
  }
  expression->root = parser.parse_checked();
  return expression;
}

}  // namespace mrta::claims

namespace mrta {

std::shared_ptr<const ClaimExpression> parse_claim_expression(std::string_view text,
                                                              const SourceLocation& where) {
  std::vector<claims::Position> positions;
  positions.reserve(text.size() + 1);
  int line = where.line;
  int column = where.column;
  for (const char c : text) {
    positions.push_back({line, column});
    if (c == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  positions.push_back({line, column});
  return claims::parse(text, where.file.empty() ? std::string("expression") : where.file,
                       where.key.empty() ? std::string("expr") : where.key, positions);
}

}  // namespace mrta
