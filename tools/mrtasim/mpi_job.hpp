// Running a sweep's runs on the ranks of an MPI job: rank 0 deals out one
// run at a time to the other ranks and stores the results they send back,
// so fast and slow runs balance (docs/cluster.md). MPI itself is in the
// MPI module (mpi_backend.hpp), loaded by the first MpiJob.
#ifndef MRTASIM_MPI_JOB_HPP
#define MRTASIM_MPI_JOB_HPP

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace mrtasim {

// Whether a launcher (mpirun, mpiexec, srun) started this process as one
// rank of a job of several, read from the environment it sets.
bool started_as_mpi_rank();

class MpiJob {
 public:
  // Loads the MPI module and initializes MPI. Throws std::runtime_error
  // when built without MPI or when the module cannot be loaded.
  MpiJob();
  // Releases the workers (rank 0), then finalizes MPI.
  ~MpiJob();
  MpiJob(const MpiJob&) = delete;
  MpiJob& operator=(const MpiJob&) = delete;

  [[nodiscard]] int rank() const;
  [[nodiscard]] int size() const;

  // Every rank calls it: true when every rank passed `ok`.
  [[nodiscard]] bool all(bool ok) const;
  // Every rank calls it: true when every rank passed rank 0's `text`.
  [[nodiscard]] bool same_everywhere(const std::string& text) const;

  // Rank 0: sends each of `jobs` to a free worker and calls `store(job,
  // result)` (on this thread) as results come back; then releases the
  // workers. A worker's failure, or an exception from `store`, stops the
  // dealing (results of runs already dealt out are still stored, unless
  // `store` failed); it is rethrown once every worker is released.
  void deal(const std::vector<std::size_t>& jobs,
            const std::function<void(std::size_t, const std::string&)>& store) const;

  // Rank 0: releases the workers waiting in work() without a job, once; the
  // destructor does it too, however rank 0 leaves. Only after every rank
  // agreed (all() or same_everywhere() returned true), when the workers are
  // in work().
  void release() const;

  // The other ranks: compute each job dealt out until released.
  void work(const std::function<std::string(std::size_t)>& compute) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mrtasim

#endif  // MRTASIM_MPI_JOB_HPP
