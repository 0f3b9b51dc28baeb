// Claims (docs/claims.md): the expression grammar and its messages, the
// verdicts on constructed results with known intervals, Holm's correction,
// the forecast of replications, and a property test that a claim and its
// negation never both hold. Every expected number is worked out in the
// comments (Student-t quantiles as printed in every table).
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <mrta/claims.hpp>
#include <mrta/error.hpp>
#include <mrta/results.hpp>

namespace {

using mrta::ClaimData;
using mrta::ClaimResult;
using mrta::ClaimRuns;
using mrta::Verdict;

// A claims file over one result scenario "s" (nothing is read: the data
// are given to judge_claims), one claim per expression.
mrta::ClaimsFile claims_over(const std::vector<std::string>& expressions,
                             const std::string& margin = "") {
  std::string text = "[scenarios.s]\nresults = \"unused\"\n";
  for (std::size_t i = 0; i < expressions.size(); ++i) {
    text += "[[claim]]\nid = \"c" + std::to_string(i) + "\"\nexpr = '" + expressions[i] + "'\n";
    if (!margin.empty()) {
      text += "margin = " + margin + "\n";
    }
  }
  return mrta::parse_claims_file(text, "test.toml", ".");
}

std::size_t metric(const char* name) {
  return *mrta::metric_index(name);
}

// Scenario data: per allocator, the values of one metric per replication
// (every other metric 0).
ClaimRuns runs_of(const std::vector<std::string>& allocators,
                  const std::vector<std::vector<double>>& values,
                  const char* name = "completed_window") {
  ClaimRuns runs;
  runs.allocators = allocators;
  const std::size_t replications = values.front().size();
  runs.values.resize(replications);
  for (std::size_t r = 0; r < replications; ++r) {
    for (std::size_t a = 0; a < allocators.size(); ++a) {
      std::vector<double> row(mrta::summary_metrics().size(), 0.0);
      row[metric(name)] = values[a][r];
      runs.values[r].push_back(row);
    }
  }
  return runs;
}

ClaimData data_of(ClaimRuns runs) {
  ClaimData data;
  data["s"] = std::move(runs);
  return data;
}

// b is 0 in every replication, a holds the differences.
ClaimData differences(const std::vector<double>& d) {
  return data_of(runs_of({"a", "b"}, {d, std::vector<double>(d.size(), 0.0)}));
}

ClaimResult judge_one(const std::string& expression, const ClaimData& data,
                      const std::string& margin = "") {
  return mrta::judge_claims(claims_over({expression}, margin), data).front();
}

std::string parse_error(const std::string& text) {
  try {
    mrta::parse_claims_file(text, "f.toml", ".");
  } catch (const mrta::Error& error) {
    CHECK(error.code() == mrta::ErrorCode::BadInput);
    return error.what();
  }
  return "(accepted)";
}

std::string expression_error(const std::string& expression) {
  return parse_error("[scenarios.s]\nresults = \"x\"\n[[claim]]\nid = \"c\"\nexpr = '" +
                     expression + "'\n");
}

}  // namespace

TEST_CASE("claims grammar: every production parses") {
  const std::vector<std::string> valid = {
      "completed_window[a] > completed_window[b]",
      "completed_window[a] >= 2 * completed_window[b] - 3 / 4 + -1",
      "completed_window[a] < completed_window[b]@other and failed_1[a] <= 0.5e1",
      "not (completed_window[a] == completed_window[b]) || failed_1[a] != 1",
      "!(failed_1[a] > 0) && (failed_1[b] + 1) * 2 > 0",
      "argmax(completed_window) == a",
      "argmin[a, b](failed_1 / (completed_window + 1)) != b",
      "max[a, b](completed_window) > min(completed_window) + 1",
      "all[a, b](completed_window@other > completed_window) or any[a](failed_1 == 0)",
      "((completed_window[a] > 1))",
      "(completed_window[a] + 1) > 2",
  };
  for (const std::string& expression : valid) {
    CAPTURE(expression);
    CHECK(expression_error(expression) == "(accepted)");
  }
}

