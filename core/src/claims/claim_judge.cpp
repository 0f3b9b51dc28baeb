// Judging claims (docs/claims.md, "Verdicts"): every claim is expanded, with
// the allocators of its scenarios, into a tree of one-sided comparisons of
// per-replication differences joined by "and" and "or" (negations pushed to
// the comparisons); each comparison gets its two p-values from the paired
// Student-t statistic, the tree combines them (intersection-union for
// "and", Bonferroni for the other side), and Holm's step-down over the
// file's claims decides which verdicts are supported.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <mrta/claims.hpp>
#include <mrta/results.hpp>

#include "claim_expression.hpp"
#include "errors.hpp"
#include "stats.hpp"

namespace mrta {

std::string_view verdict_name(Verdict verdict) {
  switch (verdict) {
    case Verdict::holds: return "holds";
    case Verdict::fails: return "fails";
    case Verdict::undecided: return "undecided";
    case Verdict::invalid: return "invalid";
  }
  return "invalid";
}

namespace claims {
namespace {

using AllocatorLists = std::map<std::string, std::vector<std::string>, std::less<>>;

// A metric of one allocator in one scenario, or a number, or an operation:
// a ValueNode with its allocators resolved.
struct Resolved {
  ValueNode::Kind kind = ValueNode::Kind::number;
  double number = 0;
  std::string scenario;
  std::size_t allocator = 0;
  std::size_t metric = 0;
  std::vector<Resolved> operands;
  std::string text;
};

// One comparison: e_r = sign * (left_r - right_r) + tolerance * margin_r, claimed
// e > 0 (strict) or e >= 0, where margin_r is the margin (absolute, or the
// share of |right_r|). sign -1 mirrors < and <=; tolerance +1 is a bound of
// an equality (L >= R - m), -1 a claimed excess (L > R + m).
struct Comparison {
  Resolved left;
  Resolved right;
  int sign = 1;
  int tolerance = -1;
  bool strict = true;
  std::string text;
};

struct Tree {
  enum class Kind { comparison, conjunction, disjunction };
  Kind kind = Kind::comparison;
  std::size_t comparison = 0;
  std::vector<Tree> children;
};

struct Expansion {
  std::vector<Comparison> comparisons;
  Tree root;
};

class Expander {
 public:
  Expander(const Claim& claim, const AllocatorLists& allocators)
      : claim_(claim), allocators_(allocators), file_(claim.parsed->file) {}

  // A claim expands into at most this many comparisons (nested ranging
  // constructs multiply), and a comparison's Bonferroni factor (docs/
  // claims.md, "The interval reported") stays below kMaxFactor, so that its
  // level is a number below 1.
  static constexpr std::size_t kMaxComparisons = 10'000;
  static constexpr double kMaxFactor = 1e6;

  Expansion run() {
    Expansion out;
    out_ = &out;
    out.root = expand(claim_.parsed->root, "", false);
    if (max_factor(out.root) > kMaxFactor) {
      fail(claim_.parsed->root.at,
           fmt::format("the claim nests \"and\" and \"or\" so deep that a part would be tested "
                       "at alpha / {:.3g} (Bonferroni within the claim); split it into claims",
                       max_factor(out.root)));
    }
    return out;
  }

  // The largest product of the parts' counts along a path from the root.
  static double max_factor(const Tree& tree) {
    double below = 1;
    for (const Tree& child : tree.children) {
      below = std::max(below, max_factor(child));
    }
    return tree.children.empty() ? 1.0 : static_cast<double>(tree.children.size()) * below;
  }

 private:
  [[noreturn]] void fail(Position at, std::string_view what) const {
    fail_at(file_, at, "claim.expr", what);
  }

  const std::vector<std::string>& allocators_of(const std::string& scenario, Position at) const {
    const auto found = allocators_.find(scenario);
    if (found == allocators_.end()) {
      std::vector<std::string> ids;
      for (const auto& [id, list] : allocators_) {
        ids.push_back(id);
      }
      fail(at, fmt::format("unknown scenario '{}' (the file's scenarios: {})", scenario,
                           fmt::join(ids, ", ")));
    }
    return found->second;
  }

