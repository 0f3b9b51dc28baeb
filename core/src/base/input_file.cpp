#include "input_file.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "errors.hpp"

namespace mrta {
namespace {

const char* kind_of(mode_t mode) {
  if (S_ISDIR(mode)) {
    return "a directory";
  }
  if (S_ISCHR(mode)) {
    return "a character device";
  }
  if (S_ISBLK(mode)) {
    return "a block device";
  }
  if (S_ISFIFO(mode)) {
    return "a FIFO";
  }
  if (S_ISSOCK(mode)) {
    return "a socket";
  }
  return "not a file";
}

}  // namespace

std::string size_text(std::uint64_t bytes) {
  constexpr const char* kUnits[] = {"KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  if (bytes < 1024) {
    return fmt::format("{} bytes", bytes);
  }
  double value = static_cast<double>(bytes) / 1024;
  std::size_t unit = 0;
  while (value >= 1024 && unit + 1 < std::size(kUnits)) {
    value /= 1024;
    ++unit;
  }
  // Exact multiples (the documented limits) without decimals.
  if (bytes % (std::uint64_t{1} << (10 * (unit + 1))) == 0) {
    return fmt::format("{:.0f} {}", value, kUnits[unit]);
  }
  return fmt::format("{:.1f} {}", value, kUnits[unit]);
}

InputFile::InputFile(const std::filesystem::path& file, std::string_view what, std::uint64_t limit)
    : name_(file.string()), what_(what), limit_(limit) {
  // O_NONBLOCK: opening a FIFO must not wait for a writer before it can be
  // refused. The checks are made on the open descriptor, so the file cannot
  // be swapped between them and the reading.
  const int fd = ::open(name_.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
  if (fd < 0) {
    throw ScenarioError(
        fmt::format("{}: cannot open the {} file ({})", name_, what_, std::strerror(errno)));
  }
  struct stat status {};
  if (::fstat(fd, &status) != 0 || !S_ISREG(status.st_mode)) {
    const std::string kind = kind_of(status.st_mode);
    ::close(fd);
    throw ScenarioError(
        fmt::format("{}: the {} file is {}, not a regular file", name_, what_, kind));
  }
  if (static_cast<std::uint64_t>(status.st_size) > limit_) {
    ::close(fd);
    throw ScenarioError(fmt::format("{}: the {} file is {}, more than the limit of {}", name_,
                                    what_, fmt::format("{} bytes", status.st_size),
                                    size_text(limit_)));
  }
  stream_ = ::fdopen(fd, "rb");
  if (stream_ == nullptr) {
    ::close(fd);
    throw ScenarioError(
        fmt::format("{}: cannot open the {} file ({})", name_, what_, std::strerror(errno)));
  }
}

InputFile::~InputFile() {
  std::free(line_buffer_);
  if (stream_ != nullptr) {
    std::fclose(stream_);
  }
}

void InputFile::count(std::size_t n) {
  read_ += n;
  if (read_ > limit_) {
    throw ScenarioError(fmt::format("{}: the {} file grew past the limit of {} while it was read",
                                    name_, what_, size_text(limit_)));
  }
}

bool InputFile::getline(std::string& line) {
  errno = 0;
  const ssize_t n = ::getline(&line_buffer_, &line_capacity_, stream_);
  if (n < 0) {
    if (std::ferror(stream_) != 0) {
      throw ScenarioError(
          fmt::format("{}: cannot read the {} file ({})", name_, what_, std::strerror(errno)));
    }
    return false;
  }
  count(static_cast<std::size_t>(n));
  std::size_t length = static_cast<std::size_t>(n);
  if (length > 0 && line_buffer_[length - 1] == '\n') {
    --length;
  }
  line.assign(line_buffer_, length);
  return true;
}

std::string InputFile::read_all() {
  std::string text;
  char buffer[1 << 16];
  for (;;) {
    const std::size_t n = std::fread(buffer, 1, sizeof buffer, stream_);
    count(n);
    text.append(buffer, n);
    if (n < sizeof buffer) {
      break;
    }
  }
  if (std::ferror(stream_) != 0) {
    throw ScenarioError(fmt::format("{}: cannot read the {} file", name_, what_));
  }
  return text;
}

std::string read_input_file(const std::filesystem::path& file, std::string_view what,
                            std::uint64_t limit) {
  InputFile input(file, what, limit);
  return input.read_all();
}

}  // namespace mrta
