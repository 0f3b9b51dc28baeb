// libFuzzer target: the DQN model-file reader (plugins/dqn/nn/model_file.hpp).
//
// Every input is decoded three ways: as the dqn plugin would for the
// baseline (7 robots of the default shape); against the count and shape its
// own header announces; and the same with its checksum rewritten to match,
// so that mutations reach the checks behind the checksum. ModelFileError is
// a refused input. A file that is accepted holds finite weights of the
// announced shape, and encoding them again gives back the very same bytes.
#include <string>
#include <string_view>
#include <vector>

#include "harness.hpp"
#include "nn/model_file.hpp"

namespace {

using mrta::nn::Mlp;

// The dqn plugin's default network: 9 inputs, two hidden layers of 32, 3 outputs.
const std::vector<int> kDefaultShape{9, 32, 32, 3};

void decode_and_check(const std::string& bytes, const std::vector<int>& shape, std::size_t count) {
  mrta::fuzz::run<mrta::nn::ModelFileError>([&] {
    const std::vector<Mlp::Vector> params = mrta::nn::decode_model(bytes, shape, count, "fuzz.dqn");
    MRTA_FUZZ_CHECK(params.size() == count);
    std::vector<Mlp> nets;
    nets.reserve(count);
    for (const Mlp::Vector& p : params) {
      nets.emplace_back(shape);
      MRTA_FUZZ_CHECK(p.size() == nets.back().parameters().size());
      MRTA_FUZZ_CHECK(p.allFinite());
      nets.back().parameters() = p;
    }
    std::vector<const Mlp*> pointers;
    for (const Mlp& net : nets) {
      pointers.push_back(&net);
    }
    MRTA_FUZZ_CHECK(mrta::nn::encode_model(pointers) == bytes);
  });
}

// The count and shape in the header, if it has them (format of model_file.hpp).
bool header_of(std::string_view bytes, std::vector<int>& shape, std::size_t& count) {
  using mrta::nn::model_detail::get_u32;
  if (bytes.size() < 20) {
    return false;
  }
  count = get_u32(bytes, 12);
  const std::uint32_t k = get_u32(bytes, 16);
  if (count < 1 || count > 64 || k < 2 || k > 64 || bytes.size() < 20 + 4 * std::size_t{k}) {
    return false;
  }
  shape.clear();
  for (std::uint32_t i = 0; i < k; ++i) {
    const std::uint32_t n = get_u32(bytes, 20 + 4 * std::size_t{i});
    if (n < 1 || n > 65536) {
      return false;
    }
    shape.push_back(static_cast<int>(n));
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string bytes(mrta::fuzz::text_of(data, size));
  decode_and_check(bytes, kDefaultShape, 7);
  std::vector<int> shape;
  std::size_t count = 0;
  if (!header_of(bytes, shape, count)) {
    return 0;
  }
  decode_and_check(bytes, shape, count);
  if (bytes.size() >= 28) {
    const std::size_t body = bytes.size() - 8;
    const std::uint64_t sum =
        mrta::nn::model_detail::fnv1a64(std::string_view(bytes).substr(0, body));
    for (std::size_t i = 0; i < 8; ++i) {
      bytes[body + i] = static_cast<char>((sum >> (8 * i)) & 0xffU);
    }
    decode_and_check(bytes, shape, count);
  }
  return 0;
}
