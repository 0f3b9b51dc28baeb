// Claims you can check (docs/claims.md): a claims file of named claims over
// the metrics of allocators in scenarios, each judged from the paired
// per-replication values as holding, failing or undecided, with Holm's
// correction over the file; and the study that runs what the claims need
// (one sweep campaign per scenario, so it resumes and reuses finished runs)
// and repeats the verdicts over a grid of modelling choices.
#ifndef MRTA_CLAIMS_HPP
#define MRTA_CLAIMS_HPP

#include <mrta/engine.hpp>
#include <mrta/error.hpp>
#include <mrta/export.hpp>
#include <mrta/plugins.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace mrta {

enum class Verdict { holds, fails, undecided, invalid };
// "holds", "fails", "undecided", "invalid".
MRTA_API std::string_view verdict_name(Verdict verdict);

// A claim's expression, parsed (the grammar of docs/claims.md).
class ClaimExpression;

// Parses an expression. `where` locates its first character (file, line,
// column: an error names the line and column of the offending character),
// `key` names it in messages. Throws mrta::Error (BadInput).
MRTA_API std::shared_ptr<const ClaimExpression> parse_claim_expression(std::string_view text,
                                                                       const SourceLocation& where);
// A scenario of the file: a scenario file run by the study, or the result
// directory of an earlier run or sweep, read as it is.
struct ClaimsScenario {
  std::string id;
  std::filesystem::path file;          // the scenario file, or empty
  std::vector<std::string> overrides;  // its `set` values, "key.path=value"
  std::filesystem::path results;       // a result directory, or empty
  SourceLocation where;                // of its table
};

struct ClaimMargin {
  double value = 0;       // >= 0: in the metric's units, or a fraction of |right side|
  bool relative = false;  // given as "P%" (value = P / 100)
};

struct Claim {
  std::string id;
  std::string text;
  std::string scenario;  // the id of its scenario
  std::string expression;
  ClaimMargin margin;
  SourceLocation where;  // of the expression's first character
  std::shared_ptr<const ClaimExpression> parsed;
};

struct ClaimsFile {
  std::filesystem::path path;
  std::string name;                          // [study] name, default the file's stem
  std::optional<std::int64_t> replications;  // [study] replications
  double confidence = 0.95;                  // [study] confidence
  std::vector<ClaimsScenario> scenarios;
  std::vector<Claim> claims;
};

// Reads and checks a claims file (every expression parsed). Throws
// mrta::Error (BadInput) naming the file, line, column and key.
MRTA_API ClaimsFile read_claims_file(const std::filesystem::path& path);
// The same from text; relative paths are taken relative to `base`.
MRTA_API ClaimsFile parse_claims_file(std::string_view text, const std::string& source_name,
                                      const std::filesystem::path& base);

// The runs of one scenario that the claims read: values[r][a] is allocator
// a's metrics (summary_metrics() order) in replication r, nullopt when that
// run is missing or failed. A metric that a run lacks (an untimed run's
// decision time) is NaN.
struct ClaimRuns {
  std::vector<std::string> allocators;
  std::vector<std::vector<std::optional<std::vector<double>>>> values;
};
using ClaimData = std::map<std::string, ClaimRuns, std::less<>>;  // by scenario id

// Checks that every allocator and scenario the claims name exists (the
// allocators of each scenario given), before anything runs. Throws
// mrta::Error (BadInput) with the position in the expression.
MRTA_API void check_claims(
    const ClaimsFile& file,
    const std::map<std::string, std::vector<std::string>, std::less<>>& allocators_by_scenario);

