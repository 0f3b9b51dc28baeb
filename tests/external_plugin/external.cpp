// A third-party allocator: runs the smallest tasks first (or the largest,
// with `largest_first = true`); what does not fit is postponed by the host.
#include <mrta/policy.hpp>

#include <algorithm>

namespace {

class External {
 public:
  static constexpr mrta::PluginInfo info{"external", "smallest tasks first", "0.1"};
  static constexpr mrta_param_spec params[] = {
      {"largest_first", MRTA_PARAM_BOOL, "false", "run the largest tasks first instead"}};

  explicit External(const mrta::Config& config) : largest_(config.get("largest_first", false)) {}

  void robot_turn(mrta::Turn& turn) {
    auto tasks = turn.pending();
    std::stable_sort(tasks.begin(), tasks.end(), [this](const mrta_task& a, const mrta_task& b) {
      return largest_ ? a.cpu + a.mem > b.cpu + b.mem : a.cpu + a.mem < b.cpu + b.mem;
    });
    for (const mrta_task& task : tasks) {
      if (turn.fits(task)) {
        turn.run(task);
      }
    }
  }

 private:
  bool largest_;
};

}  // namespace

MRTA_REGISTER_ALLOCATOR(External)
