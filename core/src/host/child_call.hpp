// One call of plugin code in a forked child process, for the checks made
// before anything runs (probe_allocator): a plugin that crashes or calls
// exit() there must be refused with a message, not end mrtasim.
#ifndef MRTA_CHILD_CALL_HPP
#define MRTA_CHILD_CALL_HPP

#include <functional>
#include <string>

namespace mrta {

// "SIGSEGV (segmentation fault)": a signal's name and description.
std::string signal_text(int signal);

// Forks, runs `body` in the child and waits for it. Returns when `body`
// returned. Throws ScenarioError with the exception's message when `body`
// threw, and a ScenarioError "<who>: <what> crashed: SIGSEGV (...)" or
// "<who>: the plugin called exit(N) during <what>" when the child died
// otherwise. REQUIRES: no other thread of this process holds a lock that
// `body` needs (call it before any worker thread starts).
void call_in_child(const std::function<void()>& body, const std::string& who,
                   const std::string& what);

}  // namespace mrta

#endif  // MRTA_CHILD_CALL_HPP
