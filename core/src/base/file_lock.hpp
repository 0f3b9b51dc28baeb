// Advisory whole-file locks (flock(2)) on a lock file: how concurrent
// `mrtasim sweep` processes agree on one result directory (docs/sweeps.md,
// "Two sweeps into one directory").
#ifndef MRTA_FILE_LOCK_HPP
#define MRTA_FILE_LOCK_HPP

#include <filesystem>

namespace mrta {

// An open lock file and the lock this process holds on it. The lock goes
// with the descriptor: it is released by the destructor, and by the kernel
// when the process dies however it dies, so a killed sweep never leaves a
// directory locked.
class FileLock {
 public:
  enum class Mode { Shared, Exclusive };

  // Opens (creating it if needed) `file`. Throws IoError when it cannot.
  explicit FileLock(std::filesystem::path file);
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  ~FileLock();

  // Blocks until the lock is held in `mode`. Throws IoError on failure.
  void acquire(Mode mode);
  // Takes the lock in `mode` if nobody holds a conflicting one; returns
  // whether it did. Converting a held lock is allowed (flock semantics: not
  // atomic, so callers convert only while holding another lock that keeps
  // rivals out). Throws IoError on a failure other than contention.
  bool try_acquire(Mode mode);
  void release();

  [[nodiscard]] const std::filesystem::path& file() const { return file_; }

 private:
  std::filesystem::path file_;
  int fd_ = -1;
};

}  // namespace mrta

#endif  // MRTA_FILE_LOCK_HPP