TEST_CASE("claims grammar: errors name the line and column of the offending character") {
  // The expression starts at column 9 of line 5: expr = '...
  CHECK(expression_error("completed_window[a] > completed_window") ==
        "f.toml:5:31: claim.expr: metric 'completed_window' needs an allocator here: "
        "completed_window[ALLOCATOR] (an allocator may be left out only inside argmax, argmin, "
        "max, min, all or any)");
  CHECK(expression_error("completd_window[a] > 1") ==
        "f.toml:5:9: claim.expr: unknown metric 'completd_window' (did you mean "
        "'completed_window'?)");
  CHECK(expression_error("(completed_window[a] > 1") ==
        "f.toml:5:33: claim.expr: expected ')' to close the '(' of the claim, found the end of "
        "the expression");
  CHECK(expression_error("argmax(completed_window) > a") ==
        "f.toml:5:34: claim.expr: argmax(...) is an allocator: compare it with == or != and an "
        "allocator name, e.g. argmax(completed_window) == auction");
  CHECK(expression_error("completed_window[a] + 1") ==
        "f.toml:5:32: claim.expr: expected a comparison (<, <=, >, >=, ==, !=), found the end of "
        "the expression");
  CHECK(expression_error("completed_window[a] > 1 and") ==
        "f.toml:5:36: claim.expr: expected a value, found the end of the expression");
  CHECK(expression_error("completed_window[a] > 1 1") ==
        "f.toml:5:33: claim.expr: unexpected '1' after the claim");
  CHECK(expression_error("all(completed_window > 1)") ==
        "f.toml:5:12: claim.expr: expected '[' and the allocators after 'all', e.g. "
        "all[auction, pauction](...)");
  CHECK(expression_error("completed_window[a] > and") ==
        "f.toml:5:31: claim.expr: 'and' is a keyword: expected a value here");
  CHECK(expression_error("   ") == "f.toml:5:9: claim.expr: the expression is empty");
  // A multi-line string: the error is on the expression's third line.
  CHECK(parse_error("[scenarios.s]\nresults = \"x\"\n[[claim]]\nid = \"c\"\nexpr = '''\n"
                    "completed_window[a] > 1\n  and failed_1[a] < 2\n  and failed_1 > 0'''\n") ==
        "f.toml:8:7: claim.expr: metric 'failed_1' needs an allocator here: failed_1[ALLOCATOR] "
        "(an allocator may be left out only inside argmax, argmin, max, min, all or any)");
  // CRLF line ends: the same line and column (toml++ reads CRLF as one '\n').
  CHECK(parse_error("[scenarios.s]\r\nresults = \"x\"\r\n[[claim]]\r\nid = \"c\"\r\n"
                    "expr = '''\r\ncompleted_window[a] > 1\r\n  and failed_1[a] < 2\r\n"
                    "  and failed_1 > 0'''\r\n") ==
        "f.toml:8:7: claim.expr: metric 'failed_1' needs an allocator here: failed_1[ALLOCATOR] "
        "(an allocator may be left out only inside argmax, argmin, max, min, all or any)");
  // An escape in a basic string is counted as written.
  CHECK(parse_error("[scenarios.s]\nresults = \"x\"\n[[claim]]\nid = \"c\"\n"
                    "expr = \"completed_window[\\u0061] > completd\"\n") ==
        "f.toml:5:36: claim.expr: unknown metric 'completd' (did you mean 'completed'?)");
}

TEST_CASE("claims file: bad files are refused with file:line:col and the key") {
  const std::string scenario = "[scenarios.s]\nresults = \"x\"\n";
  const std::string claim = "[[claim]]\nid = \"c\"\nexpr = 'failed_1[a] > 0'\n";
  CHECK(parse_error(scenario + claim + "bogus = 1\n") == "f.toml:6:9: claim.bogus: unknown key");
  CHECK(parse_error(scenario + claim + claim) ==
        "f.toml:7:6: claim.id: 'c' is the id of an earlier claim");
  CHECK(parse_error("[scenarios.s]\nresults = \"x\"\nfile = \"y\"\n" + claim)
            .starts_with("f.toml:1:1: scenarios.s: give either file = "));
  CHECK(parse_error(scenario + claim + "margin = \"1x%\"\n") ==
        "f.toml:6:10: claim.margin: '1x%': expected a percentage >= 0 such as \"1%\"");
  CHECK(parse_error(scenario + claim + "margin = -1\n") ==
        "f.toml:6:10: claim.margin: -1: a margin is >= 0");
  CHECK(parse_error(scenario + claim + "scenario = \"t\"\n") ==
        "f.toml:6:12: claim.scenario: unknown scenario 't' (the file's scenarios: s)");
  CHECK(parse_error(scenario + "[[claim]]\nid = \"c\"\n")
            .starts_with("f.toml:3:1: claim.expr: claim 'c' has no expr"));
  CHECK(parse_error(scenario).starts_with("f.toml: claim: the file has no claim"));
  CHECK(parse_error("[study]\nconfidence = 1.5\n" + scenario + claim) ==
        "f.toml:2:14: study.confidence: 1.5: expected a number in (0.5, 1), e.g. 0.95");
  CHECK(parse_error(scenario + "[scenarios.t]\nresults = \"y\"\n" + claim)
            .starts_with("f.toml:5:1: claim.scenario: claim 'c': the file has several scenarios"));
}