// One claim judged (docs/claims.md, "Verdicts").
struct ClaimResult {
  std::string id;
  Verdict verdict = Verdict::invalid;
  std::size_t n = 0;  // replications where every run the claim reads finished
  std::string
      comparison;        // the deciding comparison, e.g. "cpu_payload[dqn] > cpu_payload[central]"
  std::string relation;  // ">", ">=", "<" or "<=": estimate against threshold
  double estimate = 0;   // mean of left - right over the n replications
  double ci_low = 0;     // its interval at `level`
  double ci_high = 0;
  double threshold = 0;  // the margin in the units of the difference (negated for < and <=)
  double level = 0;      // the confidence of the interval (Holm's level of the claim)
  double p_value = 1;    // min(p+, p-), before the correction
  // For an undecided claim: the replications that would likely decide it;
  // kNever when none up to kMaxReplications would.
  std::optional<std::uint64_t> replications_needed;
  std::string note;  // why a claim is invalid
  static constexpr std::uint64_t kNever = UINT64_MAX;
  static constexpr std::uint64_t kMaxReplications = 10'000'000;
};

// Judges every claim of the file on `data` (one reading: one family for
// Holm's correction), in file order.
MRTA_API std::vector<ClaimResult> judge_claims(const ClaimsFile& file, const ClaimData& data);

// ---- The study: runs what the claims need, judges, writes ----

struct ClaimsSettings {
  std::filesystem::path out;                 // default: results/<name>-claims
  std::optional<std::int64_t> replications;  // overrides [study] replications
  std::vector<std::string> vary;             // the sweep grammar (docs/sweeps.md)
  std::vector<std::string> zip;
  std::string where;
  bool force = false;  // redo runs made from other inputs
  std::size_t jobs = 0;
  bool contain_failures = true;
  std::uint64_t max_memory = 0;
  RunSettings run;  // timing off by default, as for a sweep
  ClaimsSettings() { run.timing = false; }
};

// What a study tells its user while it works (every member ignores it by default).
struct ClaimsListener {
  virtual ~ClaimsListener() = default;
  virtual void warning(const std::string& /*text*/) {}
  // Scenario `id` is about to run `runs` runs (its progress callback then counts them).
  virtual void scenario(const std::string& /*id*/, std::size_t /*runs*/, std::size_t /*done*/) {}
  virtual void scenario_finished(const std::string& /*id*/) {}
};

struct ClaimsReading {
  std::vector<std::string> values;  // per varied key, as written
  std::size_t changes = 0;          // choices (keys, or --zip groups) that differ from point 0
  // When changes == 1: that choice, "key=value" ("k1=v1 & k2=v2" for a --zip group).
  std::string changed;
  std::vector<ClaimResult> results;
  std::array<std::size_t, 4> verdicts{};  // how many results have each Verdict
};

// One claim over every reading (sensitivity.csv).
struct ClaimSensitivity {
  std::array<std::size_t, 4> verdicts{};  // readings giving each Verdict
  // The readings one choice away from point 0 that give another verdict:
  // (their point, its verdict there).
  std::vector<std::pair<std::size_t, Verdict>> flipped_by;
};

struct ClaimsOutcome {
  std::vector<std::string> keys;        // the varied keys
  std::vector<ClaimsReading> readings;  // per point; point 0 is the reference
  // The point of fewest changes where every claim holds (ties: the first);
  // nullopt when there is none.
  std::optional<std::size_t> nearest_reading;
  std::vector<ClaimSensitivity> sensitivity;  // per claim, in file order
  std::vector<std::string> failures;          // failed allocator runs
  std::size_t missing = 0;                    // runs not finished (interrupted)
  bool completed = true;
  std::string stopped_by;  // why the runs could not go on, "" when they did
  std::filesystem::path out;
};

// Prepares every scenario (refusing bad input before anything runs),
// checks the claims against their allocators, runs or reuses the runs,
// judges every claim at every point and writes the files of docs/claims.md.
// Throws mrta::Error (BadInput) for bad input.
MRTA_API ClaimsOutcome run_claims(const ClaimsFile& file, const PluginRegistry& plugins,
                                  const ClaimsSettings& settings,
                                  ClaimsListener* listener = nullptr);

}  // namespace mrta

#endif  // MRTA_CLAIMS_HPP
