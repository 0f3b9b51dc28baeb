// L-Bound (`local`), model section 6.1: no communication. Each robot goes
// through its queue in order, runs every task that fits and postpones the
// rest. This file is also the example of docs/plugin-guide.md.
#include <mrta/policy.hpp>

namespace {

class Local {
 public:
  static constexpr mrta::PluginInfo info{"local", "L-Bound: run what fits, postpone the rest",
                                         "1.0"};

  explicit Local(const mrta::Config& /*config*/) {}

  void robot_turn(mrta::Turn& turn) {
    // pending() is already in queue order: priority, deadline, arrival.
    // Into a buffer kept between turns, so a turn allocates nothing.
    for (const mrta_task& task : turn.pending(pending_)) {
      if (turn.fits(task)) {
        turn.run(task);
      } else {
        turn.postpone(task);  // fails it when its deadline is reached
      }
    }
  }

 private:
  std::vector<mrta_task> pending_;
};

}  // namespace

MRTA_REGISTER_ALLOCATOR(Local)
