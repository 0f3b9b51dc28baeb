// The resident memory a benchmark's runs add, for the memory panels of
// bench/scaling.py: Linux's peak resident set (VmHWM) is reset before the
// runs (`echo 5 > /proc/self/clear_refs`) and read after them, and the
// resident set before them (the scenario, the trace held for every
// iteration, the process itself) is taken off. So it is what a run holds
// at its peak: the tasks alive, the robots, the per-cycle records.
#ifndef MRTASIM_BENCH_RESIDENT_HPP
#define MRTASIM_BENCH_RESIDENT_HPP

#include <malloc.h>

#include <fstream>
#include <optional>
#include <string>

namespace bench {

// A field of /proc/self/status in KiB ("VmRSS", "VmHWM"), if there is one.
inline std::optional<double> status_kib(const std::string& field) {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind(field + ":", 0) == 0) {
      return std::stod(line.substr(field.size() + 1));
    }
  }
  return std::nullopt;
}

// Resets the peak to the current resident set; false where that is not
// possible (not Linux, or a kernel older than 4.0).
inline bool reset_peak_resident() {
  std::ofstream clear("/proc/self/clear_refs");
  clear << "5";
  clear.flush();
  return static_cast<bool>(clear);
}

// Measures the resident memory added between its construction and peak_mib().
// The heap's free pages are given back first: what earlier benchmarks of the
// process freed would otherwise be reused without counting.
class AddedResident {
 public:
  AddedResident() : valid_(trimmed_and_reset()), before_(status_kib("VmRSS")) {}
  // MiB added at the peak, or nullopt when it cannot be measured here.
  [[nodiscard]] std::optional<double> peak_mib() const {
    const std::optional<double> peak = status_kib("VmHWM");
    if (!valid_ || !before_ || !peak) {
      return std::nullopt;
    }
    return (*peak - *before_) / 1024.0;
  }

 private:
  static bool trimmed_and_reset() {
    malloc_trim(0);
    return reset_peak_resident();
  }
  bool valid_;
  std::optional<double> before_;
};

}  // namespace bench

#endif  // MRTASIM_BENCH_RESIDENT_HPP