  std::size_t allocator_index(const std::string& scenario, const std::string& name,
                              Position at) const {
    const std::vector<std::string>& list = allocators_of(scenario, at);
    const auto found = std::find(list.begin(), list.end(), name);
    if (found == list.end()) {
      fail(at, fmt::format("allocator '{}' is not one of scenario '{}' (its allocators: {})", name,
                           scenario, fmt::join(list, ", ")));
    }
    return static_cast<std::size_t>(found - list.begin());
  }

  // The allocators a construct ranges over: its list, checked, or every
  // allocator of the claim's scenario.
  std::vector<std::string> range_of(const std::vector<std::string>& over,
                                    const std::vector<Position>& over_at, Position at) const {
    if (over.empty()) {
      return allocators_of(claim_.scenario, at);
    }
    for (std::size_t i = 0; i < over.size(); ++i) {
      allocator_index(claim_.scenario, over[i], over_at[i]);
    }
    return over;
  }

  Resolved resolve(const ValueNode& node, const std::string& bound) const {
    // Nested max and min multiply too (each operand is resolved once per
    // allocator ranged over).
    if (++resolved_ > 20 * kMaxComparisons) {
      fail(claim_.parsed->root.at,
           fmt::format("the claim expands into more than {} values (nested max or min multiply "
                       "them); split it into claims",
                       20 * kMaxComparisons));
    }
    Resolved out;
    out.kind = node.kind;
    const auto binary_text = [&](std::string_view symbol) {
      const auto wrap = [](const Resolved& r) {
        const bool simple = r.kind == ValueNode::Kind::number ||
                            r.kind == ValueNode::Kind::metric || r.kind == ValueNode::Kind::max ||
                            r.kind == ValueNode::Kind::min;
        return simple ? r.text : fmt::format("({})", r.text);
      };
      return fmt::format("{} {} {}", wrap(out.operands[0]), symbol, wrap(out.operands[1]));
    };
    switch (node.kind) {
      case ValueNode::Kind::number:
        out.number = node.number;
        out.text = fmt::format("{}", node.number);
        return out;
      case ValueNode::Kind::metric: {
        out.scenario = node.scenario.empty() ? claim_.scenario : node.scenario;
        out.metric = node.metric;
        const std::string& name = node.allocator.empty() ? bound : node.allocator;
        const Position at = node.allocator.empty() ? node.at : node.allocator_at;
        if (!node.scenario.empty()) {
          allocators_of(node.scenario, node.scenario_at);
        }
        out.allocator = allocator_index(out.scenario, name, at);
        out.text =
            fmt::format("{}[{}]{}", summary_metrics()[node.metric].name, name,
                        out.scenario == claim_.scenario ? std::string() : "@" + out.scenario);
        return out;
      }
      case ValueNode::Kind::negate:
        out.operands.push_back(resolve(node.operands[0], bound));
        out.text = fmt::format("-{}", out.operands[0].text);
        return out;
      case ValueNode::Kind::add:
      case ValueNode::Kind::subtract:
      case ValueNode::Kind::multiply:
      case ValueNode::Kind::divide: {
        out.operands.push_back(resolve(node.operands[0], bound));
        out.operands.push_back(resolve(node.operands[1], bound));
        static constexpr std::array<std::string_view, 4> kSymbols = {"+", "-", "*", "/"};
        out.text = binary_text(kSymbols[static_cast<std::size_t>(node.kind) -
                                        static_cast<std::size_t>(ValueNode::Kind::add)]);
        return out;
      }
      case ValueNode::Kind::max:
      case ValueNode::Kind::min: {
        std::vector<std::string> texts;
        for (const std::string& name : range_of(node.over, node.over_at, node.at)) {
          out.operands.push_back(resolve(node.operands[0], name));
          texts.push_back(out.operands.back().text);
        }
        out.text = fmt::format("{}({})", node.kind == ValueNode::Kind::max ? "max" : "min",
                               fmt::join(texts, ", "));
        return out;
      }
    }
    return out;
  }

  Tree leaf(Resolved left, Resolved right, int sign, int tolerance, bool strict) {
    if (out_->comparisons.size() >= kMaxComparisons) {
      fail(claim_.parsed->root.at,
           fmt::format("the claim expands into more than {} comparisons (nested all, any, "
                       "argmax or argmin multiply them); split it into claims",
                       kMaxComparisons));
    }
    Comparison comparison;
    comparison.sign = sign;
    comparison.tolerance = tolerance;
    comparison.strict = strict;
    const std::string_view relation = sign > 0 ? (strict ? ">" : ">=") : (strict ? "<" : "<=");
    comparison.text = fmt::format("{} {} {}", left.text, relation, right.text);
    comparison.left = std::move(left);
    comparison.right = std::move(right);
    Tree tree;
    tree.comparison = out_->comparisons.size();
    out_->comparisons.push_back(std::move(comparison));
    return tree;
  }

