// The claims machinery (mrta/claims.hpp) tested from its specification,
// docs/claims.md, alone: the grammar and its error positions, the claims
// file and its refusals, the verdicts on constructed runs, Holm's
// correction, the replications to decide, and a property (a claim and its
// negation never both hold).
//
// Every expected number was worked out independently of the library, by hand
// or with a few lines of Python (the regularized incomplete beta by its
// continued fraction, the Student-t quantile by bisection on it; checked
// against the printed tables: t(0.975, 2) = 4.302653, t(0.975, 4) =
// 2.776445, t(0.975, 9) = 2.262157, t(0.975, 29) = 2.045230). Intervals are
// mean(d) -/+ t(1 - a/2, n - 1) * sd(e) / sqrt(n); the one-sided p-values of a
// comparison are p+ = 2 * P(T > t) and p- = 2 * P(T < t) with t = mean(e) /
// (sd(e) / sqrt(n)), each at most 1 (docs/claims.md, "Verdicts").
#include <doctest/doctest.h>

#include <mrta/claims.hpp>
#include <mrta/error.hpp>
#include <mrta/results.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <unistd.h>

using mrta::ClaimData;
using mrta::ClaimResult;
using mrta::ClaimRuns;
using mrta::ClaimsFile;
using mrta::Verdict;

namespace {

const std::filesystem::path kSource = MRTASIM_SOURCE_DIR;

// Relative closeness (with a tiny absolute floor for values that are 0).
bool near(double got, double want, double relative = 1e-6) {
  return std::fabs(got - want) <= relative * std::fabs(want) + 1e-12;
}
#define CHECK_NEAR(got, want) \
  CHECK_MESSAGE(near((got), (want)), "got " << (got) << ", expected " << (want))

// The message of the mrta::Error (BadInput) that `action` throws; fails the
// test when it throws none.
std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const mrta::Error& error) {
    CHECK(error.code() == mrta::ErrorCode::BadInput);
    return error.what();
  }
  FAIL_CHECK("no mrta::Error was thrown");  // not fatal: the other cases still run
  return {};
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// ---- Expressions alone ----

// Every expression below starts at line 7, column 12 of study.toml, so the
// character at offset i of the text is at column 12 + i.
const mrta::SourceLocation kWhere{"study.toml", 7, 12, "claim.expr"};

std::shared_ptr<const mrta::ClaimExpression> parse(const std::string& text) {
  return mrta::parse_claim_expression(text, kWhere);
}

// ---- Claims files from text ----

struct ClaimSpec {
  std::string expr;
  std::string margin;  // a TOML value ("\"10%\"", "2.5") or empty
  std::string scenario;
  std::string id;
};

// A claims file with scenario `base` (the baseline scenario file), and
// `wide` too when `two_scenarios`; claim i is "c<i>" unless named.
ClaimsFile claims_file(const std::vector<ClaimSpec>& specs, bool two_scenarios = false) {
  std::ostringstream text;
  text << "[scenarios.base]\nfile = \"scenarios/baseline.toml\"\n";
  if (two_scenarios) {
    text << "[scenarios.wide]\nfile = \"scenarios/baseline.toml\"\n"
         << "set = [\"transfer.range=\\\"all\\\"\"]\n";
  }
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const ClaimSpec& spec = specs[i];
    text << "[[claim]]\n"
         << "id = \"" << (spec.id.empty() ? "c" + std::to_string(i) : spec.id) << "\"\n"
         << "text = \"claim " << i << "\"\n";
    if (!spec.scenario.empty()) {
      text << "scenario = \"" << spec.scenario << "\"\n";
    } else if (two_scenarios) {
      text << "scenario = \"base\"\n";
    }
    text << "expr = \"" << spec.expr << "\"\n";
    if (!spec.margin.empty()) {
      text << "margin = " << spec.margin << "\n";
    }
  }
  return mrta::parse_claims_file(text.str(), "claims.toml", kSource);
}

ClaimsFile one_claim(const std::string& expr, const std::string& margin = "") {
  return claims_file({{expr, margin, "", ""}});
}

// The runs of one scenario: every metric 0 unless set.
struct Runs {
  ClaimRuns runs;
  Runs(std::vector<std::string> allocators, std::size_t replications) {
    runs.allocators = std::move(allocators);
    runs.values.assign(replications, std::vector<std::optional<std::vector<double>>>(
                                         runs.allocators.size(),
                                         std::vector<double>(mrta::summary_metrics().size(), 0.0)));
  }
  [[nodiscard]] std::size_t allocator(const std::string& name) const {
    const auto it = std::find(runs.allocators.begin(), runs.allocators.end(), name);
    REQUIRE(it != runs.allocators.end());
    return static_cast<std::size_t>(it - runs.allocators.begin());
  }
  // Allocator `name`'s `metric` in replication r is values[r].
  Runs& set(const std::string& name, const std::string& metric, const std::vector<double>& values) {
    const std::optional<std::size_t> index = mrta::metric_index(metric);
    REQUIRE(index.has_value());
    REQUIRE(values.size() == runs.values.size());
    for (std::size_t r = 0; r < values.size(); ++r) {
      auto& run = runs.values[r][allocator(name)];
      REQUIRE(run.has_value());
      (*run)[*index] = values[r];
    }
    return *this;
  }
  Runs& missing(const std::string& name, std::size_t replication) {
    runs.values.at(replication)[allocator(name)].reset();
    return *this;
  }
};

ClaimData data_of(const Runs& base) {
  ClaimData data;
  data.emplace("base", base.runs);
  return data;
}

ClaimResult judge_one(const ClaimsFile& file, const ClaimData& data) {
  const std::vector<ClaimResult> results = mrta::judge_claims(file, data);
  REQUIRE(results.size() == 1);
  return results[0];
}

Verdict verdict_of(const std::string& expr, const Runs& runs, const std::string& margin = "") {
  return judge_one(one_claim(expr, margin), data_of(runs)).verdict;
}

// d_r = alternating a + b, a - b over 10 replications: mean a, sd b *
// sqrt(10/9), so t = mean / (sd / sqrt(10)) = 3 a / b exactly.
std::vector<double> alternating(double a, double b, std::size_t n = 10) {
  std::vector<double> out;
  for (std::size_t i = 0; i < n; ++i) {
    out.push_back(i % 2 == 0 ? a + b : a - b);
  }
  return out;
}

std::vector<double> plus(const std::vector<double>& base, const std::vector<double>& offset) {
  std::vector<double> out;
  for (std::size_t i = 0; i < base.size(); ++i) {
    out.push_back(base[i] + offset[i]);
  }
  return out;
}

}  // namespace

// ============================================================== grammar

TEST_CASE("claims grammar: every production parses") {
  const std::vector<std::string> valid = {
      // comparison: every relation, value against value and against a number
      "completed_window[auction] > completed_window[local]",
      "completed_window[auction] >= completed_window[local]",
      "completed_window[auction] < completed_window[local]",
      "completed_window[auction] <= completed_window[local]",
      "completed_window[auction] == completed_window[local]",
      "completed_window[auction] != completed_window[local]",
      "failed_1[pauction] == 0",
      "cpu_payload[dqn] > 2.5",
      "3 < completed_window[auction]",
      // or, and, not in both spellings, and their precedence
      "completed_window[auction] > 1 or completed_window[local] > 1",
      "completed_window[auction] > 1 || completed_window[local] > 1",
      "completed_window[auction] > 1 and completed_window[local] > 1",
      "completed_window[auction] > 1 && completed_window[local] > 1",
      "not completed_window[auction] > 1",
      "! completed_window[auction] > 1",
      "!completed_window[auction] > 1",
      "not not completed_window[auction] > 1",
      "completed_window[auction] > 1 or completed_window[local] > 1 and failed_1[local] == 0",
      "completed_window[auction]>1&&completed_window[local]>1||failed_1[local]==0",
      // "(" claim ")" and "(" value ")" both start with "("
      "(completed_window[auction] > 1)",
      "((completed_window[auction] > 1))",
      "not (completed_window[auction] > 1 and completed_window[local] > 1)",
      "(completed_window[auction] - completed_window[local]) / 2 > 1",
      "((completed_window[auction] + 1) * 2 > 3)",
      "((completed_window[auction])) > 1",
      // quantified
      "all[local,auction](failed_1 == 0)",
      "any[local, auction, pauction](completed_window > completed_window[central])",
      "all[local](any[auction,pauction](completed_window > 1) and failed_1 == 0)",
      // argmax / argmin, with and without a list, == and !=
      "argmax(completed_window) == auction",
      "argmax[local,auction,pauction](completed_window) == auction",
      "argmin(failed_1) != local",
      "argmin[local, dqn](transfers_failed / (transfers_succeeded + transfers_failed)) == dqn",
      // value, product, sign, primary
      "completed_window[auction] + completed_window[local] - 3 > 0",
      "completed_window[auction] * 2 / 3 > completed_window[local]",
      "-completed_window[auction] < -2",
      "- -completed_window[auction] > 0",
      "transfers_succeeded[dqn] / (transfers_succeeded[dqn] + transfers_failed[dqn]) > 0.5",
      "max(completed_window) > 1",
      "min[local,auction](completed_window) > max[pauction](completed_window) - 1",
      "max(completed_window@wide) > min(completed_window)",
      // metric with a scenario
      "completed_window[auction]@wide > completed_window[auction]",
      "transfers_succeeded[auction]@wide - transfers_succeeded[auction] > 0",
  };
  for (const std::string& text : valid) {
    CAPTURE(text);
    std::shared_ptr<const mrta::ClaimExpression> expression;
    CHECK_NOTHROW(expression = parse(text));
    CHECK(expression != nullptr);
  }
}

