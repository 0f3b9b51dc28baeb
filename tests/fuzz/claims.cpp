// libFuzzer target: the claims file (docs/claims.md): the TOML reader, the
// expression parser, the allocator check and the verdicts.
//
// Input: a claims file's text, read as parse_claims_file reads a file (no
// scenario file or result directory is opened: the reader only records
// their paths). An mrta::Error with code BadInput is a refused input. For
// an accepted file, every scenario gets a list of allocators (the in-tree
// ones and the names the expressions mention, now and then one left out)
// and made-up runs: 0 to 6 replications of pseudo-random metrics from the
// input's bytes, with zeros, values equal across replications, NaN
// metrics and missing runs. check_claims may refuse the allocators
// (BadInput); when it accepts them, judge_claims must give every claim a
// verdict that keeps the promises of docs/claims.md, "Verdicts": an
// invalid claim says why; a valid one has p in [0, 1], a level in (0, 1)
// and an interval; only an undecided claim has replications_needed; a
// claim that holds has its interval on the claimed side of the threshold,
// one that fails on the other side.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <mrta/claims.hpp>
#include <mrta/results.hpp>

#include "claim_expression.hpp"
#include "harness.hpp"

namespace {

namespace cl = mrta::claims;

// Nothing throws this: every exception reaches the harness as a finding,
// except the refusals that `accepted` lets through.
struct NeverThrown {};

// Runs `body`; false when it refused the input with BadInput. Any other
// mrta::Error is a finding (a reader of text has no I/O or plugin to fail).
template <class Body>
bool accepted(Body&& body) {
  try {
    body();
    return true;
  } catch (const mrta::Error& error) {
    if (error.code() != mrta::ErrorCode::BadInput) {
      std::fprintf(stderr, "fuzz finding: mrta::Error (%s), not BadInput: %s\n",
                   std::string(mrta::error_code_name(error.code())).c_str(), error.what());
      std::abort();
    }
    return false;
  }
}

// A small deterministic generator (splitmix64) seeded from the input, so a
// finding reruns identically.
class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // 0 .. n-1
  std::uint64_t below(std::uint64_t n) { return next() % n; }
  bool one_in(std::uint64_t n) { return below(n) == 0; }

 private:
  std::uint64_t state_;
};

std::uint64_t fnv1a(std::string_view text) {
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (const char c : text) {
    hash = (hash ^ static_cast<unsigned char>(c)) * 0x100000001b3ULL;
  }
  return hash;
}

// Every allocator name an expression mentions, so that the made-up
// scenarios usually have them and the judge gets past check_claims.
void collect(const cl::ValueNode& node, std::set<std::string>& names) {
  if (!node.allocator.empty()) {
    names.insert(node.allocator);
  }
  names.insert(node.over.begin(), node.over.end());
  for (const cl::ValueNode& operand : node.operands) {
    collect(operand, names);
  }
}
void collect(const cl::ClaimNode& node, std::set<std::string>& names) {
  if (!node.allocator.empty()) {
    names.insert(node.allocator);
  }
  names.insert(node.over.begin(), node.over.end());
  for (const cl::ValueNode& value : node.values) {
    collect(value, names);
  }
  for (const cl::ClaimNode& child : node.children) {
    collect(child, names);
  }
}