  // A one-sided comparison, or its negation: not (e > 0) is (-e >= 0).
  Tree one_sided(const Resolved& left, const Resolved& right, int sign, int tolerance, bool strict,
                 bool negated) {
    return negated ? leaf(left, right, -sign, -tolerance, !strict)
                   : leaf(left, right, sign, tolerance, strict);
  }

  static Tree join(Tree::Kind kind, std::vector<Tree> children) {
    if (children.size() == 1) {
      return std::move(children.front());
    }
    Tree tree;
    tree.kind = kind;
    tree.children = std::move(children);
    return tree;
  }
  static Tree::Kind conjunction_if(bool yes) {
    return yes ? Tree::Kind::conjunction : Tree::Kind::disjunction;
  }

  Tree expand(const ClaimNode& node, const std::string& bound, bool negated) {
    switch (node.kind) {
      case ClaimNode::Kind::compare: {
        const Resolved left = resolve(node.values[0], bound);
        const Resolved right = resolve(node.values[1], bound);
        switch (node.relation) {
          case Relation::greater: return one_sided(left, right, 1, -1, true, negated);
          case Relation::greater_equal: return one_sided(left, right, 1, -1, false, negated);
          case Relation::less: return one_sided(left, right, -1, -1, true, negated);
          case Relation::less_equal: return one_sided(left, right, -1, -1, false, negated);
          case Relation::equal:
          case Relation::not_equal: {
            // Equivalence within the margin: L >= R - m and L <= R + m.
            const bool negate_all = negated != (node.relation == Relation::not_equal);
            std::vector<Tree> parts;
            parts.push_back(one_sided(left, right, 1, 1, false, negate_all));
            parts.push_back(one_sided(left, right, -1, 1, false, negate_all));
            return join(conjunction_if(!negate_all), std::move(parts));
          }
        }
        break;
      }
      case ClaimNode::Kind::rank: {
        const std::vector<std::string> over = range_of(node.over, node.over_at, node.at);
        if (std::find(over.begin(), over.end(), node.allocator) == over.end()) {
          fail(node.allocator_at, fmt::format("allocator '{}' is not among those ranked ({})",
                                              node.allocator, fmt::join(over, ", ")));
        }
        if (over.size() < 2) {
          fail(node.at, "argmax and argmin need at least two allocators to rank");
        }
        const bool negate_all = negated != (node.relation == Relation::not_equal);
        const Resolved best = resolve(node.values[0], node.allocator);
        std::vector<Tree> parts;
        for (const std::string& other : over) {
          if (other != node.allocator) {
            parts.push_back(one_sided(best, resolve(node.values[0], other), node.argmax ? 1 : -1,
                                      -1, true, negate_all));
          }
        }
        return join(conjunction_if(!negate_all), std::move(parts));
      }
      case ClaimNode::Kind::all:
      case ClaimNode::Kind::any: {
        const std::vector<std::string> over = range_of(node.over, node.over_at, node.at);
        std::vector<Tree> parts;
        parts.reserve(over.size());
        for (const std::string& name : over) {
          parts.push_back(expand(node.children[0], name, negated));
        }
        const bool conjunction = (node.kind == ClaimNode::Kind::all) != negated;
        return join(conjunction_if(conjunction), std::move(parts));
      }
      case ClaimNode::Kind::conjunction:
      case ClaimNode::Kind::disjunction: {
        std::vector<Tree> parts;
        for (const ClaimNode& child : node.children) {
          parts.push_back(expand(child, bound, negated));
        }
        const bool conjunction = (node.kind == ClaimNode::Kind::conjunction) != negated;
        return join(conjunction_if(conjunction), std::move(parts));
      }
      case ClaimNode::Kind::negation: return expand(node.children[0], bound, !negated);
    }
    return {};
  }