TEST_CASE("claims: unknown allocators and scenarios are refused before anything runs") {
  const mrta::ClaimsFile file =
      claims_over({"completed_window[a] > completed_window[zeta]@s and failed_1[a]@t > 0"});
  const std::map<std::string, std::vector<std::string>, std::less<>> allocators = {
      {"s", {"a", "b"}}};
  CHECK_THROWS_WITH(mrta::check_claims(file, allocators),
                    "test.toml:5:48: claim.expr: allocator 'zeta' is not one of scenario 's' (its "
                    "allocators: a, b)");
  const mrta::ClaimsFile ranked = claims_over({"argmax[a](completed_window) == a"});
  CHECK_THROWS_WITH(mrta::check_claims(ranked, allocators),
                    "test.toml:5:9: claim.expr: argmax and argmin need at least two allocators to "
                    "rank");
  const mrta::ClaimsFile outside = claims_over({"argmax[a, b](completed_window) == c"});
  CHECK_THROWS_WITH(mrta::check_claims(outside, allocators),
                    "test.toml:5:43: claim.expr: allocator 'c' is not among those ranked (a, b)");
  const mrta::ClaimsFile scenario = claims_over({"failed_1[a]@t > 0"});
  CHECK_THROWS_WITH(mrta::check_claims(scenario, allocators),
                    "test.toml:5:21: claim.expr: unknown scenario 't' (the file's scenarios: s)");
}

TEST_CASE("claims verdict: holds, fails and undecided with the paired interval") {
  // d = 1..5: mean 3, sd sqrt(2.5) = 1.5811388, n 5, t(0.975, 4) = 2.7764451:
  // half width 2.7764451 * 1.5811388 / sqrt(5) = 1.9632432.
  const ClaimResult holds =
      judge_one("completed_window[a] > completed_window[b]", differences({1, 2, 3, 4, 5}));
  CHECK(holds.verdict == Verdict::holds);
  CHECK(holds.n == 5);
  CHECK(holds.comparison == "completed_window[a] > completed_window[b]");
  CHECK(holds.relation == ">");
  CHECK(holds.estimate == doctest::Approx(3));
  CHECK(holds.ci_low == doctest::Approx(3 - 1.9632432).epsilon(1e-7));
  CHECK(holds.ci_high == doctest::Approx(3 + 1.9632432).epsilon(1e-7));
  CHECK(holds.threshold == 0);
  CHECK(holds.level == doctest::Approx(0.95));
  CHECK_FALSE(holds.replications_needed);
  // t = 3 / (1.5811388 / sqrt 5) = 4.2426407; two-sided p (df 4) = 0.013236.
  CHECK(holds.p_value == doctest::Approx(0.013236).epsilon(1e-4));

  const ClaimResult fails =
      judge_one("completed_window[a] > completed_window[b]", differences({-1, -2, -3, -4, -5}));
  CHECK(fails.verdict == Verdict::fails);
  CHECK(fails.ci_high == doctest::Approx(-3 + 1.9632432).epsilon(1e-7));

  // Mirrored: a < b claims e = -(d) > 0, reported in the units of d.
  const ClaimResult mirrored =
      judge_one("completed_window[a] < completed_window[b]", differences({-1, -2, -3, -4, -5}));
  CHECK(mirrored.verdict == Verdict::holds);
  CHECK(mirrored.relation == "<");
  CHECK(mirrored.estimate == doctest::Approx(-3));
  CHECK(mirrored.ci_high == doctest::Approx(-3 + 1.9632432).epsilon(1e-7));

  // d = -2, -1, 0, 1, 2.5: the interval straddles 0.
  const ClaimResult undecided =
      judge_one("completed_window[a] > completed_window[b]", differences({-2, -1, 0, 1, 2.5}));
  CHECK(undecided.verdict == Verdict::undecided);
  CHECK(undecided.ci_low < 0);
  CHECK(undecided.ci_high > 0);
  REQUIRE(undecided.replications_needed);
}

