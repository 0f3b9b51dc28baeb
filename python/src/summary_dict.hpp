// A run's summary as Python sees it, the same for mrtasim.Result and the
// environment's episodes: runs.csv's metrics for the scenario's extensions
// (shown_metrics), in its order, integer counts as int, the wall-clock
// metrics None when the run was not timed.
#ifndef MRTASIM_PYTHON_SUMMARY_DICT_HPP
#define MRTASIM_PYTHON_SUMMARY_DICT_HPP

#include <mrta/results.hpp>
#include <mrta/scenario.hpp>

#include <pybind11/pybind11.h>

#include <cstdint>
#include <vector>

namespace mrtasim_python {

inline pybind11::dict summary_dict(const mrta::AllocatorResult& run, std::uint32_t extensions) {
  pybind11::dict out;
  const auto& metrics = mrta::summary_metrics();
  const std::vector<double> values = mrta::metric_values(run.summary);
  for (const std::size_t k : mrta::shown_metrics(extensions)) {
    if (metrics[k].timing && !run.summary.timed) {
      out[metrics[k].name] = pybind11::none();
    } else if (metrics[k].integer) {
      out[metrics[k].name] = static_cast<std::int64_t>(values[k]);
    } else {
      out[metrics[k].name] = values[k];
    }
  }
  return out;
}

}  // namespace mrtasim_python

#endif  // MRTASIM_PYTHON_SUMMARY_DICT_HPP