TEST_CASE("claims grammar: a bad expression is refused at the line and column of its character") {
  struct Bad {
    std::string text;
    int column;        // 12 + the offset of the offending character (computed independently)
    std::string says;  // part of the message, or empty
  };
  const std::vector<Bad> bad = {
      // a keyword where a claim must start (the second "or")
      {"completed_window[auction] > completed_window[local] or or transfers_failed[local] < 1", 67,
       ""},
      // a keyword as an allocator or a metric name
      {"and[auction] > 1", 12, ""},
      // unbalanced parenthesis: the extra ")"
      {"completed_window[auction] > completed_window[local])", 63, ""},
      // a bare metric outside a quantifier
      {"completed_window > 3", 12, ""},
      {"completed_window[auction] > 1 and completed_window < 9", 46, ""},
      // unknown metrics
      {"completed_windw[auction] > 3", 12, "unknown metric 'completed_windw'"},
      {"transfers_succeeded[auction] > tranfers_failed[auction]", 43,
       "unknown metric 'tranfers_failed'"},
      // argmax without "== ALLOCATOR"
      {"argmax(completed_window) > 3", 37, ""},
      // '#' is not a comment
      {"completed_window[auction] > 1 # why", 42, ""},
      // all/any need their list
      {"all(completed_window > 1)", 15, ""},
      // no such relation
      {"completed_window[auction] => 3", 38, ""},
      // an empty allocator in a list
      {"max[local,](completed_window) > 1", 22, ""},
      // comparisons do not chain
      {"completed_window[auction] > 1 > 0", 42, ""},
  };
  for (const Bad& b : bad) {
    CAPTURE(b.text);
    const std::string message = error_of([&] { parse(b.text); });
    const std::string at = "study.toml:7:" + std::to_string(b.column) + ":";
    CHECK_MESSAGE(contains(message, at), message << " does not name " << at);
    if (!b.says.empty()) {
      CHECK_MESSAGE(contains(message, b.says), message);
    }
  }
  // A keyword, or a number, where an allocator must be: refused, by the
  // parser or (scenario allocator names are free, docs/scenarios.md) when
  // the allocators are checked; on line 6 of a claims file, from column 9:
  // `all` at offset 17 (column 26), `3` at offset 28 (column 37).
  for (const auto& [text, column] : std::vector<std::pair<std::string, int>>{
           {"completed_window[all] > 3", 26}, {"argmax(completed_window) == 3", 37}}) {
    CAPTURE(text);
    const std::string message = error_of([&] {
      const ClaimsFile file = mrta::parse_claims_file(
          "[scenarios.base]\nfile = \"scenarios/baseline.toml\"\n[[claim]]\nid = \"a\"\n"
          "text = \"t\"\nexpr = \"" +
              text + "\"\n",
          "claims.toml", kSource);
      mrta::check_claims(file, {{"base", {"local", "auction"}}});
    });
    const std::string at = "claims.toml:6:" + std::to_string(column) + ":";
    CHECK_MESSAGE(contains(message, at), message << " does not name " << at);
  }
  // At the end of the text: the column past the last character; for an
  // unclosed parenthesis also that of the "(" it leaves open, or of the ">"
  // where a parser that reads "(" as a value's finds no ")" (the spec does
  // not say which character is "offending" there).
  const auto ends = [](const std::string& text, std::set<int> columns) {
    CAPTURE(text);
    const std::string message = error_of([&] { parse(text); });
    bool named = false;
    for (int column : columns) {
      named = named || contains(message, "study.toml:7:" + std::to_string(column) + ":");
    }
    CHECK_MESSAGE(named, message);
  };
  ends("argmax[local,auction](completed_window)", {12 + 39});
  ends("not not completed_window[auction] >", {12 + 35});
  ends("(completed_window[auction] > 1", {12, 12 + 27, 12 + 30});
}

// ============================================================= the file

TEST_CASE("claims file: every key read") {
  const std::string text =
      "[study]\n"
      "name = \"spec\"\n"
      "replications = 12\n"
      "confidence = 0.9\n"
      "[scenarios.base]\n"
      "file = \"../scenarios/baseline.toml\"\n"
      "[scenarios.range_all]\n"
      "file = \"../scenarios/baseline.toml\"\n"
      "set = [\"transfer.range=\\\"all\\\"\", \"cycles=60\"]\n"
      "[[claim]]\n"
      "id = \"auction-most_1.a\"\n"
      "text = \"Auction completes the most tasks.\"\n"
      "scenario = \"base\"\n"
      "expr = \"argmax(completed_window) == auction\"\n"  // line 14
      "margin = \"1%\"\n"
      "[[claim]]\n"
      "id = \"wider\"\n"
      "text = \"More transfers with range all.\"\n"
      "scenario = \"range_all\"\n"
      "expr = \"transfers_succeeded[auction] > transfers_succeeded[auction]@base\"\n"
      "margin = 2.5\n"
      "[[claim]]\n"
      "id = \"plain\"\n"
      "text = \"no margin\"\n"
      "scenario = \"base\"\n"
      "expr = 'failed_1[pauction] == 0'\n";
  const ClaimsFile file = mrta::parse_claims_file(text, "study.toml", kSource / "tests");
  CHECK(file.name == "spec");
  REQUIRE(file.replications.has_value());
  CHECK(*file.replications == 12);
  CHECK(file.confidence == doctest::Approx(0.9));
  REQUIRE(file.scenarios.size() == 2);
  CHECK(file.scenarios[0].id == "base");
  CHECK(file.scenarios[1].id == "range_all");
  // relative to the claims file (here: `base`)
  CHECK(std::filesystem::equivalent(file.scenarios[0].file, kSource / "scenarios/baseline.toml"));
  CHECK(file.scenarios[0].results.empty());
  CHECK(file.scenarios[0].overrides.empty());
  CHECK(file.scenarios[1].overrides ==
        std::vector<std::string>{"transfer.range=\"all\"", "cycles=60"});
  REQUIRE(file.claims.size() == 3);
  const mrta::Claim& first = file.claims[0];
  CHECK(first.id == "auction-most_1.a");
  CHECK(first.text == "Auction completes the most tasks.");
  CHECK(first.scenario == "base");
  CHECK(first.expression == "argmax(completed_window) == auction");
  CHECK(first.margin.relative);
  CHECK(first.margin.value == doctest::Approx(0.01));
  CHECK(first.where.line == 14);
  CHECK(first.where.column == 9);  // after `expr = "`
  CHECK(first.parsed != nullptr);
  CHECK(file.claims[1].scenario == "range_all");
  CHECK_FALSE(file.claims[1].margin.relative);
  CHECK(file.claims[1].margin.value == doctest::Approx(2.5));
  CHECK(file.claims[2].margin.value == 0);
  CHECK_FALSE(file.claims[2].margin.relative);
  CHECK(file.claims[2].expression == "failed_1[pauction] == 0");
}

