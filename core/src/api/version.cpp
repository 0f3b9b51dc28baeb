#include <mrta/version.hpp>

namespace mrta {

const char* library_version() {
  return MRTASIM_VERSION_STRING;
}

}  // namespace mrta
