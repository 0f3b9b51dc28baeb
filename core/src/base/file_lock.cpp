#include "file_lock.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "errors.hpp"

namespace mrta {
namespace {

int operation(FileLock::Mode mode) {
  return mode == FileLock::Mode::Shared ? LOCK_SH : LOCK_EX;
}

}  // namespace

FileLock::FileLock(std::filesystem::path file) : file_(std::move(file)) {
  fd_ = ::open(file_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw IoError(
        fmt::format("{}: cannot open the lock file: {}", file_.string(), std::strerror(errno)));
  }
}

FileLock::~FileLock() {
  if (fd_ >= 0) {
    ::close(fd_);  // releases the lock
  }
}

void FileLock::acquire(Mode mode) {
  while (::flock(fd_, operation(mode)) != 0) {
    if (errno != EINTR) {
      throw IoError(fmt::format("{}: cannot lock: {}", file_.string(), std::strerror(errno)));
    }
  }
}

bool FileLock::try_acquire(Mode mode) {
  for (;;) {
    if (::flock(fd_, operation(mode) | LOCK_NB) == 0) {
      return true;
    }
    if (errno == EWOULDBLOCK) {
      return false;
    }
    if (errno != EINTR) {
      throw IoError(fmt::format("{}: cannot lock: {}", file_.string(), std::strerror(errno)));
    }
  }
}

void FileLock::release() {
  ::flock(fd_, LOCK_UN);
}

}  // namespace mrta
