// `mrtasim claims`: judges the claims of a claims file, running (or
// reusing) what they need, and repeats the verdicts over --vary readings
// (docs/claims.md).
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <mrta/claims.hpp>
#include <mrta/mrtasim.hpp>

#include "cli.hpp"
#include "progress.hpp"

namespace mrtasim {
namespace {

constexpr const char* kSynopsis =
    "usage: mrtasim claims CLAIMS_FILE [--replications N] [--vary KEY=VALUES]... [--zip K1,K2]...\n"
    "                      [--where EXPR] [--jobs J] [--max-memory SIZE] [--out DIR] [--force]\n"
    "\n"
    "Judges every claim of CLAIMS_FILE (TOML: [study], [scenarios.<id>], [[claim]]) from the\n"
    "paired per-replication results of its scenarios: holds, fails or undecided at the file's\n"
    "confidence (default 95%) with Holm's correction over the file's claims, and for an\n"
    "undecided claim the replications that would likely decide it. Each scenario runs as a\n"
    "sweep campaign in DIR/<id>/: running the command again reuses the finished runs.\n"
    "--vary (the grammar of mrtasim sweep; give each key's reference value first) judges the\n"
    "claims at every reading and writes sensitivity.csv and readings.csv.\n"
    "Writes DIR/claims.csv (default DIR: results/<study name>-claims). See docs/claims.md.\n"
    "Example expressions: 'argmax(completed_window) == auction',\n"
    "'failed_1[dqn] < failed_1[auction]', 'all[auction, pauction](transfers_succeeded@range_all\n"
    "> transfers_succeeded)'.";

struct Listener final : mrta::ClaimsListener {
  explicit Listener(bool quiet) : quiet(quiet) {}
  void warning(const std::string& text) override {
    if (!quiet) {
      std::cerr << "mrtasim: " << text << "\n";
    }
  }
  void scenario(const std::string& id, std::size_t runs, std::size_t done) override {
    if (!quiet) {
      std::cerr << fmt::format("mrtasim: scenario {}: {} runs to make, {} reused\n", id, runs,
                               done);
    }
    progress.emplace(runs, !quiet);
    if (!caught) {
      caught = true;
      catch_stop_signals(token);
    }
  }
  void scenario_finished(const std::string& /*id*/) override {
    if (progress) {
      progress->finish();
      progress.reset();
    }
  }
  ~Listener() override {
    if (caught) {
      release_stop_signals();
    }
  }
  Listener(const Listener&) = delete;
  Listener& operator=(const Listener&) = delete;
  bool quiet;
  bool caught = false;
  mrta::CancellationToken token;  // what Ctrl-C stops
  std::optional<Progress> progress;
};

std::string two_digits(double value) {
  return fmt::format("{:.4g}", value);
}

std::string interval_text(const mrta::ClaimResult& r) {
  if (r.verdict == mrta::Verdict::invalid) {
    return "-";
  }
  return fmt::format("{} [{}, {}] {} {}", two_digits(r.estimate), two_digits(r.ci_low),
                     two_digits(r.ci_high), r.relation, two_digits(r.threshold));
}

std::string needed_text(const mrta::ClaimResult& r) {
  if (!r.replications_needed) {
    return "";
  }
  return *r.replications_needed == mrta::ClaimResult::kNever
             ? std::string("none up to 10^7")
             : fmt::format("~{}", *r.replications_needed);
}

void print_table(const mrta::ClaimsReading& reading) {
  std::vector<std::array<std::string, 6>> rows;
  rows.push_back(
      {"claim", "verdict", "n", "deciding comparison", "mean difference [interval]", "to decide"});
  for (const mrta::ClaimResult& r : reading.results) {
    rows.push_back({r.id, std::string(mrta::verdict_name(r.verdict)), fmt::format("{}", r.n),
                    r.verdict == mrta::Verdict::invalid ? r.note : r.comparison, interval_text(r),
                    needed_text(r)});
  }
  std::array<std::size_t, 6> width{};
  for (const auto& row : rows) {
    for (std::size_t c = 0; c < row.size(); ++c) {
      width[c] = std::max(width[c], row[c].size());
    }
  }
  for (const auto& row : rows) {
    std::string line;
    for (std::size_t c = 0; c < row.size(); ++c) {
      line += fmt::format("{:<{}}", row[c], c + 1 < row.size() ? width[c] + 2 : 0);
    }
    while (!line.empty() && line.back() == ' ') {
      line.pop_back();
    }
    std::cout << line << "\n";
  }
}

std::string point_text(const mrta::ClaimsOutcome& outcome, std::size_t p) {
  std::vector<std::string> parts;
  for (std::size_t k = 0; k < outcome.keys.size(); ++k) {
    parts.push_back(fmt::format("{}={}", outcome.keys[k], outcome.readings[p].values[k]));
  }
  return fmt::format("point {} ({})", p, fmt::join(parts, ", "));
}

void print_sensitivity(const mrta::ClaimsFile& file, const mrta::ClaimsOutcome& outcome) {
  const mrta::ClaimsReading& reference = outcome.readings.front();
  std::cout << fmt::format("\nsensitivity over {} readings (reference: {}):\n",
                           outcome.readings.size(), point_text(outcome, 0));
  for (std::size_t i = 0; i < file.claims.size(); ++i) {
    const mrta::ClaimSensitivity& s = outcome.sensitivity[i];
    std::vector<std::string> flips;
    for (const auto& [point, verdict] : s.flipped_by) {
      flips.push_back(
          fmt::format("{} {}", outcome.readings[point].changed, mrta::verdict_name(verdict)));
    }
    std::cout << fmt::format(
        "  {}: {} at the reference; holds at {}, fails at {}, undecided at "
        "{}, invalid at {}{}\n",
        file.claims[i].id, mrta::verdict_name(reference.results[i].verdict), s.verdicts[0],
        s.verdicts[1], s.verdicts[2], s.verdicts[3],
        flips.empty() ? std::string("; no single choice changes it")
                      : fmt::format("; changed by one choice: {}", fmt::join(flips, ", ")));
  }
  if (outcome.nearest_reading) {
    std::cout << fmt::format("every claim holds at {}, {} choice{} from the reference\n",
                             point_text(outcome, *outcome.nearest_reading),
                             outcome.readings[*outcome.nearest_reading].changes,
                             outcome.readings[*outcome.nearest_reading].changes == 1 ? "" : "s");
  } else {
    std::size_t most = 0;
    for (const mrta::ClaimsReading& reading : outcome.readings) {
      most = std::max(most, reading.verdicts[0]);
    }
    std::vector<std::string> best;
    for (std::size_t p = 0; p < outcome.readings.size() && best.size() < 5; ++p) {
      if (outcome.readings[p].verdicts[0] == most) {
        best.push_back(fmt::format("{}", p));
      }
    }
    std::cout << fmt::format(
        "no reading makes every claim hold: at most {} of {} hold together (points {})\n", most,
        file.claims.size(), fmt::join(best, ", "));
  }
}

}  // namespace

int command_claims(const std::vector<std::string>& argv) {
  std::string claims_path;
  mrta::ClaimsSettings settings;
  std::string out;
  bool quiet = false;
  bool check_invariants = false;
  bool in_process = false;
  po::options_description options("claims options");
  options.add_options()("claims", po::value(&claims_path), "claims file (TOML)")(
      "vary", po::value(&settings.vary)->composing(),
      "a modelling choice to vary: --vary KEY=VALUES, reference value first (repeatable; the "
      "readings are their product)")("zip", po::value(&settings.zip)->composing(),
                                     "varied keys that go together, element by element")(
      "where", po::value(&settings.where), "keep only the readings where EXPR is true")(
      "out,o", po::value(&out), "result directory (default: results/<study name>-claims)")(
      "force", po::bool_switch(&settings.force),
      "redo the runs of DIR made by another mrtasim version or from other inputs; otherwise "
      "they are refused")("check-invariants", po::bool_switch(&check_invariants),
                          "check the model's invariants after every cycle")(
      "in-process", po::bool_switch(&in_process), kInProcessHelp)(
      "quiet,q", po::bool_switch(&quiet), "print nothing but errors (and no progress)");
  add_replications_option(options);
  add_memory_option(options);
  add_jobs_option(options,
                  "runs in parallel (default: the number of hardware threads); the results do not "
                  "depend on it");
  po::positional_options_description positional;
  positional.add("claims", 1);
  po::variables_map vm;
  if (!parse(argv, kSynopsis, options, positional, vm)) {
    return kExitOk;
  }
  if (claims_path.empty()) {
    bad_input("claims: give a CLAIMS_FILE (e.g. mrtasim claims studies/published.toml)");
  }
  settings.jobs = jobs_option(vm);
  settings.max_memory = memory_limit(vm);
  settings.replications = replications_option(vm);
  settings.contain_failures = !in_process;
  settings.run.check_invariants = check_invariants;
  settings.out = out;
  const mrta::ClaimsFile file = mrta::read_claims_file(claims_path);
  const mrta::PluginRegistry plugins;
  Listener listener(quiet);
  settings.run.progress = [&listener](const mrta::ProgressUpdate& /*update*/) {
    if (listener.progress) {
      listener.progress->done();
    }
  };
  listener.token = settings.run.cancel;
  const mrta::ClaimsOutcome outcome = mrta::run_claims(file, plugins, settings, &listener);
  if (listener.progress) {
    listener.progress->finish();
  }
  if (!outcome.stopped_by.empty()) {
    std::cerr << fmt::format(
        "mrtasim: {}\nmrtasim: stopped; the finished runs are kept: run the same command again "
        "to resume\n",
        outcome.stopped_by);
    return kExitIoError;
  }
  if (!outcome.completed) {
    std::cerr << "mrtasim: interrupted before every run finished: no claim judged; run the same "
                 "command again to resume\n";
    return kExitInterrupted;
  }
  constexpr std::size_t kShown = 10;
  for (std::size_t i = 0; i < std::min(kShown, outcome.failures.size()); ++i) {
    std::cerr << "mrtasim: failed: " << outcome.failures[i] << "\n";
  }
  if (outcome.failures.size() > kShown) {
    std::cerr << fmt::format("mrtasim: ... and {} more failed runs\n",
                             outcome.failures.size() - kShown);
  }
  bool invalid = false;
  for (const mrta::ClaimsReading& reading : outcome.readings) {
    for (const mrta::ClaimResult& r : reading.results) {
      invalid = invalid || r.verdict == mrta::Verdict::invalid;
    }
  }
  if (!quiet) {
    if (outcome.readings.size() > 1) {
      std::cout << fmt::format("at the reference reading, {}:\n", point_text(outcome, 0));
    }
    print_table(outcome.readings.front());
    if (outcome.readings.size() > 1) {
      print_sensitivity(file, outcome);
    }
    std::cout << fmt::format("wrote {}{}\n", (outcome.out / "claims.csv").string(),
                             outcome.readings.size() > 1 || !settings.vary.empty()
                                 ? ", sensitivity.csv and readings.csv"
                                 : "");
  }
  return outcome.failures.empty() && outcome.missing == 0 && !invalid ? kExitOk : kExitRunFailed;
}

}  // namespace mrtasim