// One metric's value in one run, in one of a few styles chosen per metric
// and scenario: all zero, one constant, small integers (ties are common),
// or spread-out reals; NaN now and then (an untimed run's decision time).
double metric_value(Random& random, int style, double constant) {
  if (random.one_in(32)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  switch (style) {
    case 0: return 0.0;
    case 1: return constant;
    case 2: return static_cast<double>(random.below(4));
    default: return static_cast<double>(random.below(2000001)) / 1000.0 - 1000.0;
  }
}

mrta::ClaimRuns make_runs(Random& random, const std::vector<std::string>& allocators,
                          std::size_t replications) {
  const std::size_t metrics = mrta::summary_metrics().size();
  std::vector<int> style(metrics);
  std::vector<double> constant(metrics);
  for (std::size_t k = 0; k < metrics; ++k) {
    style[k] = static_cast<int>(random.below(4));
    constant[k] = static_cast<double>(random.below(7));
  }
  mrta::ClaimRuns runs;
  runs.allocators = allocators;
  runs.values.resize(replications);
  for (auto& replication : runs.values) {
    for (std::size_t a = 0; a < allocators.size(); ++a) {
      if (random.one_in(20)) {
        replication.emplace_back(std::nullopt);  // a run that failed or is missing
        continue;
      }
      std::vector<double> values(metrics);
      for (std::size_t k = 0; k < metrics; ++k) {
        values[k] = metric_value(random, style[k], constant[k]);
      }
      replication.emplace_back(std::move(values));
    }
  }
  return runs;
}

bool valid_verdict(mrta::Verdict verdict) {
  return verdict == mrta::Verdict::holds || verdict == mrta::Verdict::fails ||
         verdict == mrta::Verdict::undecided || verdict == mrta::Verdict::invalid;
}

// With MRTA_FUZZ_PRINT set, every verdict is printed: to read a finding.
void print(const mrta::ClaimResult& r) {
  if (std::getenv("MRTA_FUZZ_PRINT") == nullptr) {
    return;
  }
  std::fprintf(
      stderr,
      "claim %s: %s n=%zu '%s' %s estimate=%.17g ci=[%.17g, %.17g] threshold=%.17g "
      "level=%.17g p=%.17g needed=%s note='%s'\n",
      r.id.c_str(), std::string(mrta::verdict_name(r.verdict)).c_str(), r.n, r.comparison.c_str(),
      r.relation.c_str(), r.estimate, r.ci_low, r.ci_high, r.threshold, r.level, r.p_value,
      r.replications_needed ? std::to_string(*r.replications_needed).c_str() : "-", r.note.c_str());
}

void check_result(const mrta::ClaimResult& r) {
  print(r);
  MRTA_FUZZ_CHECK(valid_verdict(r.verdict));
  if (r.verdict == mrta::Verdict::invalid) {
    MRTA_FUZZ_CHECK(!r.note.empty());
    MRTA_FUZZ_CHECK(!r.replications_needed.has_value());
    return;
  }
  MRTA_FUZZ_CHECK(r.note.empty());
  MRTA_FUZZ_CHECK(r.n >= 2);
  MRTA_FUZZ_CHECK(r.p_value >= 0 && r.p_value <= 1);
  MRTA_FUZZ_CHECK(r.level > 0 && r.level < 1);
  MRTA_FUZZ_CHECK(r.ci_low <= r.ci_high);
  MRTA_FUZZ_CHECK(std::isfinite(r.estimate) && std::isfinite(r.threshold));
  MRTA_FUZZ_CHECK(r.relation == ">" || r.relation == ">=" || r.relation == "<" ||
                  r.relation == "<=");
  MRTA_FUZZ_CHECK(!r.comparison.empty());
  MRTA_FUZZ_CHECK(r.replications_needed.has_value() == (r.verdict == mrta::Verdict::undecided));
  if (r.replications_needed && *r.replications_needed != mrta::ClaimResult::kNever) {
    MRTA_FUZZ_CHECK(*r.replications_needed > r.n &&
                    *r.replications_needed <= mrta::ClaimResult::kMaxReplications);
  }
  if (r.verdict == mrta::Verdict::undecided) {
    return;
  }
  // The interval agrees with the verdict (docs/claims.md, "The interval
  // reported"), up to rounding: the interval is of mean(d), the test of
  // mean(e), and the two means are summed separately.
  const double slack =
      1e-9 * std::max({1.0, std::abs(r.threshold), std::abs(r.ci_low), std::abs(r.ci_high)});
  const bool above = r.relation == ">" || r.relation == ">=";
  const bool holds = r.verdict == mrta::Verdict::holds;
  if (above == holds) {
    MRTA_FUZZ_CHECK(r.ci_low >= r.threshold - slack);
  } else {
    MRTA_FUZZ_CHECK(r.ci_high <= r.threshold + slack);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text = mrta::fuzz::text_of(data, size);
  mrta::fuzz::run<NeverThrown>([&] {
    mrta::ClaimsFile file;
    if (!accepted([&] { file = mrta::parse_claims_file(text, "fuzz.toml", "."); })) {
      return;
    }
    MRTA_FUZZ_CHECK(!file.scenarios.empty() && !file.claims.empty());
    MRTA_FUZZ_CHECK(file.confidence > 0.5 && file.confidence < 1);
    std::set<std::string> names = {"local", "auction", "pauction", "central", "dqn"};
    for (const mrta::Claim& claim : file.claims) {
      MRTA_FUZZ_CHECK(claim.parsed != nullptr);
      collect(claim.parsed->root, names);
      // The expression on its own parses as it did in the file.
      if (!accepted([&] {
            mrta::parse_claim_expression(claim.expression, mrta::SourceLocation{"e", 1, 1, "e"});
          })) {
        mrta::fuzz::finding("parse_claim_expression refused an expression the file reader took");
      }
    }

    Random random(fnv1a(text));
    // Scenarios of one reading usually share their replications; now and
    // then one has fewer (the judge reads the common ones).
    // 0 to 6 replications, mostly enough (4 to 6) for an interval.
    const std::size_t replications = random.one_in(4) ? random.below(7) : 4 + random.below(3);
    std::map<std::string, std::vector<std::string>, std::less<>> allocators;
    mrta::ClaimData runs;
    for (const mrta::ClaimsScenario& scenario : file.scenarios) {
      // Now and then a scenario lacks one of the names, for check_claims
      // to refuse.
      std::vector<std::string> list(names.begin(), names.end());
      if (random.one_in(8)) {
        list.erase(list.begin() + static_cast<std::ptrdiff_t>(random.below(list.size())));
      }
      allocators[scenario.id] = list;
      runs[scenario.id] =
          make_runs(random, list, random.one_in(8) ? random.below(7) : replications);
    }
    if (!accepted([&] { mrta::check_claims(file, allocators); })) {
      return;
    }
    std::vector<mrta::ClaimResult> results;
    // The allocators were accepted: judging refuses nothing.
    if (!accepted([&] { results = mrta::judge_claims(file, runs); })) {
      mrta::fuzz::finding("judge_claims refused what check_claims accepted");
    }
    MRTA_FUZZ_CHECK(results.size() == file.claims.size());
    for (std::size_t i = 0; i < results.size(); ++i) {
      MRTA_FUZZ_CHECK(results[i].id == file.claims[i].id);
      check_result(results[i]);
    }
  });
  return 0;
}