TEST_CASE("claims verdict: with every difference equal the mean is known exactly") {
  const ClaimData zeros = differences({0, 0, 0, 0});
  CHECK(judge_one("completed_window[a] > completed_window[b]", zeros).verdict == Verdict::fails);
  CHECK(judge_one("completed_window[a] >= completed_window[b]", zeros).verdict == Verdict::holds);
  CHECK(judge_one("completed_window[a] < completed_window[b]", zeros).verdict == Verdict::fails);
  CHECK(judge_one("completed_window[a] <= completed_window[b]", zeros).verdict == Verdict::holds);
  // Equality with margin 0 holds only when the interval is exactly 0.
  const ClaimResult equal = judge_one("completed_window[a] == 0", zeros);
  CHECK(equal.verdict == Verdict::holds);
  CHECK(equal.ci_low == 0);
  CHECK(equal.ci_high == 0);
  CHECK(judge_one("completed_window[a] != 0", zeros).verdict == Verdict::fails);
  CHECK(judge_one("completed_window[a] == 1", zeros).verdict == Verdict::fails);
  const ClaimResult one = judge_one("completed_window[a] > 0", differences({1, 1, 1}));
  CHECK(one.verdict == Verdict::holds);
  CHECK(one.p_value == 0);
}

TEST_CASE("claims verdict: margins") {
  // a = 1.2 b in every replication but one: a exceeds b by at least 10%.
  ClaimData data = data_of(runs_of({"a", "b"}, {{120, 240, 360, 500}, {100, 200, 300, 400}}));
  // e = d - 0.1 b = 10, 20, 30, 60: mean 30, sd 21.602469, n 4, t(0.975, 3) = 3.1824463:
  // half = 3.1824463 * 21.602469 / 2 = 34.374. Threshold: mean 0.1 b = 25.
  const ClaimResult relative =
      judge_one("completed_window[a] > completed_window[b]", data, "\"10%\"");
  CHECK(relative.verdict == Verdict::undecided);
  CHECK(relative.threshold == doctest::Approx(25));
  CHECK(relative.estimate == doctest::Approx(55));  // mean d = 20, 40, 60, 100
  CHECK(relative.ci_low == doctest::Approx(55 - 34.374).epsilon(1e-4));
  // An absolute margin of 5: e = d - 5 = 15, 35, 55, 95: mean 50, sd 34.156, half 54.35:
  // undecided too; with margin 0 (d: mean 55, sd 34.156) still undecided at n = 4; with
  // d = 20, 40, 60 over 3 replications the margin decides.
  const ClaimResult absolute =
      judge_one("completed_window[a] > completed_window[b]", differences({20, 21, 22, 23}), "19");
  // e = 1, 2, 3, 4: mean 2.5, sd 1.2909944, half 3.1824463 * 1.2909944 / 2 = 2.0542:
  // [0.4458, 4.5542] lies above 0: holds; threshold 19.
  CHECK(absolute.verdict == Verdict::holds);
  CHECK(absolute.threshold == doctest::Approx(19));
  CHECK(absolute.ci_low == doctest::Approx(21.5 - 2.0542).epsilon(1e-4));
  // Equivalence within 25: d = 20..23 lies in [-25, 25].
  CHECK(judge_one("completed_window[a] == completed_window[b]", differences({20, 21, 22, 23}), "25")
            .verdict == Verdict::holds);
  CHECK(judge_one("completed_window[a] == completed_window[b]", differences({20, 21, 22, 23}), "10")
            .verdict == Verdict::fails);
}

