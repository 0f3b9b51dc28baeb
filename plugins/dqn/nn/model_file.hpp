// The model file: the weights of several networks of one shape (one per
// robot), in a versioned little-endian binary format with a checksum.
// docs/allocators-dqn.md documents it; version 1 is
//
//   offset        size      content
//   0             8         magic "MRTADQN\0"
//   8             4         u32 format version (1)
//   12            4         u32 number of networks R (>= 1)
//   16            4         u32 number of layer sizes K (2..64)
//   20            4 K       u32 sizes, inputs first, outputs last (1..65536)
//   20 + 4K       4 R P     R x P float32 (IEEE 754 binary32): each network's
//                           parameters in the flat layout of mlp.hpp (per
//                           layer: W column-major, then b); P = sum over
//                           layers of out * (in + 1)
//   end - 8       8         u64 FNV-1a (64-bit) of every preceding byte
//
// Loading validates everything (size, magic, version, checksum, network
// count, shape, finite weights) before returning anything, so a damaged,
// truncated or mismatched file is refused whole, never half-loaded. Saving
// writes a temporary file next to the target and renames it over the target.
#ifndef MRTA_NN_MODEL_FILE_HPP
#define MRTA_NN_MODEL_FILE_HPP

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "mlp.hpp"

namespace mrta::nn {

inline constexpr std::array<char, 8> kModelMagic{'M', 'R', 'T', 'A', 'D', 'Q', 'N', '\0'};
inline constexpr std::uint32_t kModelVersion = 1;

class ModelFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace model_detail {

inline std::uint64_t fnv1a64(std::string_view bytes) {
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (const char c : bytes) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 0x100000001b3ULL;
  }
  return hash;
}

inline void put_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) {
    out.push_back(static_cast<char>((v >> (8 * i)) & 0xffU));
  }
}
inline void put_u64(std::string& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) {
    out.push_back(static_cast<char>((v >> (8 * i)) & 0xffU));
  }
}
inline std::uint32_t get_u32(std::string_view in, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) {
    v |=
        static_cast<std::uint32_t>(static_cast<unsigned char>(in[at + static_cast<std::size_t>(i)]))
        << (8 * i);
  }
  return v;
}
inline std::uint64_t get_u64(std::string_view in, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) {
    v |=
        static_cast<std::uint64_t>(static_cast<unsigned char>(in[at + static_cast<std::size_t>(i)]))
        << (8 * i);
  }
  return v;
}

inline std::uint64_t parameter_count(const std::vector<int>& sizes) {
  std::uint64_t count = 0;
  for (std::size_t l = 0; l + 1 < sizes.size(); ++l) {
    count += static_cast<std::uint64_t>(sizes[l + 1]) * (static_cast<std::uint64_t>(sizes[l]) + 1);
  }
  return count;
}

}  // namespace model_detail

// The file's bytes for these networks (all of one shape).
inline std::string encode_model(const std::vector<const Mlp*>& nets) {
  if (nets.empty()) {
    throw ModelFileError("model file: no network to save");
  }
  const std::vector<int>& sizes = nets.front()->sizes();
  std::string out(kModelMagic.begin(), kModelMagic.end());
  model_detail::put_u32(out, kModelVersion);
  model_detail::put_u32(out, static_cast<std::uint32_t>(nets.size()));
  model_detail::put_u32(out, static_cast<std::uint32_t>(sizes.size()));
  for (const int n : sizes) {
    model_detail::put_u32(out, static_cast<std::uint32_t>(n));
  }
  for (const Mlp* net : nets) {
    if (net->sizes() != sizes) {
      throw ModelFileError("model file: networks of different shapes");
    }
    const Mlp::Vector& p = net->parameters();
    for (Eigen::Index i = 0; i < p.size(); ++i) {
      model_detail::put_u32(out, std::bit_cast<std::uint32_t>(p(i)));
    }
  }
  model_detail::put_u64(out, model_detail::fnv1a64(out));
  return out;
}

