// The member functions of mrta::Diagnostics (mrta/results.hpp): counting
// and describing what a run noticed about the allocator's behaviour.
#include <fmt/format.h>

#include <cstring>

#include <mrta/results.hpp>

#include "simulation.hpp"

namespace mrta {

std::uint64_t Diagnostics::refused_total() const {
  std::uint64_t total = 0;
  for (const std::uint64_t count : refused) {
    total += count;
  }
  return total;
}

void Diagnostics::merge(const Diagnostics& other, std::size_t replication) {
  for (std::size_t i = 0; i < kCodes; ++i) {
    refused[i] += other.refused[i];
  }
  if (!first_refusal && other.first_refusal) {
    first_refusal = other.first_refusal;
    first_refusal->replication = replication;
  }
  offers_without_answer += other.offers_without_answer;
}

std::vector<std::string> Diagnostics::warnings(const std::string& allocator,
                                               std::size_t runs) const {
  std::vector<std::string> lines;
  const std::string over = runs > 1 ? fmt::format(" over {} replications", runs) : std::string();
  if (const std::uint64_t total = refused_total(); total > 0) {
    std::string counts;
    // Most negative last, as the header lists them; the unknown ones at the end.
    for (std::size_t i = 1; i <= kCodes; ++i) {
      const std::size_t code = i % kCodes;
      if (refused[code] > 0) {
        counts += fmt::format("{}{} {}", counts.empty() ? "" : ", ",
                              code == 0 ? std::string("other statuses")
                                        : status_name(-static_cast<mrta_status>(code)),
                              refused[code]);
      }
    }
    std::string first;
    if (first_refusal) {
      const Refusal& f = *first_refusal;
      const std::string turn = std::strcmp(f.turn, "coordinator") == 0
                                   ? fmt::format("the coordinator turn of area {}", f.area)
                               : std::strcmp(f.turn, "answer") == 0
                                   ? fmt::format("robot {}'s answer to an offer", f.robot)
                                   : fmt::format("robot {}'s turn", f.robot);
      first = fmt::format(
          "; the first: {} ({}) in {} at cycle {}{}", f.service, status_name(f.status), turn,
          f.cycle, runs > 1 ? fmt::format(" of replication {}", f.replication) : std::string());
    }
    lines.push_back(fmt::format("allocator '{}' made {} request{} the host refused{} ({}){}",
                                allocator, total, total == 1 ? "" : "s", over, counts, first));
  }
  if (offers_without_answer > 0) {
    lines.push_back(
        fmt::format("allocator '{}' offered {} task{}{} but has no answer: no robot can bid",
                    allocator, offers_without_answer, offers_without_answer == 1 ? "" : "s", over));
  }
  return lines;
}

}  // namespace mrta