TEST_CASE("claims verdict: argmax expands into pairwise comparisons, the weakest decides") {
  // a beats b by exactly 10, c by 1 on average (d = 1, -1, 3, 0, 2).
  const ClaimData data = data_of(
      runs_of({"a", "b", "c"}, {{20, 21, 22, 23, 24}, {10, 11, 12, 13, 14}, {19, 22, 19, 23, 22}}));
  const ClaimResult best = judge_one("argmax(completed_window) == a", data);
  CHECK(best.verdict == Verdict::undecided);
  CHECK(best.comparison == "completed_window[a] > completed_window[c]");
  CHECK(best.estimate == doctest::Approx(1));  // d = 1, -1, 3, 0, 2
  const ClaimResult over_two = judge_one("argmax[a, b](completed_window) == a", data);
  CHECK(over_two.verdict == Verdict::holds);
  CHECK(over_two.comparison == "completed_window[a] > completed_window[b]");
  // b is the worst, clearly: argmin holds; "argmin == a" fails.
  CHECK(judge_one("argmin(completed_window) == b", data).verdict == Verdict::holds);
  const ClaimResult wrong = judge_one("argmin(completed_window) == a", data);
  CHECK(wrong.verdict == Verdict::fails);
  CHECK(wrong.comparison == "completed_window[a] < completed_window[b]");
  // max over allocators as a value.
  CHECK(judge_one("max(completed_window) > completed_window[b]", data).verdict == Verdict::holds);
  CHECK(judge_one("min[a, c](completed_window) > completed_window[b]", data).verdict ==
        Verdict::holds);
  // all / any
  CHECK(judge_one("all[a, c](completed_window > completed_window[b])", data).verdict ==
        Verdict::holds);
  CHECK(judge_one("any[b, c](completed_window > completed_window[a])", data).verdict ==
        Verdict::undecided);
  CHECK(judge_one("any[a, b](completed_window < completed_window[c])", data).verdict ==
        Verdict::holds);  // b < c clearly
}

TEST_CASE("claims verdict: scenarios compared replication by replication") {
  ClaimData data;
  data["s"] = runs_of({"a"}, {{10, 20, 30, 40}});
  data["t"] = runs_of({"a"}, {{11, 22, 31, 42}});
  // Paired: d = 1, 2, 1, 2 (mean 1.5, sd 0.57735, half 3.1824 * 0.57735 / 2 = 0.9187): holds,
  // although unpaired the two sets overlap completely.
  const ClaimResult paired = judge_one("completed_window[a]@t > completed_window[a]", data);
  CHECK(paired.verdict == Verdict::holds);
  CHECK(paired.comparison == "completed_window[a]@t > completed_window[a]");
  CHECK(paired.ci_low == doctest::Approx(1.5 - 0.91870).epsilon(1e-4));
  // A claim reads the replications of its own scenarios only: another
  // scenario of the file with fewer does not cut them.
  data["u"] = runs_of({"a"}, {{1, 2}});
  CHECK(judge_one("completed_window[a] > 5", data).n == 4);
  CHECK(judge_one("completed_window[a]@u < completed_window[a]", data).n == 2);
}

TEST_CASE("claims verdict: invalid claims, missing runs") {
  const ClaimData data = data_of(runs_of({"a", "b"}, {{1, 2, 3}, {1, 0, 2}}));
  const ClaimResult division = judge_one("completed_window[a] / completed_window[b] > 0", data);
  CHECK(division.verdict == Verdict::invalid);
  CHECK(division.note == "division by zero: completed_window[b] is 0 in replication 1");
  ClaimData missing = data_of(runs_of({"a", "b"}, {{5, 6, 7, 8}, {1, 2, 3, 4}}));
  missing["s"].values[1][1].reset();  // b's run of replication 1 failed
  const ClaimResult fewer = judge_one("completed_window[a] > completed_window[b]", missing);
  CHECK(fewer.n == 3);
  CHECK(fewer.verdict == Verdict::holds);  // d = 4, 4, 4 exactly
  // a's own claims do not need b's run.
  CHECK(judge_one("completed_window[a] > 0", missing).n == 4);
  missing["s"].values[2][1].reset();
  missing["s"].values[3][1].reset();
  const ClaimResult one = judge_one("completed_window[a] > completed_window[b]", missing);
  CHECK(one.verdict == Verdict::invalid);
  CHECK(one.n == 1);
  CHECK(one.note.starts_with("1 replication where every run the claim reads finished"));
}

