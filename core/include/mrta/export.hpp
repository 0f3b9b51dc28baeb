// MRTA_API marks what the shared library libmrtasim exports: the public
// API of these headers and nothing else (the library is built with hidden
// visibility, so the kernel, the world and the plugin host stay private).
#ifndef MRTA_EXPORT_HPP
#define MRTA_EXPORT_HPP

#if defined(_WIN32)
#define MRTA_API
#else
#define MRTA_API __attribute__((visibility("default")))
#endif

#endif  // MRTA_EXPORT_HPP
