// Result files: summary.json and cycles.csv, written atomically.
#ifndef MRTA_OUTPUT_HPP
#define MRTA_OUTPUT_HPP

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "scenario.hpp"
#include "simulation.hpp"

namespace mrta {

// Writes `content` to a temporary file beside `path`, flushes it, then
// renames it over `path`: a reader sees the old file or the new one, never
// half of one. Throws std::runtime_error naming the path.
void write_atomically(const std::filesystem::path& path, const std::string& content);

struct RunReport {
  const Scenario* scenario = nullptr;
  std::uint64_t seed = 0;
  std::vector<AllocatorResult> results;       // in the order they were listed
  std::map<std::string, std::string> errors;  // allocator -> message, for runs that failed
};

std::string summary_json(const RunReport& report);
std::string cycles_csv(const RunReport& report);
// A human-readable table of the window results.
std::string results_table(const RunReport& report);

}  // namespace mrta

#endif  // MRTA_OUTPUT_HPP
