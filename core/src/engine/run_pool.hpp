// The engine's one thread pool: `mrtasim run`'s (replication, allocator)
// simulations and a sweep's (point, replication) runs both go through it.
#ifndef MRTA_RUN_POOL_HPP
#define MRTA_RUN_POOL_HPP

#include <mrta/engine.hpp>

#include <cstddef>
#include <functional>

#include "isolation.hpp"

namespace mrta {

// Calls work(task, runner) for task = 0, 1, ..., tasks - 1 in that order of
// start, on up to `jobs` threads (this one included). With `contained`,
// each thread has its own ContainedRunner (a child process made at its
// first run and kept), else runner is null. No task starts once `cancel`
// is stopping. An exception from `work` starts no further task and is
// rethrown once every thread has finished its task in progress.
void run_pool(std::size_t tasks, std::size_t jobs, bool contained, const CancellationToken& cancel,
              const std::function<void(std::size_t, ContainedRunner*)>& work);

// `jobs` as given (0: the hardware threads), made 1 where contained runs
// need one thread (kContainedRunsNeedOneThread).
std::size_t pool_threads(std::size_t jobs, bool contained);

}  // namespace mrta

#endif  // MRTA_RUN_POOL_HPP
