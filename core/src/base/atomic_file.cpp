#include "atomic_file.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <random>
#include <string_view>

#include "errors.hpp"

namespace mrta {

void write_atomically(const std::filesystem::path& path, const std::string& content) {
  // A name no other thread, process or host writing the same directory
  // picks (sweep shards on a shared file system write one manifest).
  static std::atomic<std::uint64_t> counter{0};
  static const std::uint64_t process_salt = std::random_device{}();
  const std::filesystem::path temporary =
      path.parent_path() / fmt::format(".{}.tmp.{}.{:x}.{}", path.filename().string(), ::getpid(),
                                       process_salt, counter.fetch_add(1));
  const auto fail = [&](std::string_view what) {
    const int code = errno;
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw IoError(fmt::format("{}: {}: {}", path.string(), what, std::strerror(code)));
  };
  // POSIX calls rather than a stream: the data must be on the disk (fsync)
  // before the rename makes it visible, or a power loss could leave a
  // complete-looking name over an empty file.
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    fail("cannot create a temporary file beside it");
  }
  std::size_t written = 0;
  while (written < content.size()) {
    const ::ssize_t n = ::write(fd, content.data() + written, content.size() - written);
    if (n < 0 && errno == EINTR) {
      continue;
    }
    if (n <= 0) {
      ::close(fd);
      fail("cannot write");
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    ::close(fd);
    fail("cannot flush to disk");
  }
  if (::close(fd) != 0) {
    fail("cannot write");
  }
  if (::rename(temporary.c_str(), path.c_str()) != 0) {
    fail("cannot rename into place");
  }
  // The rename itself is durable once the directory is flushed; a file
  // system that cannot fsync a directory still has the file.
  const std::filesystem::path dir = path.parent_path().empty() ? "." : path.parent_path();
  const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
}

bool is_temporary_file(const std::filesystem::path& path) {
  const std::string name = path.filename().string();
  return name.starts_with('.') && name.find(".tmp.") != std::string::npos;
}

}  // namespace mrta