  const Claim& claim_;
  const AllocatorLists& allocators_;
  const std::string& file_;
  Expansion* out_ = nullptr;
  mutable std::size_t resolved_ = 0;
};

// ---- Statistics of one comparison ----

struct Sample {
  std::size_t n = 0;
  double mean_e = 0;
  double sd_e = 0;
  double mean_d = 0;
  double mean_margin = 0;
};

struct Sides {
  double plus = 1;   // evidence for: the smallest alpha at which it holds
  double minus = 1;  // evidence against
};

// 2 P(T > t) for Student's t with df degrees of freedom, at most 1.
double upper_tail_twice(double t, double df) {
  if (std::isinf(t)) {
    return t > 0 ? 0.0 : 1.0;
  }
  const double both = stats::incomplete_beta(df / 2.0, 0.5, df / (df + t * t));  // 2 P(T > |t|)
  return t >= 0 ? both : 1.0;  // below 0 the tail is > 1/2: twice it is capped at 1
}

Sides sides(const Sample& s, bool strict, double n) {
  if (s.sd_e == 0) {
    // Every replication gave the same e: the mean is known exactly.
    const bool holds = strict ? s.mean_e > 0 : s.mean_e >= 0;
    return holds ? Sides{0, 1} : Sides{1, 0};
  }
  const double t = s.mean_e / (s.sd_e / std::sqrt(n));
  return {upper_tail_twice(t, n - 1), upper_tail_twice(-t, n - 1)};
}

Sides combine(const Tree& tree, const std::vector<Sample>& samples,
              const std::vector<Comparison>& comparisons, double n) {
  if (tree.kind == Tree::Kind::comparison) {
    return sides(samples[tree.comparison], comparisons[tree.comparison].strict, n);
  }
  const double k = static_cast<double>(tree.children.size());
  double max_plus = 0;
  double min_plus = 1;
  double max_minus = 0;
  double min_minus = 1;
  for (const Tree& child : tree.children) {
    const Sides s = combine(child, samples, comparisons, n);
    max_plus = std::max(max_plus, s.plus);
    min_plus = std::min(min_plus, s.plus);
    max_minus = std::max(max_minus, s.minus);
    min_minus = std::min(min_minus, s.minus);
  }
  if (tree.kind == Tree::Kind::conjunction) {
    return {max_plus, std::min(1.0, k * min_minus)};
  }
  return {std::min(1.0, k * min_plus), max_minus};
}

// The comparison that decides the claim on `side` (true: holding), and the
// Bonferroni factor its p-value carries on the way up (an "and" failing by
// one of k parts, an "or" holding by one of k), so that its interval is
// drawn at the level it was tested at.
struct Decider {
  std::size_t comparison = 0;
  double factor = 1;
};

Decider deciding(const Tree& tree, const std::vector<Sample>& samples,
                 const std::vector<Comparison>& comparisons, double n, bool holding) {
  if (tree.kind == Tree::Kind::comparison) {
    return {tree.comparison, 1};
  }
  const bool conjunction = tree.kind == Tree::Kind::conjunction;
  // Holding an "and" needs every part: its weakest (largest p+) decides;
  // failing it needs one part: the clearest (smallest p-). Dually for "or".
  // The first part wins ties (a joined tree has two parts or more).
  const auto value_of = [&](const Tree& child) {
    const Sides s = combine(child, samples, comparisons, n);
    return holding ? s.plus : s.minus;
  };
  const bool largest = conjunction == holding;
  const Tree* best = &tree.children.front();
  double best_value = value_of(*best);
  for (std::size_t i = 1; i < tree.children.size(); ++i) {
    const double value = value_of(tree.children[i]);
    if (largest ? value > best_value : value < best_value) {
      best = &tree.children[i];
      best_value = value;
    }
  }
  Decider below = deciding(*best, samples, comparisons, n, holding);
  if (conjunction != holding) {
    below.factor *= static_cast<double>(tree.children.size());
  }
  return below;
}

struct Evaluated {
  std::vector<Sample> samples;
  std::size_t n = 0;
  std::string invalid;  // why, or ""
};

class Evaluator {
 public:
  Evaluator(const ClaimData& data, std::size_t replication)
      : data_(data), replication_(replication) {}

