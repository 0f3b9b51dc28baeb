#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

#include <cstdlib>
#include <string>

// The unit tests link the library statically, so its default plugin folder
// (relative to the library file, here the test binary) is not the build's:
// the in-tree plugins are put first on MRTASIM_PLUGIN_PATH.
int main(int argc, char** argv) {
  std::string path = MRTASIM_PLUGIN_BUILD_DIR;
  if (const char* extra = std::getenv("MRTASIM_PLUGIN_PATH")) {
    path += std::string(":") + extra;
  }
  setenv("MRTASIM_PLUGIN_PATH", path.c_str(), 1);
  doctest::Context context(argc, argv);
  return context.run();
}