TEST_CASE("claims file: defaults, and the scenario of a one-scenario file") {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("mrtasim_claims_spec_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path path = dir / "my-study.toml";
  {
    std::ofstream out(path);
    out << "[scenarios.only]\nfile = \"" << (kSource / "scenarios/baseline.toml").string()
        << "\"\n[[claim]]\nid = \"a\"\ntext = \"t\"\n"
        << "expr = \"completed_window[auction] > completed_window[local]\"\n";
  }
  const ClaimsFile file = mrta::read_claims_file(path);
  std::filesystem::remove_all(dir);
  CHECK(file.name == "my-study");
  CHECK_FALSE(file.replications.has_value());
  CHECK(file.confidence == doctest::Approx(0.95));
  REQUIRE(file.claims.size() == 1);
  CHECK(file.claims[0].scenario == "only");
  CHECK(file.claims[0].margin.value == 0);
  CHECK(file.claims[0].where.line == 6);
  CHECK(file.claims[0].where.column == 9);
}

TEST_CASE("claims file: an expression error names the file's line and column") {
  // The expression on line 5: `expr = "` is 8 characters, so the
  // expression starts at column 9 and `completed_windw` (offset 28) is at 37.
  const std::string head =
      "[scenarios.base]\nfile = \"scenarios/baseline.toml\"\n[[claim]]\nid = \"a\"\n";
  std::string message = error_of([&] {
    mrta::parse_claims_file(
        head + "expr = \"completed_window[auction] > completed_windw[local]\"\n", "claims.toml",
        kSource);
  });
  CHECK_MESSAGE(contains(message, "claims.toml:5:37:"), message);
  CHECK_MESSAGE(contains(message, "unknown metric 'completed_windw'"), message);
  // A literal string: the same column.
  message = error_of([&] {
    mrta::parse_claims_file(head + "expr = 'completed_window[auction] > nope_metric[local]'\n",
                            "claims.toml", kSource);
  });
  CHECK_MESSAGE(contains(message, "claims.toml:5:37:"), message);
  // An escape counts as written: "\u005f" (an underscore) is six
  // characters of the line, so `nope_metric` is at column 42, not 37
  // (docs/claims.md, "Expressions").
  message = error_of([&] {
    mrta::parse_claims_file(
        head + "expr = \"completed\\u005fwindow[auction] > nope_metric[local]\"\n", "claims.toml",
        kSource);
  });
  CHECK_MESSAGE(contains(message, "claims.toml:5:42:"), message);
}

namespace {

// The message names `file`:line:col for one of the (line, column) pairs.
void check_at(const std::string& message, const std::string& file,
              const std::vector<std::pair<int, int>>& places) {
  bool named = false;
  for (const auto& [line, column] : places) {
    named = named || contains(message, file + ":" + std::to_string(line) + ":" +
                                           std::to_string(column) + ":");
  }
  CHECK_MESSAGE(named, message);
}

std::string refusal(const std::string& text) {
  return error_of([&] { mrta::parse_claims_file(text, "claims.toml", kSource); });
}

const std::string kScenario = "[scenarios.base]\nfile = \"scenarios/baseline.toml\"\n";
const std::string kClaim =
    "[[claim]]\nid = \"a\"\ntext = \"t\"\nexpr = \"completed_window[auction] > "
    "completed_window[local]\"\n";

}  // namespace

TEST_CASE("claims file: bad files are refused with file, line, column and key") {
  // (The project reports a key's error at its value: `key = ` then the
  // value's column; the key's own column is accepted too.)
  SUBCASE("an unknown key in a claim") {
    const std::string message = refusal(kScenario + kClaim + "colour = \"red\"\n");  // line 7
    check_at(message, "claims.toml", {{7, 10}, {7, 1}});
    CHECK_MESSAGE(contains(message, "colour"), message);
  }
  SUBCASE("an unknown key in [study]") {
    const std::string message = refusal("[study]\nnmae = \"x\"\n" + kScenario + kClaim);
    check_at(message, "claims.toml", {{2, 8}, {2, 1}});
    CHECK_MESSAGE(contains(message, "nmae"), message);
  }
  SUBCASE("an unknown key in a scenario") {
    const std::string message = refusal(kScenario + "sets = [\"cycles=60\"]\n" + kClaim);
    check_at(message, "claims.toml", {{3, 8}, {3, 1}});
    CHECK_MESSAGE(contains(message, "sets"), message);
  }
  SUBCASE("a duplicate id") {
    const std::string message = refusal(kScenario + kClaim + kClaim);  // second id on line 8
    check_at(message, "claims.toml", {{8, 6}, {8, 1}});
    CHECK_MESSAGE(contains(message, "id"), message);
  }
  SUBCASE("a scenario with both file and results") {
    const std::string message = refusal(
        "[scenarios.base]\nfile = \"scenarios/baseline.toml\"\nresults = \"results/x\"\n" + kClaim);
    check_at(message, "claims.toml", {{1, 1}, {2, 1}, {2, 8}, {3, 1}, {3, 11}});
    CHECK_MESSAGE((contains(message, "results") || contains(message, "file")), message);
    CHECK_MESSAGE(contains(message, "base"), message);
  }
  SUBCASE("a scenario with neither file nor results") {
    const std::string message = refusal("[scenarios.base]\nset = [\"cycles=60\"]\n" + kClaim);
    check_at(message, "claims.toml", {{1, 1}, {2, 1}, {2, 7}});
    CHECK_MESSAGE(contains(message, "base"), message);
  }
  SUBCASE("a bad margin") {
    for (const std::string margin : {"\"1x%\"", "\"%\"", "\"abc\"", "\"1%%\""}) {
      CAPTURE(margin);
      const std::string message = refusal(kScenario + kClaim + "margin = " + margin + "\n");
      check_at(message, "claims.toml", {{7, 10}, {7, 1}});
      CHECK_MESSAGE(contains(message, "margin"), message);
    }
  }
  SUBCASE("an unknown scenario id") {
    const std::string message =
        refusal(kScenario +
                "[[claim]]\nid = \"a\"\ntext = \"t\"\nscenario = \"nope\"\n"
                "expr = \"completed_window[auction] > completed_window[local]\"\n");
    check_at(message, "claims.toml", {{6, 12}, {6, 1}});
    CHECK_MESSAGE(contains(message, "scenario"), message);
    CHECK_MESSAGE(contains(message, "nope"), message);
  }
  SUBCASE("a missing expr") {
    const std::string message = refusal(kScenario + "[[claim]]\nid = \"a\"\ntext = \"t\"\n");
    CHECK_MESSAGE(contains(message, "claims.toml:"), message);
    CHECK_MESSAGE(contains(message, "expr"), message);
  }
  SUBCASE("no scenario named in a file of two") {
    const std::string message =
        refusal(kScenario + "[scenarios.other]\nfile = \"scenarios/baseline.toml\"\n" + kClaim);
    CHECK_MESSAGE(contains(message, "claims.toml:"), message);
    CHECK_MESSAGE(contains(message, "scenario"), message);
  }
  SUBCASE("a confidence outside (0.5, 1)") {
    for (const std::string confidence : {"0.5", "1.0", "1", "0.3", "1.5"}) {
      CAPTURE(confidence);
      const std::string message =
          refusal("[study]\nconfidence = " + confidence + "\n" + kScenario + kClaim);
      check_at(message, "claims.toml", {{2, 14}, {2, 1}});
      CHECK_MESSAGE(contains(message, "confidence"), message);
    }
  }
  SUBCASE("an id with other characters") {
    for (const std::string id : {"a b", "a/b", "a,b"}) {
      CAPTURE(id);
      const std::string message = refusal(
          kScenario + "[[claim]]\nid = \"" + id +
          "\"\ntext = \"t\"\nexpr = \"completed_window[auction] > completed_window[local]\"\n");
      check_at(message, "claims.toml", {{4, 6}, {4, 1}});
      CHECK_MESSAGE(contains(message, "id"), message);
    }
  }
}

TEST_CASE("check_claims: an unknown allocator or scenario is refused at its character") {
  // Expressions on line 6 at column 9 (kScenario is 2 lines, then
  // `[[claim]]`, `id`, `text`).
  const auto refused = [](const std::string& expr) {
    return error_of([&] {
      const ClaimsFile file = mrta::parse_claims_file(
          kScenario + "[[claim]]\nid = \"a\"\ntext = \"t\"\nexpr = \"" + expr + "\"\n",
          "claims.toml", kSource);
      mrta::check_claims(file, {{"base", {"local", "auction"}}});
    });
  };
  // `dqn` at offset 45 of the expression: column 9 + 45 = 54.
  std::string message = refused("completed_window[auction] > completed_window[dqn]");
  CHECK_MESSAGE(contains(message, "claims.toml:6:54:"), message);
  CHECK_MESSAGE(contains(message, "dqn"), message);
  // `central` at offset 13: column 22.
  message = refused("argmax[local,central](completed_window) == local");
  CHECK_MESSAGE(contains(message, "claims.toml:6:22:"), message);
  // The second argmax's allocator, offset 65: column 74.
  message = refused("argmax(completed_window) == local or argmax(completed_window) == dqn");
  CHECK_MESSAGE(contains(message, "claims.toml:6:74:"), message);
  // An unknown scenario: '@' at offset 25 (column 34) or its name (35).
  message = refused("completed_window[auction]@nope > completed_window[auction]");
  check_at(message, "claims.toml", {{6, 34}, {6, 35}});
  CHECK_MESSAGE(contains(message, "nope"), message);
  // Known allocators pass.
  const ClaimsFile good = mrta::parse_claims_file(
      kScenario + "[[claim]]\nid = \"a\"\nexpr = \"argmax(completed_window) == auction\"\n",
      "claims.toml", kSource);
  CHECK_NOTHROW(mrta::check_claims(good, {{"base", {"local", "auction"}}}));
}

// ============================================================ verdicts

namespace {

// completed_window of local and auction over 5 replications:
// d = auction - local = 3, 4, 2, 5, 1: mean 3, sd sqrt(2.5), se 0.707107,
// t = 4.242641; at 0.95 (t(0.975, 4) = 2.7764451) the interval is
// 3 -/+ 1.963243 = [1.036757, 4.963243]; p+ = 2 P(T4 > 4.242641) = 0.0132356.
Runs five_replications() {
  Runs runs({"local", "auction"}, 5);
  runs.set("local", "completed_window", {10, 12, 11, 13, 9});
  runs.set("auction", "completed_window", {13, 16, 13, 18, 10});
  return runs;
}

}  // namespace

TEST_CASE("verdicts: a claim that holds") {
  const ClaimResult r = judge_one(one_claim("completed_window[auction] > completed_window[local]"),
                                  data_of(five_replications()));
  CHECK(r.id == "c0");
  CHECK(r.verdict == Verdict::holds);
  CHECK(r.n == 5);
  CHECK(r.comparison == "completed_window[auction] > completed_window[local]");
  CHECK(r.relation == ">");
  CHECK_NEAR(r.estimate, 3.0);
  CHECK_NEAR(r.ci_low, 1.036756839);
  CHECK_NEAR(r.ci_high, 4.963243161);
  CHECK(r.threshold == 0);
  CHECK_NEAR(r.level, 0.95);
  CHECK_NEAR(r.p_value, 0.013235599563682587);
  CHECK_FALSE(r.replications_needed.has_value());
  CHECK(r.note.empty());
  CHECK(mrta::verdict_name(r.verdict) == "holds");
}

TEST_CASE("verdicts: a claim that fails") {
  // The same data, claimed the other way: the interval of d lies above the
  // threshold 0 of a `<` claim.
  const ClaimResult r = judge_one(one_claim("completed_window[auction] < completed_window[local]"),
                                  data_of(five_replications()));
  CHECK(r.verdict == Verdict::fails);
  CHECK(r.n == 5);
  CHECK(r.relation == "<");
  CHECK_NEAR(r.estimate, 3.0);
  CHECK_NEAR(r.ci_low, 1.036756839);
  CHECK_NEAR(r.ci_high, 4.963243161);
  CHECK(r.threshold == 0);
  CHECK_NEAR(r.level, 0.95);
  CHECK_NEAR(r.p_value, 0.013235599563682587);
  CHECK_FALSE(r.replications_needed.has_value());
  CHECK(mrta::verdict_name(r.verdict) == "fails");
}

TEST_CASE("verdicts: an undecided claim, and the replications that would decide it") {
  // d = 1, -1, 2, -2, 1: mean 0.2, sd sqrt(2.7) = 1.6431677, t = 0.272166,
  // p = 2 P(T4 > 0.272166) = 0.798966; interval 0.2 -/+ 2.040262.
  // Smallest n with t(0.975, n - 1) * 1.6431677 / sqrt(n) < 0.2: 262
  // (at 261 the half-width is 0.2002793, at 262 it is 0.1998931).
  Runs runs({"local", "auction"}, 5);
  runs.set("local", "completed_window", {10, 12, 11, 13, 9});
  runs.set("auction", "completed_window", {11, 11, 13, 11, 10});
  const ClaimResult r =
      judge_one(one_claim("completed_window[auction] > completed_window[local]"), data_of(runs));
  CHECK(r.verdict == Verdict::undecided);
  CHECK(r.n == 5);
  CHECK(r.relation == ">");
  CHECK_NEAR(r.estimate, 0.2);
  CHECK_NEAR(r.ci_low, -1.840262142);
  CHECK_NEAR(r.ci_high, 2.240262142);
  CHECK_NEAR(r.level, 0.95);
  CHECK_NEAR(r.p_value, 0.798965859192778);
  REQUIRE(r.replications_needed.has_value());
  CHECK(*r.replications_needed == 262);
  CHECK(mrta::verdict_name(r.verdict) == "undecided");
}

TEST_CASE("verdicts: a mean on its threshold is never decided") {
  // d = 1, -1, 1, -1: mean 0, t = 0, p+ = p- = 1.
  Runs runs({"local", "auction"}, 4);
  runs.set("local", "completed_window", {5, 5, 5, 5});
  runs.set("auction", "completed_window", {6, 4, 6, 4});
  const ClaimResult r =
      judge_one(one_claim("completed_window[auction] > completed_window[local]"), data_of(runs));
  CHECK(r.verdict == Verdict::undecided);
  CHECK_NEAR(r.p_value, 1.0);
  REQUIRE(r.replications_needed.has_value());
  CHECK(*r.replications_needed == ClaimResult::kNever);
  // The same for equivalence with margin 0 (each part's mean is 0).
  const ClaimResult eq =
      judge_one(one_claim("completed_window[auction] == completed_window[local]"), data_of(runs));
  CHECK(eq.verdict == Verdict::undecided);
  REQUIRE(eq.replications_needed.has_value());
  CHECK(*eq.replications_needed == ClaimResult::kNever);
}

TEST_CASE("verdicts: sd = 0, strict and non-strict relations") {
  // Every difference 0: the mean is known exactly.
  Runs same({"local", "auction"}, 3);
  same.set("local", "completed_window", {5, 5, 5});
  same.set("auction", "completed_window", {5, 5, 5});
  const std::string l = "completed_window[auction]";
  const std::string r = "completed_window[local]";
  CHECK(verdict_of(l + " > " + r, same) == Verdict::fails);
  CHECK(verdict_of(l + " >= " + r, same) == Verdict::holds);
  CHECK(verdict_of(l + " < " + r, same) == Verdict::fails);
  CHECK(verdict_of(l + " <= " + r, same) == Verdict::holds);
  CHECK(verdict_of(l + " == " + r, same) == Verdict::holds);
  CHECK(verdict_of(l + " != " + r, same) == Verdict::fails);
  const ClaimResult ge = judge_one(one_claim(l + " >= " + r), data_of(same));
  CHECK(ge.n == 3);
  CHECK(ge.estimate == 0);
  CHECK(ge.ci_low == 0);
  CHECK(ge.ci_high == 0);
  CHECK(ge.relation == ">=");
  // Every difference 1.
  Runs one_more({"local", "auction"}, 3);
  one_more.set("local", "completed_window", {5, 7, 9});
  one_more.set("auction", "completed_window", {6, 8, 10});
  CHECK(verdict_of(l + " > " + r, one_more) == Verdict::holds);
  CHECK(verdict_of(l + " < " + r, one_more) == Verdict::fails);
  CHECK(verdict_of(l + " == " + r, one_more) == Verdict::fails);
  CHECK(verdict_of(l + " != " + r, one_more) == Verdict::holds);
  // Within an absolute margin of exactly 1: `==` holds (L >= R - 1 and L <= R + 1).
  CHECK(verdict_of(l + " == " + r, one_more, "1.0") == Verdict::holds);
  // `>` by more than 1 does not hold when the difference is exactly 1.
  CHECK(verdict_of(l + " > " + r, one_more, "1.0") == Verdict::fails);
  CHECK(verdict_of(l + " >= " + r, one_more, "1.0") == Verdict::holds);
  // "pauction fails no priority-1 task".
  Runs none({"pauction"}, 4);
  CHECK(verdict_of("failed_1[pauction] == 0", none) == Verdict::holds);
  Runs two({"pauction"}, 4);
  two.set("pauction", "failed_1", {2, 2, 2, 2});
  CHECK(verdict_of("failed_1[pauction] == 0", two) == Verdict::fails);
}

TEST_CASE("verdicts: equivalence within a margin") {
  // d = +-0.5 over 10 replications: mean 0; with margin 1 both parts
  // (d + 1 >= 0 and d - 1 <= 0) have t = 6 and hold; with margin 0 each
  // part has mean 0 and stays undecided.
  Runs runs({"local", "auction"}, 10);
  runs.set("local", "completed_window", std::vector<double>(10, 20));
  runs.set("auction", "completed_window", plus(std::vector<double>(10, 20), alternating(0, 0.5)));
  const ClaimResult within = judge_one(
      one_claim("completed_window[auction] == completed_window[local]", "1.0"), data_of(runs));
  CHECK(within.verdict == Verdict::holds);
  CHECK_NEAR(within.estimate, 0.0);
  CHECK(verdict_of("completed_window[auction] == completed_window[local]", runs) ==
        Verdict::undecided);
  CHECK(verdict_of("completed_window[auction] != completed_window[local]", runs, "1.0") ==
        Verdict::fails);
}

TEST_CASE("verdicts: an absolute margin, and its sign for <") {
  // d = local - auction = -3, -3, -5, -5, -8; `local < auction` by at least
  // 2 means e = d + 2 < 0: e = -1, -1, -3, -3, -6; sd(e) = sd(d) =
  // 2.0493902; interval of d: -4.8 -/+ 2.544654 = [-7.344654, -2.255346],
  // below the threshold -2 (t = -3.055050, p = 0.037840969485813114).
  Runs runs({"local", "auction"}, 5);
  runs.set("local", "completed_window", {10, 20, 30, 40, 50});
  runs.set("auction", "completed_window", {13, 23, 35, 45, 58});
  const ClaimResult r = judge_one(
      one_claim("completed_window[local] < completed_window[auction]", "2.0"), data_of(runs));
  CHECK(r.verdict == Verdict::holds);
  CHECK(r.relation == "<");
  CHECK_NEAR(r.estimate, -4.8);
  CHECK_NEAR(r.threshold, -2.0);
  CHECK_NEAR(r.ci_low, -7.344653971);
  CHECK_NEAR(r.ci_high, -2.255346029);
  CHECK_NEAR(r.p_value, 0.037840969485813114);
}

TEST_CASE("verdicts: a relative margin") {
  // `auction > local` by 10 %: m_r = 0.1 |local_r| = 1, 2, 3, 4, 5 (mean 3);
  // d = 3, 3, 5, 5, 8 (mean 4.8); e = d - m = 2, 1, 2, 1, 3: mean 1.8,
  // sd(e) = sqrt(0.7), t = 4.810702, p = 0.00858092. The interval, from the
  // spread of e, is 4.8 -/+ 1.038851 = [3.761149, 5.838851], above 3: holds.
  // (From the spread of d it would be [2.255, 7.345], straddling 3.)
  Runs runs({"local", "auction"}, 5);
  runs.set("local", "completed_window", {10, 20, 30, 40, 50});
  runs.set("auction", "completed_window", {13, 23, 35, 45, 58});
  const ClaimResult r = judge_one(
      one_claim("completed_window[auction] > completed_window[local]", "\"10%\""), data_of(runs));
  CHECK(r.verdict == Verdict::holds);
  CHECK(r.relation == ">");
  CHECK_NEAR(r.estimate, 4.8);
  CHECK_NEAR(r.threshold, 3.0);
  CHECK_NEAR(r.ci_low, 3.761149366);
  CHECK_NEAR(r.ci_high, 5.838850634);
  CHECK_NEAR(r.p_value, 0.00858091872192479);
}

namespace {

// completed_window of three allocators over 5 replications:
//   auction - local    = 8, 9, 7, 10, 6: t = 11.313708, p+ = 0.000347891
//   auction - pauction = 2, 3, 1, 4, 2:  t = 4.706787,  p+ = 0.0092617,
//                        interval 2.4 -/+ 1.415715 = [0.984285, 3.815715]
//   local - pauction   = -6, -6, -6, -6, -4: t = -14, p- = 0.000151011,
//                        interval [-6.710578, -4.489422]
Runs three_allocators() {
  Runs runs({"local", "auction", "pauction"}, 5);
  runs.set("local", "completed_window", {10, 12, 11, 13, 9});
  runs.set("auction", "completed_window", {18, 21, 18, 23, 15});
  runs.set("pauction", "completed_window", {16, 18, 17, 19, 13});
  return runs;
}

}  // namespace

TEST_CASE("verdicts: argmax is its pairwise comparisons, decided by the weakest") {
  const ClaimResult best =
      judge_one(one_claim("argmax(completed_window) == auction"), data_of(three_allocators()));
  CHECK(best.verdict == Verdict::holds);
  CHECK(best.n == 5);
  CHECK(best.comparison == "completed_window[auction] > completed_window[pauction]");
  CHECK(best.relation == ">");
  CHECK_NEAR(best.estimate, 2.4);
  CHECK_NEAR(best.ci_low, 0.984285223);
  CHECK_NEAR(best.ci_high, 3.815714777);
  // "and": p+ = the larger p+, p- = min(1, 2 * min p-) = 1.
  CHECK_NEAR(best.p_value, 0.009261696759514493);
  // With the list given: one comparison.
  const ClaimResult listed = judge_one(
      one_claim("argmax[local,auction](completed_window) == auction"), data_of(three_allocators()));
  CHECK(listed.verdict == Verdict::holds);
  CHECK(listed.comparison == "completed_window[auction] > completed_window[local]");
  CHECK_NEAR(listed.estimate, 8.0);
  CHECK_NEAR(listed.p_value, 0.0003478914405705691);
  // `!=` is the negation.
  CHECK(verdict_of("argmax(completed_window) != auction", three_allocators()) == Verdict::fails);
  // local is not the best: it fails, most clearly against pauction (t = -14);
  // p- = min(1, 2 * 0.00015101140222180054).
  const ClaimResult worst =
      judge_one(one_claim("argmax(completed_window) == local"), data_of(three_allocators()));
  CHECK(worst.verdict == Verdict::fails);
  CHECK(worst.comparison == "completed_window[local] > completed_window[pauction]");
  CHECK_NEAR(worst.estimate, -5.6);
  CHECK_NEAR(worst.p_value, 2 * 0.00015101140222180054);
  // argmin: local is the lowest; the weakest part is local < auction
  // (p+ 0.000347891 against 0.000151011 for local < pauction).
  const ClaimResult low =
      judge_one(one_claim("argmin(completed_window) == local"), data_of(three_allocators()));
  CHECK(low.verdict == Verdict::holds);
  CHECK(low.comparison == "completed_window[local] < completed_window[auction]");
  CHECK(low.relation == "<");
  CHECK_NEAR(low.estimate, -8.0);
  CHECK_NEAR(low.p_value, 0.0003478914405705691);
}

TEST_CASE("verdicts: the interval of a claim that fails by one part is at the part's level") {
  // docs/claims.md, "The interval reported": the deciding comparison's
  // interval is drawn at the level it was tested at. An "and" of k = 2 parts
  // fails when one part fails at alpha / k, so the part local > pauction
  // (t = -14), which decides the failure of argmax == local, is drawn at
  // 1 - 0.05 / 2 = 0.975: -5.6 -/+ t(0.9875, 4) 0.4 = -5.6 -/+ 3.4954059 * 0.4,
  // not at the claim's Holm level 0.95 ([-6.710578, -4.489422]).
  const ClaimResult worst =
      judge_one(one_claim("argmax(completed_window) == local"), data_of(three_allocators()));
  CHECK(worst.verdict == Verdict::fails);
  CHECK_NEAR(worst.level, 0.975);
  CHECK_NEAR(worst.ci_low, -6.998162373);
  CHECK_NEAR(worst.ci_high, -4.201837627);
}

TEST_CASE("verdicts: max and min are per replication") {
  // local 1, 5, 1, 5 and auction 5, 1, 5, 1: the largest in each
  // replication is 5 (sd 0), though both means are 3.
  Runs runs({"local", "auction"}, 4);
  runs.set("local", "completed_window", {1, 5, 1, 5});
  runs.set("auction", "completed_window", {5, 1, 5, 1});
  CHECK(verdict_of("max[local,auction](completed_window) == 5", runs) == Verdict::holds);
  CHECK(verdict_of("max(completed_window) == 5", runs) == Verdict::holds);
  CHECK(verdict_of("min(completed_window) == 1", runs) == Verdict::holds);
  CHECK(verdict_of("max(completed_window) - min(completed_window) == 4", runs) == Verdict::holds);
  CHECK(verdict_of("max[local](completed_window) == completed_window[local]", runs) ==
        Verdict::holds);
}

TEST_CASE("verdicts: precedence of the operators") {
  // Constant runs (sd 0): local 1, auction 3.
  Runs runs({"local", "auction"}, 3);
  runs.set("local", "completed_window", {1, 1, 1});
  runs.set("auction", "completed_window", {3, 3, 3});
  const std::string a = "completed_window[auction]";
  const std::string l = "completed_window[local]";
  // 1 + 3 * 2 = 7 (not (1 + 3) * 2 = 8)
  CHECK(verdict_of(l + " + " + a + " * 2 < 7.5", runs) == Verdict::holds);
  CHECK(verdict_of("(" + l + " + " + a + ") * 2 == 8", runs) == Verdict::holds);
  // left to right: (3 - 1) - 1 = 1, (3 / 1) / 3 = 1
  CHECK(verdict_of(a + " - " + l + " - 1 == 1", runs) == Verdict::holds);
  CHECK(verdict_of(a + " / " + l + " / 3 == 1", runs) == Verdict::holds);
  CHECK(verdict_of("-" + a + " < -2.5", runs) == Verdict::holds);
  CHECK(verdict_of("- -" + a + " == 3", runs) == Verdict::holds);
  CHECK(verdict_of("2 * -" + l + " == -2", runs) == Verdict::holds);
  CHECK(verdict_of("((" + l + " + 1) * 2 == 4)", runs) == Verdict::holds);
  CHECK(verdict_of("3.0 == " + a, runs) == Verdict::holds);

  // A holds (t = 11.3), B is undecided, C fails (t = -51).
  Runs three({"local", "auction"}, 5);
  three.set("local", "completed_window", {10, 12, 11, 13, 9});
  three.set("auction", "completed_window", {18, 21, 18, 23, 15});
  three.set("local", "messages", {10, 12, 11, 13, 9});
  three.set("auction", "messages", {11, 11, 13, 11, 10});
  three.set("local", "transfers_succeeded", {30, 33, 29, 31, 28});
  three.set("auction", "transfers_succeeded", {20, 22, 19, 21, 18});
  const std::string A = "completed_window[auction] > completed_window[local]";
  const std::string B = "messages[auction] > messages[local]";
  const std::string C = "transfers_succeeded[auction] > transfers_succeeded[local]";
  CHECK(verdict_of(A, three) == Verdict::holds);
  CHECK(verdict_of(B, three) == Verdict::undecided);
  CHECK(verdict_of(C, three) == Verdict::fails);
  // "and" binds tighter than "or": A or (B and C) holds, (A or B) and C fails.
  CHECK(verdict_of(A + " or " + B + " and " + C, three) == Verdict::holds);
  CHECK(verdict_of(A + " || " + B + " && " + C, three) == Verdict::holds);
  CHECK(verdict_of("(" + A + " or " + B + ") and " + C, three) == Verdict::fails);
  // "not" binds tighter than "and".
  CHECK(verdict_of("not " + A + " and " + C, three) == Verdict::fails);
  CHECK(verdict_of("not (" + A + " and " + C + ")", three) == Verdict::holds);
  CHECK(verdict_of("!(" + A + " && " + C + ")", three) == Verdict::holds);
  CHECK(verdict_of("not " + C, three) == Verdict::holds);
  CHECK(verdict_of("not not " + C, three) == Verdict::fails);
}

TEST_CASE("verdicts: all and any") {
  // transfers_succeeded minus 10: local 10, 12, 9, 11, 8 (t = 14.142136,
  // p+ = 0.00014512817061329564), auction 20, 23, 19, 21, 18 (t = 23.48, p+ =
  // 1.94974e-05). Minus 25: local t = -7.071068 (p- = 0.00211065), auction
  // t = 6.044877 (p+ = 0.00377787). Minus 40: local p- = 9.29738e-06,
  // auction p- = 0.000338629.
  Runs runs({"local", "auction"}, 5);
  runs.set("local", "transfers_succeeded", {20, 22, 19, 21, 18});
  runs.set("auction", "transfers_succeeded", {30, 33, 29, 31, 28});
  const ClaimResult all10 =
      judge_one(one_claim("all[local,auction](transfers_succeeded > 10)"), data_of(runs));
  CHECK(all10.verdict == Verdict::holds);
  // the weakest part: local's
  CHECK(contains(all10.comparison, "transfers_succeeded[local] >"));
  CHECK_NEAR(all10.estimate, 10.0);
  CHECK_NEAR(all10.ci_low, 8.036756839);
  CHECK_NEAR(all10.ci_high, 11.96324316);
  CHECK_NEAR(all10.p_value, 0.00014512817061329564);
  const ClaimResult all25 =
      judge_one(one_claim("all[local,auction](transfers_succeeded > 25)"), data_of(runs));
  CHECK(all25.verdict == Verdict::fails);
  CHECK(contains(all25.comparison, "transfers_succeeded[local] >"));
  CHECK_NEAR(all25.estimate, -5.0);
  CHECK_NEAR(all25.p_value, 2 * 0.002110645845091271);  // min(1, k * min p-), k = 2
  const ClaimResult any25 =
      judge_one(one_claim("any[local,auction](transfers_succeeded > 25)"), data_of(runs));
  CHECK(any25.verdict == Verdict::holds);
  CHECK_NEAR(any25.p_value, 2 * 0.0037778691848258106);  // min(1, k * min p+), k = 2
  const ClaimResult any40 =
      judge_one(one_claim("any[local,auction](transfers_succeeded > 40)"), data_of(runs));
  CHECK(any40.verdict == Verdict::fails);
  CHECK_NEAR(any40.p_value, 0.0003386294575685174);  // max of the parts' p-
  // A quantifier over another comparison and a combination inside.
  CHECK(verdict_of("all[local,auction](transfers_succeeded > 10 and transfers_succeeded < 40)",
                   runs) == Verdict::holds);
  CHECK(verdict_of("any[local](transfers_succeeded > 25)", runs) == Verdict::fails);
}

TEST_CASE("verdicts: a comparison across scenarios with @") {
  // auction in `wide` minus auction in `base`: 10, 8, 13, 12, 11: mean 10.8,
  // sd sqrt(3.7), t = 12.554745; interval 10.8 -/+ 2.388388.
  Runs base({"local", "auction"}, 5);
  base.set("auction", "transfers_succeeded", {30, 33, 29, 31, 28});
  Runs wide({"local", "auction"}, 5);
  wide.set("auction", "transfers_succeeded", {40, 41, 42, 43, 39});
  ClaimData data;
  data.emplace("base", base.runs);
  data.emplace("wide", wide.runs);
  const ClaimsFile file = claims_file(
      {{"transfers_succeeded[auction]@wide > transfers_succeeded[auction]", "", "base", ""}}, true);
  const ClaimResult r = judge_one(file, data);
  CHECK(r.verdict == Verdict::holds);
  CHECK(r.n == 5);
  CHECK_NEAR(r.estimate, 10.8);
  CHECK_NEAR(r.ci_low, 8.411611612);
  CHECK_NEAR(r.ci_high, 13.18838839);
  CHECK_NEAR(r.p_value, 0.00023161716370734275);
  // A run missing in `wide` (replication 3) leaves 4 replications:
  // 10, 8, 13, 11: mean 10.5, interval [7.187605, 13.812395].
  Runs wide_missing = wide;
  wide_missing.missing("auction", 3);
  data["wide"] = wide_missing.runs;
  const ClaimResult fewer = judge_one(file, data);
  CHECK(fewer.n == 4);
  CHECK_NEAR(fewer.estimate, 10.5);
  CHECK_NEAR(fewer.ci_low, 7.187604866);
  CHECK_NEAR(fewer.ci_high, 13.81239513);
  // The claim about scenario `wide` itself reads its own runs.
  const ClaimsFile in_wide = claims_file(
      {{"transfers_succeeded[auction] > transfers_succeeded[auction]@base", "", "wide", ""}}, true);
  data["wide"] = wide.runs;
  const ClaimResult mirrored = judge_one(in_wide, data);
  CHECK(mirrored.verdict == Verdict::holds);
  CHECK_NEAR(mirrored.estimate, 10.8);
}

TEST_CASE("verdicts: a division by zero makes the claim invalid") {
  Runs runs({"local", "auction"}, 4);
  runs.set("auction", "transfers_succeeded", {3, 0, 5, 4});
  runs.set("auction", "transfers_failed", {1, 0, 1, 1});
  runs.set("local", "transfers_succeeded", {1, 1, 1, 1});
  runs.set("local", "transfers_failed", {1, 1, 1, 1});
  const std::string ratio =
      "transfers_succeeded[auction] / (transfers_succeeded[auction] + transfers_failed[auction])";
  const ClaimResult r = judge_one(one_claim(ratio + " > 0.5"), data_of(runs));
  CHECK(r.verdict == Verdict::invalid);
  CHECK_FALSE(r.note.empty());
  CHECK(mrta::verdict_name(r.verdict) == "invalid");
  // The other claims of the file are still judged.
  const std::vector<ClaimResult> both = mrta::judge_claims(
      claims_file({{ratio + " > 0.5", "", "", ""},
                   {"transfers_failed[local] >= transfers_failed[auction]", "", "", ""}}),
      data_of(runs));
  REQUIRE(both.size() == 2);
  CHECK(both[0].verdict == Verdict::invalid);
  CHECK(both[1].verdict != Verdict::invalid);
  // A division by zero in a replication the claim does not use (local's run
  // missing there) does not count: 3 replications remain.
  Runs unused = runs;
  unused.missing("local", 1);
  const ClaimResult kept =
      judge_one(one_claim(ratio + " > transfers_succeeded[local] / (transfers_succeeded[local] + "
                                  "transfers_failed[local])"),
                data_of(unused));
  CHECK(kept.verdict != Verdict::invalid);
  CHECK(kept.n == 3);
  CHECK(kept.note.empty());
}

TEST_CASE("verdicts: a missing run leaves out its replication") {
  // The five replications of five_replications() without replication 2:
  // d = 3, 4, 5, 1: mean 3.25.
  Runs runs = five_replications();
  runs.missing("auction", 2);
  const ClaimResult r =
      judge_one(one_claim("completed_window[auction] > completed_window[local]"), data_of(runs));
  CHECK(r.n == 4);
  CHECK_NEAR(r.estimate, 3.25);
  // A claim that reads only local keeps all five.
  const ClaimResult local = judge_one(one_claim("completed_window[local] > 5"), data_of(runs));
  CHECK(local.n == 5);
  CHECK_NEAR(local.estimate, 6.0);  // mean 11 - 5
  // argmax without a list reads every allocator of the scenario.
  const ClaimResult best = judge_one(one_claim("argmax(completed_window) == local"), data_of(runs));
  CHECK(best.n == 4);
}

TEST_CASE("verdicts: fewer than 2 replications is invalid") {
  Runs one({"local", "auction"}, 1);
  one.set("auction", "completed_window", {5});
  const ClaimResult r =
      judge_one(one_claim("completed_window[auction] > completed_window[local]"), data_of(one));
  CHECK(r.verdict == Verdict::invalid);
  CHECK(r.n == 1);
  CHECK_FALSE(r.note.empty());
  Runs three({"local", "auction"}, 3);
  three.set("auction", "completed_window", {5, 6, 7});
  three.missing("auction", 0).missing("local", 2);
  const ClaimResult left =
      judge_one(one_claim("completed_window[auction] > completed_window[local]"), data_of(three));
  CHECK(left.verdict == Verdict::invalid);
  CHECK(left.n == 1);
  CHECK_FALSE(left.note.empty());
}

// ================================================================ Holm

namespace {

// Three claims of one family, each on its own metric with d =
// alternating(a, b) over 10 replications (t = 3 a / b, df 9):
//   h1: a = 47, b = 50, t = 2.82: p = 0.020047008 (> 0.05/3, <= 0.05/2)
//   h2: a = 2,  b = 1,  t = 6, claimed `<`: fails, p = 0.000202499
//   h3: a = 0.25, b = 1, t = 0.75: p = 0.472404
Runs holm_runs() {
  Runs runs({"local", "auction"}, 10);
  const std::vector<double> hundred(10, 100);
  for (const char* metric : {"completed_window", "transfers_succeeded", "messages"}) {
    runs.set("local", metric, hundred);
  }
  runs.set("auction", "completed_window", plus(hundred, alternating(47, 50)));
  runs.set("auction", "transfers_succeeded", plus(hundred, alternating(2, 1)));
  runs.set("auction", "messages", plus(hundred, alternating(0.25, 1)));
  return runs;
}

}  // namespace

TEST_CASE("Holm: the step-down decides what Bonferroni would not") {
  // Sorted: h2 (k = 1, 0.000202 <= 0.05/3: decided), h1 (k = 2, 0.020047 <=
  // 0.05/2: decided, though Bonferroni's 0.05/3 would not), h3 (k = 3,
  // 0.472 > 0.05: undecided, and the procedure stops at level 0.95).
  const ClaimsFile file =
      claims_file({{"completed_window[auction] > completed_window[local]", "", "", "h1"},
                   {"transfers_succeeded[auction] < transfers_succeeded[local]", "", "", "h2"},
                   {"messages[auction] > messages[local]", "", "", "h3"}});
  const std::vector<ClaimResult> r = mrta::judge_claims(file, data_of(holm_runs()));
  REQUIRE(r.size() == 3);
  CHECK(r[0].id == "h1");
  CHECK(r[1].id == "h2");
  CHECK(r[2].id == "h3");

  CHECK(r[0].verdict == Verdict::holds);
  CHECK_NEAR(r[0].p_value, 0.020047008275);
  CHECK_NEAR(r[0].level, 0.975);  // 1 - 0.05 / (3 - 2 + 1)
  CHECK_NEAR(r[0].estimate, 47.0);
  CHECK_NEAR(r[0].ci_low, 2.249819219725758);  // t(0.9875, 9) = 3.169...
  CHECK_NEAR(r[0].ci_high, 91.75018078027423);
  CHECK_FALSE(r[0].replications_needed.has_value());

  CHECK(r[1].verdict == Verdict::fails);
  CHECK_NEAR(r[1].p_value, 0.000202499322);
  CHECK_NEAR(r[1].level, 1 - 0.05 / 3);
  CHECK_NEAR(r[1].estimate, 2.0);
  CHECK_NEAR(r[1].ci_low, 1.0222253038753384);
  CHECK_NEAR(r[1].ci_high, 2.9777746961246616);
  CHECK(r[1].relation == "<");

  CHECK(r[2].verdict == Verdict::undecided);
  CHECK_NEAR(r[2].p_value, 0.4724044424553546);
  CHECK_NEAR(r[2].level, 0.95);
  CHECK_NEAR(r[2].estimate, 0.25);
  CHECK_NEAR(r[2].ci_low, -0.5040523875994009);
  CHECK_NEAR(r[2].ci_high, 1.0040523875994007);
  // At 0.95: t(0.975, n - 1) * 1.0540926 / sqrt(n) < 0.25 first at n = 71
  // (0.251339 at 70, 0.249500 at 71).
  REQUIRE(r[2].replications_needed.has_value());
  CHECK(*r[2].replications_needed == 71);
}

TEST_CASE("Holm: ties are taken in file order") {
  // Two claims with the same data (the same p = 0.020047): the first in the
  // file is k = 1 (level 1 - 0.05/2), the second k = 2 (level 0.95); both
  // are decided.
  Runs runs({"local", "auction"}, 10);
  const std::vector<double> hundred(10, 100);
  runs.set("local", "completed_window", hundred);
  runs.set("local", "transfers_succeeded", hundred);
  runs.set("auction", "completed_window", plus(hundred, alternating(47, 50)));
  runs.set("auction", "transfers_succeeded", plus(hundred, alternating(47, 50)));
  const std::string cw = "completed_window[auction] > completed_window[local]";
  const std::string ts = "transfers_succeeded[auction] > transfers_succeeded[local]";
  for (const bool swapped : {false, true}) {
    CAPTURE(swapped);
    const ClaimsFile file =
        claims_file({{swapped ? ts : cw, "", "", "first"}, {swapped ? cw : ts, "", "", "second"}});
    const std::vector<ClaimResult> r = mrta::judge_claims(file, data_of(runs));
    REQUIRE(r.size() == 2);
    CHECK(r[0].id == "first");
    CHECK(r[0].verdict == Verdict::holds);
    CHECK(r[1].verdict == Verdict::holds);
    CHECK_NEAR(r[0].level, 0.975);
    CHECK_NEAR(r[1].level, 0.95);
    CHECK(r[0].p_value == r[1].p_value);
    CHECK_NEAR(r[0].ci_low, 2.249819219725758);
    CHECK_NEAR(r[1].ci_low, 9.297380620029955);
  }
}

TEST_CASE("Holm: an invalid claim counts in the family") {
  // d = alternating(43, 50): t = 2.58, p = 0.0296966. Alone it holds at
  // 0.95; beside an invalid claim (M = 2) it needs p <= 0.025 and stays
  // undecided at level 0.975, where n = 11 would decide it
  // (t(0.9875, n - 1) * 52.70463 / sqrt(n): 44.750 at 10, 41.853 at 11 < 43).
  Runs runs({"local", "auction"}, 10);
  const std::vector<double> hundred(10, 100);
  runs.set("local", "completed_window", hundred);
  runs.set("auction", "completed_window", plus(hundred, alternating(43, 50)));
  std::vector<double> succeeded(10, 4);
  succeeded[0] = 0;
  runs.set("local", "transfers_succeeded", succeeded);
  const std::string claim = "completed_window[auction] > completed_window[local]";
  const ClaimResult alone = judge_one(one_claim(claim), data_of(runs));
  CHECK(alone.verdict == Verdict::holds);
  CHECK_NEAR(alone.level, 0.95);
  CHECK_NEAR(alone.p_value, 0.029696620975518506);
  CHECK_NEAR(alone.ci_low, 5.297380620029955);
  CHECK_NEAR(alone.ci_high, 80.70261937997005);
  const std::vector<ClaimResult> r = mrta::judge_claims(
      claims_file({{claim, "", "", ""},
                   {"transfers_succeeded[auction] / transfers_succeeded[local] > 1", "", "", ""}}),
      data_of(runs));
  REQUIRE(r.size() == 2);
  CHECK(r[1].verdict == Verdict::invalid);
  CHECK(r[0].verdict == Verdict::undecided);
  CHECK_NEAR(r[0].level, 0.975);
  CHECK_NEAR(r[0].ci_low, -1.750180780274242);
  CHECK_NEAR(r[0].ci_high, 87.75018078027423);
  REQUIRE(r[0].replications_needed.has_value());
  CHECK(*r[0].replications_needed == 11);
}

TEST_CASE("the study's confidence sets the family's alpha") {
  // confidence 0.99: a single claim with p = 0.0132356 (five_replications)
  // is undecided, its interval at 0.99: 3 -/+ t(0.995, 4) * 0.7071068 =
  // 3 -/+ 4.604095 * 0.7071068.
  const ClaimsFile file = mrta::parse_claims_file(
      "[study]\nconfidence = 0.99\n" + kScenario + kClaim, "claims.toml", kSource);
  const ClaimResult r = judge_one(file, data_of(five_replications()));
  CHECK(r.verdict == Verdict::undecided);
  CHECK_NEAR(r.level, 0.99);
  CHECK_NEAR(r.ci_low, 3 - 4.604094871 * 0.7071067812);
  CHECK_NEAR(r.ci_high, 3 + 4.604094871 * 0.7071067812);
}

// ============================================================ property

namespace {

const char* const kRelations[] = {">", ">=", "<", "<=", "==", "!="};

// The negation of a relation with margin 0.
std::string negated(const std::string& relation) {
  if (relation == ">") return "<=";
  if (relation == ">=") return "<";
  if (relation == "<") return ">=";
  if (relation == "<=") return ">";
  if (relation == "==") return "!=";
  return "==";
}

// The same claim with its sides swapped.
std::string swapped(const std::string& relation) {
  if (relation == ">") return "<";
  if (relation == ">=") return "<=";
  if (relation == "<") return ">";
  if (relation == "<=") return ">=";
  return relation;
}

void check_opposites(Verdict a, Verdict b) {
  CHECK_FALSE((a == Verdict::holds && b == Verdict::holds));
  if (a == Verdict::holds) {
    CHECK(b == Verdict::fails);
  }
  if (b == Verdict::holds) {
    CHECK(a == Verdict::fails);
  }
  if (a == Verdict::fails) {
    CHECK(b == Verdict::holds);
  }
  if (a == Verdict::undecided) {
    CHECK(b == Verdict::undecided);
  }
}

}  // namespace

TEST_CASE("property: a claim and its negation never both hold") {
  std::mt19937_64 random(20261222);
  const auto uniform = [&](int low, int high) {
    return low + static_cast<int>(random() % static_cast<std::uint64_t>(high - low + 1));
  };
  for (int trial = 0; trial < 300; ++trial) {
    CAPTURE(trial);
    const auto n = static_cast<std::size_t>(uniform(2, 10));
    const int kind = uniform(0, 2);
    const double shift = uniform(-4, 4) * 0.5;
    std::vector<double> local;
    std::vector<double> auction;
    for (std::size_t r = 0; r < n; ++r) {
      const double base = uniform(0, 20);
      double noise = 0;
      if (kind == 0) {
        noise = uniform(-2, 2);  // small integers: ties and sd = 0 happen
      } else if (kind == 1) {
        noise = static_cast<double>(uniform(-1024, 1024)) / 256.0;
      }
      local.push_back(base);
      auction.push_back(base + shift + noise);
    }
    Runs runs({"local", "auction"}, n);
    runs.set("local", "completed_window", local);
    runs.set("auction", "completed_window", auction);
    runs.set("local", "messages", auction);
    runs.set("auction", "messages", local);
    const ClaimData data = data_of(runs);

    const std::string relation = kRelations[uniform(0, 5)];
    const int margin_kind = uniform(0, 2);
    const std::string margin = margin_kind == 0 ? "" : margin_kind == 1 ? "1.0" : "\"10%\"";
    CAPTURE(relation);
    CAPTURE(margin);
    const std::string claim = "completed_window[auction] " + relation + " completed_window[local]";
    const ClaimResult c = judge_one(one_claim(claim, margin), data);
    const ClaimResult not_c = judge_one(one_claim("not (" + claim + ")", margin), data);
    CHECK(c.verdict != Verdict::invalid);
    CHECK(c.n == n);
    check_opposites(c.verdict, not_c.verdict);
    CHECK(c.p_value == doctest::Approx(not_c.p_value));
    // Both in one file (M = 2, the same p): still opposite.
    const std::vector<ClaimResult> family = mrta::judge_claims(
        claims_file({{claim, margin, "", ""}, {"!(" + claim + ")", margin, "", ""}}), data);
    REQUIRE(family.size() == 2);
    check_opposites(family[0].verdict, family[1].verdict);
    // A claim combined with another, and its negation.
    const std::string other = "messages[local] >= messages[auction]";
    const ClaimResult both = judge_one(one_claim(claim + " and " + other, margin), data);
    const ClaimResult neither =
        judge_one(one_claim("not (" + claim + " and " + other + ")", margin), data);
    check_opposites(both.verdict, neither.verdict);
    const ClaimResult either = judge_one(one_claim(claim + " or " + other, margin), data);
    const ClaimResult none =
        judge_one(one_claim("!(" + claim + " || " + other + ")", margin), data);
    check_opposites(either.verdict, none.verdict);
    if (margin.empty()) {
      // The mirrored relation is the negation; swapped sides the same claim.
      const ClaimResult mirrored = judge_one(
          one_claim("completed_window[auction] " + negated(relation) + " completed_window[local]"),
          data);
      check_opposites(c.verdict, mirrored.verdict);
    }
    if (margin != "\"10%\"") {
      const ClaimResult sides = judge_one(
          one_claim("completed_window[local] " + swapped(relation) + " completed_window[auction]",
                    margin),
          data);
      CHECK(sides.verdict == c.verdict);
    }
    // The interval agrees with the verdict (single relations, exact data).
    if (margin != "\"10%\"" && relation != "==" && relation != "!=") {
      CHECK(c.relation == relation);
      const bool strict = relation == ">" || relation == "<";
      const bool up = relation == ">" || relation == ">=";
      // Distance past the threshold in the claimed direction, at each end.
      const double near_end = up ? c.ci_low - c.threshold : c.threshold - c.ci_high;
      const double far_end = up ? c.ci_high - c.threshold : c.threshold - c.ci_low;
      if (c.verdict == Verdict::holds) {
        CHECK((strict ? near_end > 0 : near_end >= 0));
      } else if (c.verdict == Verdict::fails) {
        CHECK((strict ? far_end <= 0 : far_end < 0));
      } else {
        CHECK((strict ? near_end <= 0 : near_end < 0));
        CHECK((strict ? far_end > 0 : far_end >= 0));
      }
    }
    // Only an undecided claim has a forecast.
    CHECK(c.replications_needed.has_value() == (c.verdict == Verdict::undecided));
  }
}
