// The durable commit of a set of files (write_all_atomically): all or none
// renamed into place, and no temporary file left either way.
#include <doctest/doctest.h>
#include <unistd.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "atomic_file.hpp"

namespace {

namespace fs = std::filesystem;

struct CommitDir {
  fs::path path =
      fs::temp_directory_path() / ("mrtasim_atomic_file_test_" + std::to_string(::getpid()));
  CommitDir() {
    fs::remove_all(path);
    fs::create_directories(path / "sub");
  }
  ~CommitDir() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
  CommitDir(const CommitDir&) = delete;
  CommitDir& operator=(const CommitDir&) = delete;
};

std::string read(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

int temporaries(const fs::path& dir) {
  int n = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    n += mrta::is_temporary_file(entry.path()) ? 1 : 0;
  }
  return n;
}

}  // namespace

TEST_CASE("atomic file: a commit writes every file of the set, in two directories") {
  const CommitDir dir;
  mrta::write_atomically(dir.path / "a.csv", "old a\n");
  const std::string big(200'000, 'x');
  const std::array<mrta::FileWrite, 3> files = {
      mrta::FileWrite{dir.path / "a.csv", "new a\n"},
      mrta::FileWrite{dir.path / "b.json", big},
      mrta::FileWrite{dir.path / "sub" / "c.toml", ""},
  };
  mrta::write_all_atomically(files);
  CHECK(read(dir.path / "a.csv") == "new a\n");
  CHECK(read(dir.path / "b.json") == big);
  CHECK(fs::exists(dir.path / "sub" / "c.toml"));
  CHECK(fs::file_size(dir.path / "sub" / "c.toml") == 0);
  CHECK(temporaries(dir.path) == 0);
  mrta::write_all_atomically({});  // an empty set commits nothing
  CHECK(temporaries(dir.path) == 0);
}

TEST_CASE("atomic file: a commit that cannot write one file renames none") {
  const CommitDir dir;
  mrta::write_atomically(dir.path / "a.csv", "old a\n");
  const std::array<mrta::FileWrite, 3> files = {
      mrta::FileWrite{dir.path / "a.csv", "new a\n"},
      mrta::FileWrite{dir.path / "b.csv", "new b\n"},
      mrta::FileWrite{dir.path / "missing" / "c.csv", "c\n"},
  };
  CHECK_THROWS_WITH_AS(mrta::write_all_atomically(files),
                       doctest::Contains("missing/c.csv: cannot create a temporary file"),
                       std::runtime_error);
  CHECK(read(dir.path / "a.csv") == "old a\n");
  CHECK_FALSE(fs::exists(dir.path / "b.csv"));
  CHECK(temporaries(dir.path) == 0);
}
