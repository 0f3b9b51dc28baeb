// The boundary between the tool and its MPI module (mrtasim_mpi, built from
// mpi_module.cpp with Boost.MPI): the tool loads the module with dlopen only
// when a launcher started it as a rank of a job, so no other process pays
// for loading Open MPI (docs/cluster.md). Both sides are built together, by
// the same compiler, from this header; kMpiModuleVersion refuses a module of
// another build.
#ifndef MRTASIM_MPI_BACKEND_HPP
#define MRTASIM_MPI_BACKEND_HPP

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace mrtasim {

// What MpiJob (mpi_job.hpp) asks of MPI; the module's class implements it.
// Its destructor finalizes MPI.
class MpiBackend {
 public:
  MpiBackend() = default;
  MpiBackend(const MpiBackend&) = delete;
  MpiBackend& operator=(const MpiBackend&) = delete;
  virtual ~MpiBackend() = default;

  [[nodiscard]] virtual int rank() const = 0;
  [[nodiscard]] virtual int size() const = 0;
  [[nodiscard]] virtual bool all(bool ok) = 0;
  [[nodiscard]] virtual bool same_everywhere(const std::string& text) = 0;
  virtual void deal(const std::vector<std::size_t>& jobs,
                    const std::function<void(std::size_t, const std::string&)>& store) = 0;
  virtual void release() = 0;
  virtual void work(const std::function<std::string(std::size_t)>& compute) = 0;
};

// Bumped whenever MpiBackend changes.
inline constexpr int kMpiModuleVersion = 1;

// The module's one exported symbol: initializes MPI and returns the backend
// (owned by the caller), or nullptr when `version` is not the module's.
// Throws what MPI's initialization throws.
using MpiModuleEntry = MpiBackend* (*)(int version);
inline constexpr const char* kMpiModuleEntry = "mrtasim_mpi_backend";

}  // namespace mrtasim

#endif  // MRTASIM_MPI_BACKEND_HPP
