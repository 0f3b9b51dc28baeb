#include "atomic_file.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "errors.hpp"

namespace mrta {
namespace {

namespace fs = std::filesystem;

// A name no other thread, process or host writing the same directory picks
// (sweep shards on a shared file system write one manifest).
fs::path temporary_beside(const fs::path& path) {
  static std::atomic<std::uint64_t> counter{0};
  static const std::uint64_t process_salt = std::random_device{}();
  return path.parent_path() / fmt::format(".{}.tmp.{}.{:x}.{}", path.filename().string(),
                                          ::getpid(), process_salt, counter.fetch_add(1));
}

fs::path directory_of(const fs::path& path) {
  return path.parent_path().empty() ? fs::path(".") : path.parent_path();
}

// The temporary files of one commit, open until flushed; whatever is not
// renamed into place is removed, however the commit ends.
class Commit {
 public:
  explicit Commit(std::size_t size) { files_.reserve(size); }
  Commit(const Commit&) = delete;
  Commit& operator=(const Commit&) = delete;
  ~Commit() {
    for (Pending& file : files_) {
      if (file.fd >= 0) {
        ::close(file.fd);
      }
      if (!file.renamed) {
        std::error_code ignored;
        fs::remove(file.temporary, ignored);
      }
    }
  }

  // Creates the temporary file of `target` and writes `content` into it.
  void write(const fs::path& target, std::string_view content) {
    Pending& file = files_.emplace_back(Pending{target, temporary_beside(target)});
    // POSIX calls rather than a stream: the data must be on the disk (fsync)
    // before the rename makes it visible, or a power loss could leave a
    // complete-looking name over an empty file.
    file.fd = ::open(file.temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (file.fd < 0) {
      fail(file, "cannot create a temporary file beside it");
    }
    std::size_t written = 0;
    while (written < content.size()) {
      const ::ssize_t n = ::write(file.fd, content.data() + written, content.size() - written);
      if (n < 0 && errno == EINTR) {
        continue;
      }
      if (n <= 0) {
        fail(file, "cannot write");
      }
      written += static_cast<std::size_t>(n);
    }
  }

  // Flushes every file, renames each into place, then flushes each
  // directory once: the renames are durable once their directory is.
  void commit() {
#ifdef SYNC_FILE_RANGE_WRITE
    // Starts the write-back of every file before waiting for any, so the
    // disk gets one batch; on ext4 the first fsync's journal commit then
    // carries every file, and the other fsyncs have little left to wait for.
    // Only a hint: fsync below is what makes the data durable.
    for (const Pending& file : files_) {
      ::sync_file_range(file.fd, 0, 0, SYNC_FILE_RANGE_WRITE);
    }
#endif
    for (Pending& file : files_) {
      if (::fsync(file.fd) != 0) {
        fail(file, "cannot flush to disk");
      }
      const int fd = file.fd;
      file.fd = -1;
      if (::close(fd) != 0) {
        fail(file, "cannot write");
      }
    }
    std::vector<fs::path> directories;
    for (Pending& file : files_) {
      if (::rename(file.temporary.c_str(), file.target.c_str()) != 0) {
        fail(file, "cannot rename into place");
      }
      file.renamed = true;
      fs::path dir = directory_of(file.target);
      if (std::find(directories.begin(), directories.end(), dir) == directories.end()) {
        directories.push_back(std::move(dir));
      }
    }
    // A file system that cannot fsync a directory still has the files.
    for (const fs::path& dir : directories) {
      const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
      if (dir_fd >= 0) {
        ::fsync(dir_fd);
        ::close(dir_fd);
      }
    }
  }

 private:
  struct Pending {
    fs::path target;
    fs::path temporary;
    int fd = -1;
    bool renamed = false;
  };

  [[noreturn]] static void fail(const Pending& file, std::string_view what) {
    const int code = errno;
    throw IoError(fmt::format("{}: {}: {}", file.target.string(), what, std::strerror(code)));
  }

  std::vector<Pending> files_;
};

}  // namespace

void write_all_atomically(std::span<const FileWrite> files) {
  Commit commit(files.size());
  for (const FileWrite& file : files) {
    commit.write(file.path, file.content);
  }
  commit.commit();
}

void write_atomically(const fs::path& path, std::string_view content) {
  const FileWrite file{path, content};
  write_all_atomically({&file, 1});
}

bool is_temporary_file(const std::filesystem::path& path) {
  const std::string name = path.filename().string();
  return name.starts_with('.') && name.find(".tmp.") != std::string::npos;
}

}  // namespace mrta