  // The value in this replication; nullopt when a run or metric is missing.
  std::optional<double> value(const Resolved& r, std::string& division_by_zero) const {
    switch (r.kind) {
      case ValueNode::Kind::number: return r.number;
      case ValueNode::Kind::metric: {
        const ClaimRuns& runs = data_.find(r.scenario)->second;
        if (replication_ >= runs.values.size() || r.allocator >= runs.values[replication_].size()) {
          return std::nullopt;
        }
        const auto& run = runs.values[replication_][r.allocator];
        if (!run || r.metric >= run->size() || std::isnan((*run)[r.metric])) {
          return std::nullopt;
        }
        return (*run)[r.metric];
      }
      case ValueNode::Kind::negate: {
        const auto v = value(r.operands[0], division_by_zero);
        return v ? std::optional<double>(-*v) : std::nullopt;
      }
      case ValueNode::Kind::add:
      case ValueNode::Kind::subtract:
      case ValueNode::Kind::multiply:
      case ValueNode::Kind::divide: {
        const auto a = value(r.operands[0], division_by_zero);
        const auto b = value(r.operands[1], division_by_zero);
        if (!a || !b) {
          return std::nullopt;
        }
        switch (r.kind) {
          case ValueNode::Kind::add: return *a + *b;
          case ValueNode::Kind::subtract: return *a - *b;
          case ValueNode::Kind::multiply: return *a * *b;
          default:
            if (*b == 0) {
              if (division_by_zero.empty()) {
                division_by_zero = r.operands[1].text;
              }
              return 0.0;
            }
            return *a / *b;
        }
      }
      case ValueNode::Kind::max:
      case ValueNode::Kind::min: {
        std::optional<double> out;
        for (const Resolved& operand : r.operands) {
          const auto v = value(operand, division_by_zero);
          if (!v) {
            return std::nullopt;
          }
          out = !out ? *v
                     : (r.kind == ValueNode::Kind::max ? std::max(*out, *v) : std::min(*out, *v));
        }
        return out;
      }
    }
    return std::nullopt;
  }

