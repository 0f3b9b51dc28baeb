// Plugin code in a forked child process, for the checks made before
// anything runs (probe_allocator): a plugin that crashes or calls exit()
// there must be refused with a message, not end mrtasim.
#ifndef MRTA_CHILD_CALL_HPP
#define MRTA_CHILD_CALL_HPP

#include <cstddef>
#include <functional>
#include <optional>
#include <span>
#include <string>

namespace mrta {

// "SIGSEGV (segmentation fault)": a signal's name and description.
std::string signal_text(int signal);

// One piece of plugin code to run in a child: `who` and `what` name it in
// the messages ("<who>: <what> crashed: ...").
struct ChildCall {
  std::function<void()> body;
  std::string who;
  std::string what;
};

// Forks, runs `body` in the child and waits for it. Returns when `body`
// returned. Throws ScenarioError with the exception's message when `body`
// threw, and a ScenarioError "<who>: <what> crashed: SIGSEGV (...)" or
// "<who>: the plugin called exit(N) during <what>" when the child died
// otherwise. REQUIRES: no other thread of this process holds a lock that
// `body` needs (call it before any worker thread starts).
void call_in_child(const std::function<void()>& body, const std::string& who,
                   const std::string& what);

// What became of calls[0], calls[1], ... run in that order in one child.
struct ChildCallsOutcome {
  std::size_t returned = 0;  // the calls known to have returned, from the first on
  // The message of calls[returned], which threw (the child stopped there).
  std::optional<std::string> thrown;
  // The child died (a crash, exit(), no fork) before it had answered for
  // every call: calls[returned] was running, or, when every call returned
  // and the child died afterwards, returned is 0 and nothing is known.
  bool died = false;
  // For a death: the message for calls[returned] as call_in_child gives it,
  // when nothing else ran in that child (the death is that call's own).
  // Empty when other calls ran before it, whose doing it may be (a thread
  // left running, memory broken): check the call in a child of its own.
  std::string death;
  [[nodiscard]] bool all_returned(std::size_t n) const { return returned == n && !thrown && !died; }
};

// Runs the calls in order in one forked child, which stops at the first
// that does not return, and waits for it: one process for all of them
// instead of one each (a fork, the child's page faults and its exit cost
// more than most plugins' create). A crash or exit() still ends only that
// child. Never throws for what the calls do. REQUIRES: as call_in_child.
ChildCallsOutcome call_each_in_child(std::span<const ChildCall> calls);

}  // namespace mrta

#endif  // MRTA_CHILD_CALL_HPP
