// mrtasim.claims (docs/python.md, "Claims"): the claims of a claims file
// judged by the same study as `mrtasim claims` (mrta::run_claims,
// docs/claims.md), and its outcome as the dict Python gets.
#ifndef MRTASIM_PYTHON_CLAIMS_HPP
#define MRTASIM_PYTHON_CLAIMS_HPP

#include <mrta/claims.hpp>

#include <pybind11/pybind11.h>

#include <atomic>
#include <cstddef>
#include <mutex>
#include <string>
#include <vector>

namespace mrtasim_python {

// What a study tells its caller while it runs on a thread without the GIL:
// its warnings are kept (the dict's `warnings`, which mrtasim.claims warns
// of), the runs made and reused counted, and with `progress` a line on
// stderr per scenario and at every tenth of its runs, as mrtasim.sweep's.
class ClaimsNews final : public mrta::ClaimsListener {
 public:
  explicit ClaimsNews(bool progress) : progress_(progress) {}
  void warning(const std::string& text) override;
  void scenario(const std::string& id, std::size_t runs, std::size_t done) override;
  // For ClaimsSettings.run.progress (empty without `progress`).
  mrta::ProgressCallback progress_callback();

  std::vector<std::string> warnings() const;
  std::size_t to_run() const { return to_run_; }
  std::size_t reused() const { return reused_; }

 private:
  bool progress_;
  mutable std::mutex mutex_;
  std::vector<std::string> warnings_;
  std::size_t to_run_ = 0;
  std::size_t reused_ = 0;
  // The tenth of the current scenario's runs last printed: each scenario's
  // campaign counts its own runs from 1.
  std::atomic<std::size_t> decile_{0};
};

// The outcome as {out, keys, readings, nearest_reading, failures, missing,
// completed, stopped_by, to_run, reused, warnings}; `file` gives the
// claims' texts.
pybind11::dict claims_outcome_dict(const mrta::ClaimsFile& file, const mrta::ClaimsOutcome& outcome,
                                   const ClaimsNews& news);

}  // namespace mrtasim_python

#endif  // MRTASIM_PYTHON_CLAIMS_HPP
