// Durable whole-file writes: a reader, a crash or a power loss never sees
// half of a file.
#ifndef MRTA_ATOMIC_FILE_HPP
#define MRTA_ATOMIC_FILE_HPP

#include <filesystem>
#include <span>
#include <string>
#include <string_view>

namespace mrta {

// One file of a commit: its final name and its whole content.
struct FileWrite {
  std::filesystem::path path;
  std::string_view content;
};

// Commits a set of files (the files of one result set) durably in one step:
// each is written to a temporary file beside its path, all are flushed to
// disk (fsync), then each is renamed over its path, then each directory
// involved is flushed once. A reader sees each file old or new, never half
// of one, and a power loss cannot leave a name over an incomplete file;
// once this returns, every file is on disk under its name. When a write or
// a flush fails, nothing is renamed and no temporary file is left; when a
// rename fails (rare: the files are flushed), the files renamed before it
// are new and the rest old. Not a transaction over the set: a crash between
// renames can leave some files new and some old. Throws IoError naming the
// path.
void write_all_atomically(std::span<const FileWrite> files);
// The same for one file.
void write_atomically(const std::filesystem::path& path, std::string_view content);
// Whether `path` is one of write_atomically's temporary files (".NAME.tmp.*"),
// left behind when a process was killed while writing.
bool is_temporary_file(const std::filesystem::path& path);

}  // namespace mrta

#endif  // MRTA_ATOMIC_FILE_HPP