 private:
  const ClaimData& data_;
  std::size_t replication_;
};

// A metric of the claim that has no value in any run of its scenario that
// finished (a decision time of untimed runs, an extension metric of a
// scenario without the extension, a column a runs.csv lacks): a message
// naming it, or "" when every metric has some value.
void metrics_of(const Resolved& r, std::vector<const Resolved*>& out) {
  if (r.kind == ValueNode::Kind::metric) {
    out.push_back(&r);
  }
  for (const Resolved& operand : r.operands) {
    metrics_of(operand, out);
  }
}

std::string absent_metric(const Expansion& expansion, const ClaimData& data) {
  std::vector<const Resolved*> metrics;
  for (const Comparison& c : expansion.comparisons) {
    metrics_of(c.left, metrics);
    metrics_of(c.right, metrics);
  }
  for (const Resolved* m : metrics) {
    const ClaimRuns& runs = data.find(m->scenario)->second;
    bool finished = false;
    bool valued = false;
    for (const auto& replication : runs.values) {
      if (m->allocator < replication.size() && replication[m->allocator]) {
        finished = true;
        valued = valued || (m->metric < replication[m->allocator]->size() &&
                            !std::isnan((*replication[m->allocator])[m->metric]));
      }
    }
    if (finished && !valued) {
      return fmt::format(
          "{} has no value in any run of scenario {} (a decision time, which untimed runs do "
          "not measure, or a metric of an extension the scenario does not turn on)",
          m->text, m->scenario);
    }
  }
  return "";
}

// The scenarios a value reads.
void scenarios_of(const Resolved& r, std::set<std::string>& out) {
  if (r.kind == ValueNode::Kind::metric) {
    out.insert(r.scenario);
  }
  for (const Resolved& operand : r.operands) {
    scenarios_of(operand, out);
  }
}

Evaluated evaluate(const Expansion& expansion, const ClaimMargin& margin, const ClaimData& data) {
  Evaluated out;
  // The replications of the scenarios the claim reads (another scenario of
  // the file may have fewer or more).
  std::set<std::string> read;
  for (const Comparison& c : expansion.comparisons) {
    scenarios_of(c.left, read);
    scenarios_of(c.right, read);
  }
  std::size_t replications = read.empty() ? 0 : std::numeric_limits<std::size_t>::max();
  for (const std::string& id : read) {
    const auto found = data.find(id);
    replications = std::min(replications, found == data.end() ? 0 : found->second.values.size());
  }
  const std::size_t k = expansion.comparisons.size();
  std::vector<std::vector<double>> d(k);
  std::vector<std::vector<double>> m(k);
  for (std::size_t r = 0; r < replications; ++r) {
    const Evaluator evaluator(data, r);
    std::string division_by_zero;
    std::vector<double> left(k);
    std::vector<double> right(k);
    bool complete = true;
    for (std::size_t i = 0; i < k && complete; ++i) {
      const auto a = evaluator.value(expansion.comparisons[i].left, division_by_zero);
      const auto b = evaluator.value(expansion.comparisons[i].right, division_by_zero);
      complete = a && b;
      if (complete) {
        left[i] = *a;
        right[i] = *b;
      }
    }
    if (!complete) {
      continue;  // a run the claim reads did not finish in this replication
    }
    for (std::size_t i = 0; i < k; ++i) {
      if (!std::isfinite(left[i]) || !std::isfinite(right[i]) ||
          !std::isfinite(left[i] - right[i])) {
        out.invalid = fmt::format("{} is not a finite number in replication {}",
                                  expansion.comparisons[i].text, r);
        return out;
      }
    }
    if (!division_by_zero.empty()) {
      out.invalid = fmt::format("division by zero: {} is 0 in replication {}", division_by_zero, r);
      return out;
    }
    for (std::size_t i = 0; i < k; ++i) {
      d[i].push_back(left[i] - right[i]);
      m[i].push_back(margin.relative ? margin.value * std::abs(right[i]) : margin.value);
    }
    ++out.n;
  }
  if (out.n < 2) {
    if (const std::string absent = absent_metric(expansion, data); !absent.empty()) {
      out.invalid = absent;
      return out;
    }
    out.invalid = fmt::format(
        "{} replication{} where every run the claim reads finished: a paired interval needs 2 "
        "or more",
        out.n, out.n == 1 ? "" : "s");
    return out;
  }
  out.samples.resize(k);
  for (std::size_t i = 0; i < k; ++i) {
    const Comparison& c = expansion.comparisons[i];
    std::vector<double> e(out.n);
    for (std::size_t r = 0; r < out.n; ++r) {
      e[r] = c.sign * d[i][r] + c.tolerance * m[i][r];
    }
    const Estimate of_e = estimate(e);
    if (!std::isfinite(of_e.mean) || !std::isfinite(of_e.sd)) {
      out.invalid = fmt::format(
          "{}: the differences (margin included) are too large to average in floating point",
          c.text);
      return out;
    }
    Sample& s = out.samples[i];
    s.n = out.n;
    s.mean_e = of_e.mean;
    s.sd_e = of_e.sd;
    // Exactly equal values give sd 0 up to rounding of the sum of squares.
    if (s.sd_e <= 1e-12 * std::max(1.0, std::abs(s.mean_e))) {
      const bool constant = std::all_of(e.begin(), e.end(), [&](double v) { return v == e[0]; });
      if (constant) {
        s.sd_e = 0;
        s.mean_e = e[0];
      }
    }
    s.mean_d = std::accumulate(d[i].begin(), d[i].end(), 0.0) / static_cast<double>(out.n);
    s.mean_margin = std::accumulate(m[i].begin(), m[i].end(), 0.0) / static_cast<double>(out.n);
  }
  return out;
}

bool decided_at(const Expansion& expansion, const std::vector<Sample>& samples, double n,
                double alpha) {
  const Sides s = combine(expansion.root, samples, expansion.comparisons, n);
  return std::min(s.plus, s.minus) <= alpha;
}

std::uint64_t replications_needed(const Expansion& expansion, const std::vector<Sample>& samples,
                                  std::size_t n, double alpha) {
  // Grow n geometrically until the claim would be decided, then bisect: the
  // forecast keeps every comparison's mean and sd, only its standard error
  // shrinks as 1/sqrt(n) (docs/claims.md, "Replications to decide").
  std::uint64_t low = n;
  std::uint64_t high = std::max<std::uint64_t>(n + 1, 2);
  while (!decided_at(expansion, samples, static_cast<double>(high), alpha)) {
    if (high >= ClaimResult::kMaxReplications) {
      return ClaimResult::kNever;
    }
    low = high;
    high = std::min<std::uint64_t>(high * 2, ClaimResult::kMaxReplications);
  }
  while (high - low > 1) {
    const std::uint64_t mid = low + (high - low) / 2;
    if (decided_at(expansion, samples, static_cast<double>(mid), alpha)) {
      high = mid;
    } else {
      low = mid;
    }
  }
  return high;
}

struct Prepared {
  Expansion expansion;
  Evaluated evaluated;
  Sides sides;
};

}  // namespace

}  // namespace claims

void check_claims(
    const ClaimsFile& file,
    const std::map<std::string, std::vector<std::string>, std::less<>>& allocators_by_scenario) {
  for (const Claim& claim : file.claims) {
    claims::Expander(claim, allocators_by_scenario).run();
  }
}

std::vector<ClaimResult> judge_claims(const ClaimsFile& file, const ClaimData& data) {
  using namespace claims;
  AllocatorLists allocators;
  for (const auto& [id, runs] : data) {
    allocators[id] = runs.allocators;
  }
  const std::size_t m = file.claims.size();
  const double alpha = 1.0 - file.confidence;
  std::vector<Prepared> prepared(m);
  std::vector<ClaimResult> results(m);
  for (std::size_t i = 0; i < m; ++i) {
    const Claim& claim = file.claims[i];
    ClaimResult& result = results[i];
    result.id = claim.id;
    prepared[i].expansion = Expander(claim, allocators).run();
    prepared[i].evaluated = evaluate(prepared[i].expansion, claim.margin, data);
    result.n = prepared[i].evaluated.n;
    if (!prepared[i].evaluated.invalid.empty()) {
      result.verdict = Verdict::invalid;
      result.note = prepared[i].evaluated.invalid;
      continue;
    }
    prepared[i].sides = combine(prepared[i].expansion.root, prepared[i].evaluated.samples,
                                prepared[i].expansion.comparisons, static_cast<double>(result.n));
    result.p_value = std::min(prepared[i].sides.plus, prepared[i].sides.minus);
  }

  // Holm's step-down: in increasing p (ties in file order; invalid claims
  // last, never decided), the k-th is decided at alpha / (M - k + 1).
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), 0);
  const auto key = [&](std::size_t i) {
    return prepared[i].evaluated.invalid.empty() ? results[i].p_value
                                                 : std::numeric_limits<double>::infinity();
  };
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return key(a) < key(b); });
  bool stopped = false;
  double stop_alpha = alpha;
  for (std::size_t k = 0; k < m; ++k) {
    const std::size_t i = order[k];
    const double level_alpha = alpha / static_cast<double>(m - k);
    ClaimResult& result = results[i];
    const bool invalid = !prepared[i].evaluated.invalid.empty();
    if (!stopped && (invalid || result.p_value > level_alpha)) {
      stopped = true;
      stop_alpha = level_alpha;
    }
    const double claim_alpha = stopped ? stop_alpha : level_alpha;
    result.level = 1.0 - claim_alpha;
    if (invalid) {
      continue;
    }
    const Sides& s = prepared[i].sides;
    const bool holding = s.plus <= s.minus;
    result.verdict = stopped ? Verdict::undecided : (holding ? Verdict::holds : Verdict::fails);
    const Expansion& expansion = prepared[i].expansion;
    const std::vector<Sample>& samples = prepared[i].evaluated.samples;
    const double n = static_cast<double>(result.n);
    const Decider decider = deciding(expansion.root, samples, expansion.comparisons, n, holding);
    const Comparison& c = expansion.comparisons[decider.comparison];
    const Sample& sample = samples[decider.comparison];
    const double interval_alpha = claim_alpha / decider.factor;
    result.level = 1.0 - interval_alpha;
    result.comparison = c.text;
    result.relation = c.sign > 0 ? (c.strict ? ">" : ">=") : (c.strict ? "<" : "<=");
    result.estimate = sample.mean_d;
    // The interval of mean(d) from the spread of e, so that it lies past the
    // threshold exactly when the comparison is decided (docs/claims.md).
    const double half = sample.sd_e == 0
                            ? 0.0
                            : stats::student_t_quantile(1.0 - interval_alpha / 2.0, n - 1) *
                                  sample.sd_e / std::sqrt(n);
    result.ci_low = sample.mean_d - half;
    result.ci_high = sample.mean_d + half;
    // e = sign * d + tolerance * margin crosses 0 at d = -sign * tolerance * margin.
    result.threshold = -c.sign * c.tolerance * sample.mean_margin;
    if (result.threshold == 0) {
      result.threshold = 0;  // no "-0" in the files
    }
    if (result.verdict == Verdict::undecided) {
      result.replications_needed = replications_needed(expansion, samples, result.n, claim_alpha);
    }
  }
  return results;
}

}  // namespace mrta
