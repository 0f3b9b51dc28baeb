// CPU time of the reaped child processes so far, for benchmarks whose work
// runs in a child (a runner's, or a spawned mrtasim): Google Benchmark's
// CPU column counts only its own process.
#ifndef MRTASIM_BENCH_CHILD_CPU_HPP
#define MRTASIM_BENCH_CHILD_CPU_HPP

#include <sys/resource.h>

// In milliseconds, user and system together.
inline double children_cpu_ms() {
  rusage usage{};
  getrusage(RUSAGE_CHILDREN, &usage);
  const auto ms = [](const timeval& t) {
    return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_usec) * 1e-3;
  };
  return ms(usage.ru_utime) + ms(usage.ru_stime);
}

#endif  // MRTASIM_BENCH_CHILD_CPU_HPP