TEST_CASE("claims Holm: the step-down decides what Bonferroni would not") {
  // Three claims. c0: d = 10 +- 1 (p ~ 1e-7). c1: d = 0.9333 +- 1 over 10 replications
  // (alternating): sd = sqrt(10 / 9) = 1.0540926, t = 0.9333333 / (1.0540926 / sqrt 10)
  // = 2.8000, two-sided p (df 9) = 0.0207: above 0.05 / 3 = 0.0167 (Bonferroni would leave it
  // undecided), below 0.05 / 2 = 0.025 (Holm's second step decides it). c2: d = 0.1 +- 1 (p ~
  // 0.77).
  std::vector<double> strong;
  std::vector<double> middle;
  std::vector<double> weak;
  for (int r = 0; r < 10; ++r) {
    const double sign = r % 2 == 0 ? 1 : -1;
    strong.push_back(10 + sign);
    middle.push_back(0.9333333333333333 + sign);
    weak.push_back(0.1 + sign);
  }
  ClaimData data = data_of(runs_of({"a", "b", "c"}, {strong, middle, weak}));
  const mrta::ClaimsFile file = claims_over(
      {"completed_window[c] > 0", "completed_window[b] > 0", "completed_window[a] > 0"});
  const std::vector<ClaimResult> results = mrta::judge_claims(file, data);
  REQUIRE(results.size() == 3);
  CHECK(results[2].verdict == Verdict::holds);
  CHECK(results[2].level == doctest::Approx(1 - 0.05 / 3));
  CHECK(results[1].p_value == doctest::Approx(0.0207).epsilon(0.01));
  CHECK(results[1].p_value > 0.05 / 3);
  CHECK(results[1].verdict == Verdict::holds);
  CHECK(results[1].level == doctest::Approx(1 - 0.05 / 2));
  CHECK(results[0].verdict == Verdict::undecided);
  CHECK(results[0].level == doctest::Approx(0.95));  // the procedure stopped at its step, k = 3
  // Ties go in file order: two equal claims are decided at the first and second steps.
  const std::vector<ClaimResult> tied =
      mrta::judge_claims(claims_over({"completed_window[a] > 0", "completed_window[a] > 0"}), data);
  CHECK(tied[0].level == doctest::Approx(1 - 0.05 / 2));
  CHECK(tied[1].level == doctest::Approx(0.95));
  // An invalid claim counts in the family: the other one is tested at 0.05 / 2.
  ClaimData with_zero = data;
  (*with_zero["s"].values[0][1])[metric("completed_window")] = 0;
  const std::vector<ClaimResult> with_invalid = mrta::judge_claims(
      claims_over({"completed_window[a] > 0", "completed_window[a] / completed_window[b] > 0"}),
      with_zero);
  CHECK(with_invalid[1].verdict == Verdict::invalid);
  CHECK(with_invalid[0].level == doctest::Approx(1 - 0.05 / 2));
}

TEST_CASE("claims: the replications that would likely decide an undecided claim") {
  // d = 0.5 +- 2 alternating over 6 replications: mean 0.5, sd = 2 sqrt(6 / 5) = 2.1908902.
  // Decided at n when t(0.975, n - 1) * 2.1908902 / sqrt(n) <= 0.5.
  std::vector<double> d;
  for (int r = 0; r < 6; ++r) {
    d.push_back(0.5 + (r % 2 == 0 ? 2 : -2));
  }
  const ClaimResult undecided =
      judge_one("completed_window[a] > completed_window[b]", differences(d));
  REQUIRE(undecided.verdict == Verdict::undecided);
  REQUIRE(undecided.replications_needed);
  // n = 76: t(0.975, 75) = 1.9921022, 1.9921022 * 2.1908902 / sqrt(76) = 0.50065 > 0.5;
  // n = 77: t(0.975, 76) = 1.9916726, 1.9916726 * 2.1908902 / sqrt(77) = 0.49726 <= 0.5.
  CHECK(*undecided.replications_needed == 77);
  // A mean on its threshold is never decided.
  const ClaimResult never =
      judge_one("completed_window[a] > completed_window[b]", differences({-1, 1, -1, 1}));
  REQUIRE(never.replications_needed);
  CHECK(*never.replications_needed == ClaimResult::kNever);
}

