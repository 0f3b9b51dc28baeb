// Shared by the libFuzzer targets: run one input, let the documented error
// type through, and turn everything else into a finding.
#ifndef MRTA_FUZZ_HARNESS_HPP
#define MRTA_FUZZ_HARNESS_HPP

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string_view>
#include <typeinfo>

namespace mrta::fuzz {

inline std::string_view text_of(const std::uint8_t* data, std::size_t size) {
  // libFuzzer may pass a null pointer with size 0; keep the view valid.
  return size == 0 ? std::string_view()
                   : std::string_view(reinterpret_cast<const char*>(data), size);
}

// A broken promise found while the input was accepted: libFuzzer records
// the input as a crash.
[[noreturn]] inline void finding(const char* what) {
  std::fprintf(stderr, "fuzz finding: %s\n", what);
  std::abort();
}

// Runs `body`; an `Allowed` exception (the documented error of the reader)
// is a refused input and fine. Any other exception is a finding: the
// readers promise to report bad input as `Allowed` only. (Crashes, ASan and
// UBSan reports abort by themselves.)
template <class Allowed, class Body>
void run(Body&& body) {
  try {
    body();
  } catch (const Allowed&) {
    // Bad input, refused as documented.
  } catch (const std::exception& error) {
    std::fprintf(stderr, "fuzz finding: undocumented exception %s: %s\n", typeid(error).name(),
                 error.what());
    std::abort();
  } catch (...) {
    finding("an exception that is no std::exception");
  }
}

}  // namespace mrta::fuzz

#define MRTA_FUZZ_CHECK(condition) \
  ((condition) ? static_cast<void>(0) : ::mrta::fuzz::finding("check failed: " #condition))

#endif  // MRTA_FUZZ_HARNESS_HPP
