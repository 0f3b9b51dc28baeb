#include "run_pool.hpp"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

namespace mrta {

std::size_t pool_threads(std::size_t jobs, bool contained) {
  if (contained && kContainedRunsNeedOneThread) {
    return 1;  // see isolation.hpp
  }
  return jobs == 0 ? std::max(1U, std::thread::hardware_concurrency()) : jobs;
}

void run_pool(std::size_t tasks, std::size_t jobs, bool contained, const CancellationToken& cancel,
              const std::function<void(std::size_t, ContainedRunner*)>& work) {
  std::atomic<std::size_t> next{0};
  std::mutex failure_mutex;
  std::exception_ptr failure;
  const auto worker = [&] {
    // Made after everything the runs use exists (isolation.hpp): the child
    // is a copy of this process as it is at the first run.
    std::optional<ContainedRunner> runner;
    for (;;) {
      if (cancel.stopping()) {
        return;
      }
      const std::size_t task = next.fetch_add(1);
      if (task >= tasks) {
        return;
      }
      try {
        if (contained && !runner) {
          runner.emplace();
        }
        work(task, runner ? &*runner : nullptr);
      } catch (...) {
        const std::lock_guard lock(failure_mutex);
        if (!failure) {
          failure = std::current_exception();
        }
        next.store(tasks);
        return;
      }
    }
  };
  const std::size_t threads = std::min(pool_threads(jobs, contained), tasks);
  std::vector<std::thread> others;
  try {
    for (std::size_t t = 1; t < threads; ++t) {
      others.emplace_back(worker);
    }
  } catch (...) {
    // No thread to be had: the ones started finish their task, and the
    // failure is the pool's (never a joinable thread destroyed).
    next.store(tasks);
    for (std::thread& thread : others) {
      thread.join();
    }
    throw;
  }
  worker();
  for (std::thread& thread : others) {
    thread.join();
  }
  if (failure) {
    std::rethrow_exception(failure);
  }
}

}  // namespace mrta
