// How every result file prints a number: fixed precision keeps the files
// byte-identical across runs and machines.
#ifndef MRTA_NUMBERS_HPP
#define MRTA_NUMBERS_HPP

#include <fmt/format.h>

#include <cstddef>
#include <string>

#include <mrta/results.hpp>

namespace mrta {

inline std::string number(double value) {
  return fmt::format("{:.6f}", value);
}

// Statistics: fixed precision, and -0 printed as 0.
inline std::string stat_number(double value) {
  return number(value == 0 ? 0.0 : value);
}

// The value of summary metric k: a count without decimals, the rest with 6.
inline std::string metric_text(std::size_t k, double value) {
  return summary_metrics()[k].integer ? fmt::format("{:.0f}", value) : number(value);
}

}  // namespace mrta

#endif  // MRTA_NUMBERS_HPP