TEST_CASE("claims property: a claim and its negation never both hold") {
  std::mt19937_64 random(20261222);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> shift(-1.5, 1.5);
  std::uniform_int_distribution<int> size(2, 12);
  const std::vector<std::string> claims = {
      "completed_window[a] > completed_window[b]",
      "completed_window[a] >= completed_window[b] + 0.5",
      "completed_window[a] == completed_window[b]",
      "argmax(completed_window) == c",
      "completed_window[a] > completed_window[b] and completed_window[c] < 1",
      "any[a, b](completed_window > completed_window[c]) or completed_window[a] <= 0",
      "completed_window[a] / (completed_window[b] + 100) > 0.01",
  };
  const std::vector<std::string> margins = {"", "0.3", "\"5%\""};
  for (int trial = 0; trial < 300; ++trial) {
    const int n = size(random);
    std::vector<std::vector<double>> values(3);
    const double means[3] = {shift(random), shift(random), shift(random)};
    const bool exact = trial % 10 == 0;  // some with sd = 0
    for (int r = 0; r < n; ++r) {
      for (int a = 0; a < 3; ++a) {
        values[a].push_back(exact ? std::round(means[a]) : means[a] + noise(random) * 0.8);
      }
    }
    const ClaimData data = data_of(runs_of({"a", "b", "c"}, values));
    const std::string& claim = claims[static_cast<std::size_t>(trial) % claims.size()];
    const std::string& margin = margins[static_cast<std::size_t>(trial / 7) % margins.size()];
    CAPTURE(claim);
    CAPTURE(margin);
    CAPTURE(n);
    // Apart, each the file's only claim, and together in one family.
    const Verdict alone = judge_one(claim, data, margin).verdict;
    const Verdict negated = judge_one("not (" + claim + ")", data, margin).verdict;
    CHECK_FALSE((alone == Verdict::holds && negated == Verdict::holds));
    CHECK((alone == Verdict::holds) == (negated == Verdict::fails));
    CHECK((alone == Verdict::fails) == (negated == Verdict::holds));
    const std::vector<ClaimResult> both =
        mrta::judge_claims(claims_over({claim, "not (" + claim + ")"}, margin), data);
    CHECK_FALSE((both[0].verdict == Verdict::holds && both[1].verdict == Verdict::holds));
  }
}

TEST_CASE(
    "claims: inputs past what the statistics can hold are refused or invalid, never a crash") {
  // Found by fuzz.claims (tests/fuzz/corpus/claims/crash-*).
  const ClaimData data = differences({1, 2, 3, 4});
  // inf - inf: not a number, so the claim is invalid (a note, no interval).
  const ClaimResult nan =
      judge_one("1e308 * 10 - 1e308 * 10 > 0 and completed_window[a] > 0", data);
  CHECK(nan.verdict == Verdict::invalid);
  CHECK(nan.note == "(1e+308 * 10) - (1e+308 * 10) > 0 is not a finite number in replication 0");
  const ClaimResult huge = judge_one("completed_window[a] * 1e307 > -1e308", data);
  CHECK(huge.verdict == Verdict::invalid);
  // 150 nested parentheses: refused at the 101st, before the stack runs out.
  CHECK(
      expression_error(std::string(150, '(') + "completed_window[a] > 0" + std::string(150, ')')) ==
      "f.toml:5:109: claim.expr: the expression nests deeper than 100 levels");
  // Nested quantifiers multiply: 5^6 comparisons are refused.
  std::string nested = "completed_window > 0";
  for (int i = 0; i < 6; ++i) {
    nested = "all[a, b, c, d, e](" + nested + ")";
  }
  const std::map<std::string, std::vector<std::string>, std::less<>> five = {
      {"s", {"a", "b", "c", "d", "e"}}};
  CHECK_THROWS_WITH(mrta::check_claims(claims_over({nested}), five),
                    "test.toml:5:9: claim.expr: the claim expands into more than 10000 comparisons "
                    "(nested all, any, argmax or argmin multiply them); split it into claims");
  // 25 nested two-part "and"s: a part would be tested at alpha / 2^25.
  std::string deep = "completed_window[a] > 0";
  for (int i = 0; i < 25; ++i) {
    deep = "(" + deep + " and completed_window[a] > 0)";
  }
  CHECK_THROWS_WITH(mrta::check_claims(claims_over({deep}), five),
                    doctest::Contains("so deep that a part would be tested at alpha / 3.36e+07"));
}
