// The MPI module (mrtasim_mpi): MpiBackend over Boost.MPI. Rank 0 deals out
// one run at a time to the other ranks and stores the results they send
// back, so fast and slow runs balance (docs/cluster.md). Only this module
// links Open MPI; the tool loads it under a launcher (mpi_job.cpp).
#include <boost/mpi/collectives.hpp>
#include <boost/mpi/collectives/broadcast.hpp>
#include <boost/mpi/communicator.hpp>
#include <boost/mpi/environment.hpp>
#include <boost/serialization/string.hpp>
#include <exception>
#include <functional>
#include <stdexcept>
#include <string>

#include "mpi_backend.hpp"

namespace mrtasim {
namespace {

namespace mpi = boost::mpi;
enum Tag : int { kJob = 1, kStop = 2, kResult = 3, kFailed = 4 };

class BoostMpiBackend final : public MpiBackend {
 public:
  [[nodiscard]] int rank() const override { return world_.rank(); }
  [[nodiscard]] int size() const override { return world_.size(); }

  bool all(bool ok) override {
    agreed_ = mpi::all_reduce(world_, ok, std::logical_and<>());
    return agreed_;
  }

  bool same_everywhere(const std::string& text) override {
    std::string first = text;
    mpi::broadcast(world_, first, 0);
    return all(first == text);
  }

  void release() override {
    if (world_.rank() != 0 || !agreed_ || released_) {
      return;
    }
    released_ = true;
    for (int worker = 1; worker < world_.size(); ++worker) {
      world_.send(worker, kStop, 0);
    }
  }

  void deal(const std::vector<std::size_t>& jobs,
            const std::function<void(std::size_t, const std::string&)>& store) override {
    std::size_t next = 0;
    std::exception_ptr failure;
    bool store_failed = false;
    // Gives `worker` the next job, or releases it; true when it got a job.
    const auto feed = [&](int worker) {
      if (!failure && next < jobs.size()) {
        world_.send(worker, kJob, static_cast<unsigned long long>(jobs[next++]));
        return true;
      }
      world_.send(worker, kStop, 0);
      return false;
    };
    released_ = true;  // every worker gets its stop from feed()
    int busy = 0;
    for (int worker = 1; worker < world_.size(); ++worker) {
      busy += feed(worker) ? 1 : 0;
    }
    while (busy > 0) {
      // A result is "<job>\n<text>"; a failure is "<job>\n<message>".
      std::string message;
      const mpi::status status = world_.recv(mpi::any_source, mpi::any_tag, message);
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

  void work(const std::function<std::string(std::size_t)>& compute) override {
    for (;;) {
      const mpi::status status = world_.probe(0, mpi::any_tag);
      if (status.tag() == kStop) {
        int ignored = 0;
        world_.recv(0, kStop, ignored);
        return;
      }
      unsigned long long job = 0;
      world_.recv(0, kJob, job);
      const std::string prefix = std::to_string(job) + "\n";
      try {
        world_.send(0, kResult, prefix + compute(static_cast<std::size_t>(job)));
      } catch (const std::exception& error) {
        world_.send(0, kFailed, prefix + error.what());
      }
    }
  }

 private:
  // Declared first: MPI is initialized before, and finalized after, the
  // communicator.
  mpi::environment environment_;
  mpi::communicator world_;
  bool agreed_ = false;    // the workers went on to work()
  bool released_ = false;  // and were sent their stop
};

}  // namespace
}  // namespace mrtasim

extern "C" __attribute__((visibility("default"))) mrtasim::MpiBackend* mrtasim_mpi_backend(
    int version) {
  if (version != mrtasim::kMpiModuleVersion) {
    return nullptr;
  }
  return new mrtasim::BoostMpiBackend();
}
