// Durable whole-file writes: a reader, a crash or a power loss never sees
// half of a file.
#ifndef MRTA_ATOMIC_FILE_HPP
#define MRTA_ATOMIC_FILE_HPP

#include <filesystem>
#include <string>

namespace mrta {

// Writes `content` to a temporary file beside `path`, flushes it, then
// renames it over `path`: a reader sees the old file or the new one, never
// half of one. The data and the rename are flushed to disk (fsync) first, so
// a power loss cannot leave the name over an incomplete file. Throws
// IoError naming the path.
void write_atomically(const std::filesystem::path& path, const std::string& content);
// Whether `path` is one of write_atomically's temporary files (".NAME.tmp.*"),
// left behind when a process was killed while writing.
bool is_temporary_file(const std::filesystem::path& path);

}  // namespace mrta

#endif  // MRTA_ATOMIC_FILE_HPP
