#include "mpi_job.hpp"

#include <cstdlib>
#include <stdexcept>

#ifdef MRTASIM_WITH_MPI
#include <boost/mpi/collectives.hpp>
#include <boost/mpi/collectives/broadcast.hpp>
#include <boost/mpi/communicator.hpp>
#include <boost/mpi/environment.hpp>
#include <boost/serialization/string.hpp>
#include <exception>
#include <functional>
#endif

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

#ifdef MRTASIM_WITH_MPI

namespace {
namespace mpi = boost::mpi;
enum Tag : int { kJob = 1, kStop = 2, kResult = 3, kFailed = 4 };
}  // namespace

struct MpiJob::Impl {
  mpi::environment environment;
  mpi::communicator world;
  bool agreed = false;    // the workers went on to work()
  bool released = false;  // and were sent their stop
};

MpiJob::MpiJob() : impl_(std::make_unique<Impl>()) {}

MpiJob::~MpiJob() {
  try {
    release();
  } catch (...) {  // NOLINT(bugprone-empty-catch): MPI is going down anyway
  }
}

int MpiJob::rank() const {
  return impl_->world.rank();
}

int MpiJob::size() const {
  return impl_->world.size();
}

bool MpiJob::all(bool ok) const {
  impl_->agreed = mpi::all_reduce(impl_->world, ok, std::logical_and<>());
  return impl_->agreed;
}

bool MpiJob::same_everywhere(const std::string& text) const {
  std::string first = text;
  mpi::broadcast(impl_->world, first, 0);
  return all(first == text);
}

void MpiJob::release() const {
  if (impl_->world.rank() != 0 || !impl_->agreed || impl_->released) {
    return;
  }
  impl_->released = true;
  for (int worker = 1; worker < impl_->world.size(); ++worker) {
    impl_->world.send(worker, kStop, 0);
  }
}

void MpiJob::deal(const std::vector<std::size_t>& jobs,
                  const std::function<void(std::size_t, const std::string&)>& store) const {
  const mpi::communicator& world = impl_->world;
  std::size_t next = 0;
  std::exception_ptr failure;
  bool store_failed = false;
  // Gives `worker` the next job, or releases it; true when it got a job.
  const auto feed = [&](int worker) {
    if (!failure && next < jobs.size()) {
      world.send(worker, kJob, static_cast<unsigned long long>(jobs[next++]));
      return true;
    }
    world.send(worker, kStop, 0);
    return false;
  };
  impl_->released = true;  // every worker gets its stop from feed()
  int busy = 0;
  for (int worker = 1; worker < world.size(); ++worker) {
    busy += feed(worker) ? 1 : 0;
  }
  while (busy > 0) {
    // A result is "<job>\n<text>"; a failure is "<job>\n<message>".
    std::string message;
    const mpi::status status = world.recv(mpi::any_source, mpi::any_tag, message);
    const std::size_t newline = message.find('\n');
    const std::size_t job = std::stoull(message.substr(0, newline));
    const std::string body = message.substr(newline + 1);
    if (status.tag() == kFailed) {
      if (!failure) {
        failure = std::make_exception_ptr(
            std::runtime_error("rank " + std::to_string(status.source()) + ", run " +
                               std::to_string(job) + ": " + body));
      }
    } else if (!store_failed) {
      // A finished run is kept even after another rank failed.
      try {
        store(job, body);
      } catch (...) {
        store_failed = true;
        if (!failure) {
          failure = std::current_exception();
        }
      }
    }
    if (!feed(status.source())) {
      --busy;
    }
  }
  if (failure) {
    std::rethrow_exception(failure);
  }
}

void MpiJob::work(const std::function<std::string(std::size_t)>& compute) const {
  const mpi::communicator& world = impl_->world;
  for (;;) {
    const mpi::status status = world.probe(0, mpi::any_tag);
    if (status.tag() == kStop) {
      int ignored = 0;
      world.recv(0, kStop, ignored);
      return;
    }
    unsigned long long job = 0;
    world.recv(0, kJob, job);
    const std::string prefix = std::to_string(job) + "\n";
    try {
      world.send(0, kResult, prefix + compute(static_cast<std::size_t>(job)));
    } catch (const std::exception& error) {
      world.send(0, kFailed, prefix + error.what());
    }
  }
}

#else  // built without MPI

struct MpiJob::Impl {};

MpiJob::MpiJob() {
  throw std::runtime_error(
      "this mrtasim was built without MPI: install Open MPI and Boost.MPI (Debian: "
      "libboost-mpi-dev openmpi-bin) and configure with -DMRTASIM_MPI=ON");
}
MpiJob::~MpiJob() = default;
int MpiJob::rank() const {
  return 0;
}
int MpiJob::size() const {
  return 1;
}
bool MpiJob::all(bool ok) const {
  return ok;
}
bool MpiJob::same_everywhere(const std::string& /*text*/) const {
  return true;
}
void MpiJob::release() const {}
void MpiJob::deal(const std::vector<std::size_t>& /*jobs*/,
                  const std::function<void(std::size_t, const std::string&)>& /*store*/) const {}
void MpiJob::work(const std::function<std::string(std::size_t)>& /*compute*/) const {}

#endif

}  // namespace mrtasim
