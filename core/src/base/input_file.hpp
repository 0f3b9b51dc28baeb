// Reading the files a user names (scenario and trace files): only regular
// files, and no more bytes than a documented limit, so that a directory, a
// device or a FIFO given by mistake is refused at once instead of being read
// as empty or forever (docs/scenarios.md, "Files").
#ifndef MRTA_INPUT_FILE_HPP
#define MRTA_INPUT_FILE_HPP

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

namespace mrta {

// A scenario file is read whole and parsed in memory.
inline constexpr std::uint64_t kMaxScenarioBytes = std::uint64_t{64} << 20;  // 64 MiB
// A trace file is read line by line, but what it describes is held in
// memory for the whole run (about twice its size).
inline constexpr std::uint64_t kMaxTraceBytes = std::uint64_t{1} << 30;  // 1 GiB

// "64 MiB", "1 GiB", "512 bytes": a size for messages.
std::string size_text(std::uint64_t bytes);

// An open input file. The constructor throws ScenarioError naming the file
// when it cannot be opened, is not a regular file (directory, device, FIFO,
// socket), or is larger than `limit`; `what` ("scenario", "trace") says
// which file the messages are about.
class InputFile {
 public:
  InputFile(const std::filesystem::path& file, std::string_view what, std::uint64_t limit);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  // The next line without its '\n'; false at the end of the file.
  bool getline(std::string& line);
  // The rest of the file.
  std::string read_all();

 private:
  // Counts `n` more bytes read; throws when the file grew past the limit
  // after it was opened.
  void count(std::size_t n);

  std::string name_;
  std::string what_;
  std::uint64_t limit_;
  std::uint64_t read_ = 0;
  std::FILE* stream_ = nullptr;
  char* line_buffer_ = nullptr;
  std::size_t line_capacity_ = 0;
};

// The whole file, read through InputFile.
std::string read_input_file(const std::filesystem::path& file, std::string_view what,
                            std::uint64_t limit);

}  // namespace mrta

#endif  // MRTA_INPUT_FILE_HPP
