// The DQN model file (plugins/dqn/nn/model_file.hpp): round trip, and every
// kind of bad file refused whole with a clear message.
#define EIGEN_RUNTIME_NO_MALLOC  // every test file that includes nn/ sets it
#include <doctest/doctest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "nn/model_file.hpp"

using namespace mrta::nn;

namespace {

const std::vector<int> kShape{9, 32, 32, 3};

std::vector<Mlp> networks(int count, std::uint64_t seed, const std::vector<int>& shape = kShape) {
  std::mt19937_64 rng(seed);
  std::vector<Mlp> nets;
  for (int i = 0; i < count; ++i) {
    nets.emplace_back(shape);
    nets.back().init_glorot(rng);
    nets.back().bias(0).setConstant(0.25F * static_cast<float>(i));
  }
  return nets;
}

std::vector<const Mlp*> pointers(const std::vector<Mlp>& nets) {
  std::vector<const Mlp*> out;
  for (const Mlp& n : nets) {
    out.push_back(&n);
  }
  return out;
}

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("mrtasim_test_" + std::to_string(::getpid()) + "_" + name);
}

std::string read_all(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_all(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

doctest::String decode_error(const std::string& bytes, std::size_t robots = 3,
                             const std::vector<int>& shape = kShape) {
  try {
    decode_model(bytes, shape, robots, "m.dqn");
  } catch (const ModelFileError& error) {
    return error.what();
  }
  return "accepted";
}

}  // namespace

TEST_CASE("nn: a model file round-trips every network exactly") {
  const std::vector<Mlp> nets = networks(3, 1);
  const auto path = temp_file("roundtrip.dqn");
  save_model(path, pointers(nets));
  CHECK_FALSE(std::filesystem::exists(path.string() + ".tmp"));  // renamed into place
  // 20 header bytes + 4 sizes + 3 x 1475 floats + the checksum.
  CHECK(std::filesystem::file_size(path) == 20 + 4 * 4 + 3 * 1475 * 4 + 8);
  const std::string bytes = read_all(path);
  CHECK(bytes.substr(0, 8) == std::string("MRTADQN\0", 8));
  const std::vector<Mlp::Vector> loaded = load_model(path, kShape, 3);
  REQUIRE(loaded.size() == 3);
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(loaded[i] == nets[i].parameters());
  }
  std::filesystem::remove(path);
}

TEST_CASE("nn: damaged, truncated and mismatched model files are refused") {
  const std::string good = encode_model(pointers(networks(3, 2)));
  REQUIRE(decode_error(good) == "accepted");

  SUBCASE("truncated") {
    CHECK(decode_error(good.substr(0, good.size() - 1)) ==
          doctest::Contains(("truncated (" + std::to_string(good.size() - 1) + " bytes").c_str()));
    CHECK(decode_error(good.substr(0, 12)) == doctest::Contains("truncated"));
    CHECK(decode_error(good.substr(0, 4)) == doctest::Contains("truncated"));
    CHECK(decode_error("") == doctest::Contains("truncated"));
  }
  SUBCASE("trailing bytes") {
    CHECK(decode_error(good + "x") == doctest::Contains("damaged"));
  }
  SUBCASE("a flipped byte in the weights fails the checksum") {
    for (const std::size_t at : {std::size_t{40}, good.size() / 2, good.size() - 9}) {
      std::string bad = good;
      bad[at] = static_cast<char>(bad[at] ^ 0x10);
      CHECK(decode_error(bad) == doctest::Contains("checksum mismatch"));
    }
    std::string bad = good;
    bad[bad.size() - 1] = static_cast<char>(bad[bad.size() - 1] ^ 0x01);  // the checksum itself
    CHECK(decode_error(bad) == doctest::Contains("checksum mismatch"));
  }
  SUBCASE("wrong magic") {
    std::string bad = good;
    bad[0] = 'X';
    CHECK(decode_error(bad) == doctest::Contains("not a DQN model file (bad magic"));
    CHECK(decode_error("hello world, this is not a model") == doctest::Contains("bad magic"));
  }
  SUBCASE("unsupported version") {
    std::string bad = good;
    bad[8] = 2;
    CHECK(decode_error(bad) == doctest::Contains("unsupported format version 2"));
  }
  SUBCASE("wrong robot count") {
    CHECK(decode_error(good, 5) == doctest::Contains("holds 3 networks, but the run has 5 robots"));
  }
  SUBCASE("wrong shape") {
    CHECK(decode_error(good, 3, {9, 16, 16, 3}) ==
          doctest::Contains("network shape 9-32-32-3 differs from the configured 9-16-16-3"));
    const std::string other = encode_model(pointers(networks(3, 2, {9, 64, 3})));
    CHECK(decode_error(other) == doctest::Contains("network shape 9-64-3 differs"));
  }
  SUBCASE("a non-finite weight with a valid checksum") {
    std::vector<Mlp> nets = networks(3, 2);
    nets[1].parameters()(7) = std::numeric_limits<float>::infinity();
    CHECK(decode_error(encode_model(pointers(nets))) ==
          doctest::Contains("network 1 has a non-finite weight"));
  }
  SUBCASE("a missing file") {
    CHECK_THROWS_WITH_AS(load_model(temp_file("missing.dqn"), kShape, 3),
                         doctest::Contains("cannot open"), ModelFileError);
  }
}

TEST_CASE("nn: saving over an existing model replaces it whole") {
  const auto path = temp_file("replace.dqn");
  write_all(path, "old content");
  const std::vector<Mlp> nets = networks(2, 4);
  save_model(path, pointers(nets));
  CHECK(load_model(path, kShape, 2)[1] == nets[1].parameters());
  std::filesystem::remove(path);
  CHECK_THROWS_AS(save_model(temp_file("no/such/dir/x.dqn"), pointers(nets)), ModelFileError);
}
