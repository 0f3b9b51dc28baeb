// mrtasim.claims: the outcome of mrta::run_claims as Python sees it
// (docs/python.md, "Claims"): the fields of claims.csv (docs/claims.md,
// "Output"), numbers as numbers, none where the file leaves them empty.
#include "claims.hpp"

#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace py = pybind11;

namespace mrtasim_python {
namespace {

// Text from C++ as str whatever its bytes (a plugin's message in a
// failure, a path): an undecodable byte must not turn the outcome into an
// error.
py::str text(const std::string& bytes) {
  return py::reinterpret_steal<py::str>(
      PyUnicode_DecodeUTF8(bytes.data(), static_cast<Py_ssize_t>(bytes.size()), "replace"));
}

py::object number_or_none(double value, bool present) {
  return present ? py::object(py::float_(value)) : py::object(py::none());
}

py::dict claim_dict(const mrta::ClaimResult& r, const std::string& claim_text) {
  // An invalid claim has no estimate, interval, threshold or p-value
  // (docs/claims.md, "Verdicts"): None, where claims.csv leaves them empty.
  const bool judged = r.verdict != mrta::Verdict::invalid;
  py::dict d;
  d["id"] = text(r.id);
  d["verdict"] = py::str(std::string(mrta::verdict_name(r.verdict)));
  d["n"] = r.n;
  d["comparison"] = text(r.comparison);
  d["relation"] = py::str(r.relation);
  d["estimate"] = number_or_none(r.estimate, judged);
  d["ci_low"] = number_or_none(r.ci_low, judged);
  d["ci_high"] = number_or_none(r.ci_high, judged);
  d["threshold"] = number_or_none(r.threshold, judged);
  d["level"] = number_or_none(r.level, judged);
  d["p_value"] = number_or_none(r.p_value, judged);
  if (!r.replications_needed) {
    d["replications_needed"] = py::none();
  } else if (*r.replications_needed == mrta::ClaimResult::kNever) {
    // No n up to kMaxReplications decides it: claims.csv's "inf".
    d["replications_needed"] = py::float_(std::numeric_limits<double>::infinity());
  } else {
    d["replications_needed"] = py::int_(*r.replications_needed);
  }
  d["note"] = text(r.note);
  d["text"] = text(claim_text);
  return d;
}

}  // namespace

void ClaimsNews::warning(const std::string& text) {
  const std::lock_guard lock(mutex_);
  warnings_.push_back(text);
}

void ClaimsNews::scenario(const std::string& id, std::size_t runs, std::size_t done) {
  {
    const std::lock_guard lock(mutex_);
    to_run_ += runs;
    reused_ += done;
  }
  decile_ = 0;
  if (progress_) {
    std::fprintf(stderr, "mrtasim: scenario %s: %zu runs to make, %zu reused\n", id.c_str(), runs,
                 done);
  }
}

mrta::ProgressCallback ClaimsNews::progress_callback() {
  if (!progress_) {
    return {};
  }
  // The campaign calls it under a lock of its own, one call at a time.
  return [this](const mrta::ProgressUpdate& update) {
    const std::size_t decile = update.done * 10 / update.total;
    if (decile > decile_ || update.done == update.total) {
      decile_ = decile;
      std::fprintf(stderr, "mrtasim: %zu/%zu runs\n", update.done, update.total);
    }
  };
}

std::vector<std::string> ClaimsNews::warnings() const {
  const std::lock_guard lock(mutex_);
  return warnings_;
}

py::dict claims_outcome_dict(const mrta::ClaimsFile& file, const mrta::ClaimsOutcome& outcome,
                             const ClaimsNews& news) {
  py::dict d;
  d["out"] = text(outcome.out.string());
  d["keys"] = outcome.keys;
  py::list readings;
  for (const mrta::ClaimsReading& reading : outcome.readings) {
    py::dict r;
    r["values"] = reading.values;
    r["changes"] = reading.changes;
    py::list claims;
    for (std::size_t i = 0; i < reading.results.size(); ++i) {
      claims.append(claim_dict(reading.results[i],
                               i < file.claims.size() ? file.claims[i].text : std::string()));
    }
    r["claims"] = claims;
    readings.append(r);
  }
  d["readings"] = readings;
  d["nearest_reading"] = outcome.nearest_reading ? py::object(py::int_(*outcome.nearest_reading))
                                                 : py::object(py::none());
  py::list failures;
  for (const std::string& failure : outcome.failures) {
    failures.append(text(failure));
  }
  d["failures"] = failures;
  d["missing"] = outcome.missing;
  d["completed"] = outcome.completed;
  d["stopped_by"] =
      outcome.stopped_by.empty() ? py::object(py::none()) : py::object(text(outcome.stopped_by));
  d["to_run"] = news.to_run();
  d["reused"] = news.reused();
  py::list warnings;
  for (const std::string& warning : news.warnings()) {
    warnings.append(text(warning));
  }
  d["warnings"] = warnings;
  return d;
}

}  // namespace mrtasim_python
