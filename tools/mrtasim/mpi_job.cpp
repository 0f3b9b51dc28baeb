#include "mpi_job.hpp"

#include <dlfcn.h>
#include <fmt/format.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include "mpi_backend.hpp"
#include "tool_paths.hpp"

namespace mrtasim {

bool started_as_mpi_rank() {
  // Open MPI's mpirun, then the PMI convention of MPICH/Hydra.
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}) {
    if (const char* value = std::getenv(name)) {
      return std::atoi(value) > 1;
    }
  }
  // srun's direct launch (PMIx or PMI2) gives the size through its API, not
  // the environment; a step of several tasks with a PMI rank is one.
  const char* tasks = std::getenv("SLURM_STEP_NUM_TASKS");
  const bool has_rank = std::getenv("PMIX_RANK") != nullptr || std::getenv("PMI_RANK") != nullptr;
  return tasks != nullptr && has_rank && std::atoi(tasks) > 1;
}

namespace {

#ifdef MRTASIM_WITH_MPI
// The module beside the tool's library folder (<libdir>/mrtasim), in the
// build tree as once installed.
std::filesystem::path module_file() {
  std::error_code error;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
  if (error) {
    throw std::runtime_error(
        fmt::format("cannot find the MPI module: /proc/self/exe: {}", error.message()));
  }
  return (self.parent_path() / kMpiModuleFromBinary).lexically_normal();
}
#endif

std::unique_ptr<MpiBackend> load_backend() {
#ifndef MRTASIM_WITH_MPI
  throw std::runtime_error(
      "this mrtasim was built without MPI: install Open MPI and Boost.MPI (Debian: "
      "libboost-mpi-dev openmpi-bin) and configure with -DMRTASIM_MPI=ON");
#else
  const std::filesystem::path file = module_file();
  // RTLD_GLOBAL: Open MPI loads its own components (dlopen) that resolve
  // symbols of libmpi and libopen-pal in the global scope, as when the tool
  // linked them. The module is never unloaded: MPI leaves handlers behind
  // that run at exit.
  void* handle = ::dlopen(file.c_str(), RTLD_NOW | RTLD_GLOBAL);
  if (handle == nullptr) {
    throw std::runtime_error(fmt::format("cannot load the MPI module of this mrtasim ({}): {}",
                                         file.string(), ::dlerror()));
  }
  auto* entry = reinterpret_cast<MpiModuleEntry>(::dlsym(handle, kMpiModuleEntry));
  MpiBackend* backend = entry != nullptr ? entry(kMpiModuleVersion) : nullptr;
  if (backend == nullptr) {
    throw std::runtime_error(
        fmt::format("{} is not the MPI module of this mrtasim (another build?): reinstall mrtasim",
                    file.string()));
  }
  return std::unique_ptr<MpiBackend>(backend);
#endif
}

}  // namespace

struct MpiJob::Impl {
  std::unique_ptr<MpiBackend> backend;
};

MpiJob::MpiJob() : impl_(std::make_unique<Impl>(Impl{load_backend()})) {}

MpiJob::~MpiJob() {
  try {
    release();
  } catch (...) {  // NOLINT(bugprone-empty-catch): MPI is going down anyway
  }
}

int MpiJob::rank() const {
  return impl_->backend->rank();
}

int MpiJob::size() const {
  return impl_->backend->size();
}

bool MpiJob::all(bool ok) const {
  return impl_->backend->all(ok);
}

bool MpiJob::same_everywhere(const std::string& text) const {
  return impl_->backend->same_everywhere(text);
}

void MpiJob::release() const {
  impl_->backend->release();
}

void MpiJob::deal(const std::vector<std::size_t>& jobs,
                  const std::function<void(std::size_t, const std::string&)>& store) const {
  impl_->backend->deal(jobs, store);
}

void MpiJob::work(const std::function<std::string(std::size_t)>& compute) const {
  impl_->backend->work(compute);
}

}  // namespace mrtasim