// Validates the bytes against the expected network count and shape and
// returns each network's parameters; throws ModelFileError saying what is
// wrong. `name` is the file's name for messages.
inline std::vector<Mlp::Vector> decode_model(std::string_view bytes,
                                             const std::vector<int>& expected_sizes,
                                             std::size_t expected_count, const std::string& name) {
  using namespace model_detail;
  const std::string where = "model file '" + name + "': ";
  auto fail = [&](const std::string& what) { throw ModelFileError(where + what); };
  constexpr std::size_t kFixed = 20;  // magic, version, R, K
  // A short file that starts like the magic is truncated, not foreign.
  const std::size_t magic_bytes = std::min(bytes.size(), kModelMagic.size());
  if (std::memcmp(bytes.data(), kModelMagic.data(), magic_bytes) != 0) {
    fail("not a DQN model file (bad magic; expected \"MRTADQN\")");
  }
  if (bytes.size() < kFixed) {
    fail("truncated (" + std::to_string(bytes.size()) + " bytes, shorter than the header)");
  }
  const std::uint32_t version = get_u32(bytes, 8);
  if (version != kModelVersion) {
    fail("unsupported format version " + std::to_string(version) + " (this build reads version " +
         std::to_string(kModelVersion) + ")");
  }
  const std::uint32_t count = get_u32(bytes, 12);
  const std::uint32_t k = get_u32(bytes, 16);
  if (count < 1 || count > 1000000 || k < 2 || k > 64) {
    fail("damaged header (" + std::to_string(count) + " networks, " + std::to_string(k) +
         " layer sizes)");
  }
  if (bytes.size() < kFixed + 4 * std::size_t{k}) {
    fail("truncated (" + std::to_string(bytes.size()) + " bytes, shorter than the header)");
  }
  std::vector<int> sizes;
  for (std::uint32_t i = 0; i < k; ++i) {
    const std::uint32_t n = get_u32(bytes, kFixed + 4 * std::size_t{i});
    if (n < 1 || n > 65536) {
      fail("damaged header (layer size " + std::to_string(n) + ")");
    }
    sizes.push_back(static_cast<int>(n));
  }
  const std::uint64_t per_net = parameter_count(sizes);
  const std::uint64_t expected_bytes = kFixed + 4 * std::uint64_t{k} + 4 * per_net * count + 8;
  if (bytes.size() != expected_bytes) {
    fail(std::string(bytes.size() < expected_bytes ? "truncated" : "damaged") + " (" +
         std::to_string(bytes.size()) + " bytes; its header announces " +
         std::to_string(expected_bytes) + ")");
  }
  const std::size_t body = bytes.size() - 8;
  if (fnv1a64(bytes.substr(0, body)) != get_u64(bytes, body)) {
    fail("checksum mismatch (the file is damaged)");
  }
  if (count != expected_count) {
    fail("holds " + std::to_string(count) + " networks, but the run has " +
         std::to_string(expected_count) + " robots");
  }
  if (sizes != expected_sizes) {
    fail("network shape " + shape_text(sizes) + " differs from the configured " +
         shape_text(expected_sizes));
  }
  std::vector<Mlp::Vector> nets;
  std::size_t at = kFixed + 4 * std::size_t{k};
  for (std::uint32_t r = 0; r < count; ++r) {
    Mlp::Vector p(static_cast<Eigen::Index>(per_net));
    for (Eigen::Index i = 0; i < p.size(); ++i, at += 4) {
      p(i) = std::bit_cast<float>(get_u32(bytes, at));
      if (!std::isfinite(p(i))) {
        fail("network " + std::to_string(r) + " has a non-finite weight");
      }
    }
    nets.push_back(std::move(p));
  }
  return nets;
}

// Writes atomically: a temporary file next to `path`, then a rename.
inline void save_model(const std::filesystem::path& path, const std::vector<const Mlp*>& nets) {
  const std::string bytes = encode_model(nets);
  std::filesystem::path temp = path;
  temp += ".tmp";
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(temp, ignored);
      throw ModelFileError("model file '" + path.string() + "': cannot write " + temp.string());
    }
  }
  std::error_code error;
  std::filesystem::rename(temp, path, error);
  if (error) {
    std::error_code ignored;
    std::filesystem::remove(temp, ignored);
    throw ModelFileError("model file '" + path.string() + "': cannot rename the temporary file (" +
                         error.message() + ")");
  }
}

inline std::vector<Mlp::Vector> load_model(const std::filesystem::path& path,
                                           const std::vector<int>& expected_sizes,
                                           std::size_t expected_count) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw ModelFileError("model file '" + path.string() + "': cannot open it");
  }
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) {
    throw ModelFileError("model file '" + path.string() + "': read error");
  }
  return decode_model(bytes, expected_sizes, expected_count, path.string());
}

}  // namespace mrta::nn

#endif  // MRTA_NN_MODEL_FILE_HPP
