// Adam (Kingma & Ba 2015, Algorithm 1) in the learning library, checked
// against steps computed by hand.
#define EIGEN_RUNTIME_NO_MALLOC  // every test file that includes nn/ sets it
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "nn/adam.hpp"

using namespace mrta::nn;

TEST_CASE("nn: Adam takes the hand-computed steps of Algorithm 1") {
  // lr 0.1, beta1 0.9, beta2 0.999, epsilon 1e-8; theta0 = (1, -2, 0.5).
  AdamOptions options{0.1, 0.9, 0.999, 1e-8};
  BasicAdam<double> adam(3, options);
  Eigen::Vector3d theta(1.0, -2.0, 0.5);

  // t = 1, g = (0.1, -0.2, 0): m = 0.1 g, v = 0.001 g^2, so m_hat = g and
  // v_hat = g^2: each weight moves by lr g / (|g| + eps), i.e. about lr
  // against the sign of its gradient; a zero gradient does not move.
  adam.step(theta, Eigen::Vector3d(0.1, -0.2, 0.0));
  CHECK(adam.steps() == 1);
  CHECK(adam.first_moment()(1) == doctest::Approx(-0.02));
  CHECK(adam.second_moment()(1) == doctest::Approx(4e-5));
  CHECK(theta(0) == doctest::Approx(1.0 - 0.1 * 0.1 / (0.1 + 1e-8)).epsilon(1e-14));
  CHECK(theta(1) == doctest::Approx(-2.0 + 0.1 * 0.2 / (0.2 + 1e-8)).epsilon(1e-14));
  CHECK(theta(2) == 0.5);

  // t = 2, g = (0.3, 0.1, -0.4): m = 0.9 m1 + 0.1 g = (0.039, -0.008, -0.04),
  // v = 0.999 v1 + 0.001 g^2 = (9.999e-5, 4.996e-5, 1.6e-4),
  // m_hat = m / (1 - 0.9^2) = m / 0.19, v_hat = v / (1 - 0.999^2) = v / 0.001999.
  // Component 0: m_hat = 0.2052631..., sqrt(v_hat) = 0.2236515...,
  // theta = 0.90000001 - 0.1 * 0.2052631 / 0.2236515 = 0.8082219022...
  adam.step(theta, Eigen::Vector3d(0.3, 0.1, -0.4));
  CHECK(theta(0) == doctest::Approx(0.8082219022055899).epsilon(1e-12));
  CHECK(theta(1) == doctest::Approx(-1.8733663027186758).epsilon(1e-12));
  CHECK(theta(2) == doctest::Approx(0.5744136797264351).epsilon(1e-12));
  CHECK(adam.first_moment()(0) == doctest::Approx(0.039));
  CHECK(adam.second_moment()(2) == doctest::Approx(1.6e-4));

  adam.reset();
  CHECK(adam.steps() == 0);
  CHECK(adam.first_moment().isZero());
}

TEST_CASE("nn: Adam in float follows Adam in double") {
  AdamOptions options;  // Keras defaults: 0.001, 0.9, 0.999, 1e-7
  BasicAdam<double> wide(4, options);
  Adam narrow(4, options);
  Eigen::Vector4d theta_d(0.3, -0.1, 0.7, 0.0);
  Eigen::VectorXf theta_f = theta_d.cast<float>();
  for (int t = 0; t < 50; ++t) {
    const Eigen::Vector4d g(std::sin(t), std::cos(0.5 * t), 0.01 * t, -1.0);
    wide.step(theta_d, g);
    Eigen::VectorXf gf = g.cast<float>();
    narrow.step(theta_f, gf);
  }
  CHECK((theta_f.cast<double>() - theta_d).cwiseAbs().maxCoeff() < 1e-5);
  // A constant gradient -1 moves the weight by about lr per step.
  CHECK(theta_d(3) == doctest::Approx(50 * 0.001).epsilon(1e-3));
}

TEST_CASE("nn: Adam refuses bad options and mismatched sizes") {
  CHECK_THROWS_AS(Adam(3, AdamOptions{0.0, 0.9, 0.999, 1e-7}), std::invalid_argument);
  CHECK_THROWS_AS(Adam(3, AdamOptions{0.1, 1.0, 0.999, 1e-7}), std::invalid_argument);
  CHECK_THROWS_AS(Adam(3, AdamOptions{0.1, 0.9, 0.999, 0.0}), std::invalid_argument);
  Adam adam(3, AdamOptions{});
  Eigen::VectorXf theta = Eigen::VectorXf::Zero(2);
  CHECK_THROWS_AS(adam.step(theta, Eigen::VectorXf::Zero(2)), std::invalid_argument);
}

TEST_CASE("nn: Adam in float gives the bits of the scalar formula, whatever the SIMD path") {
  // Every vector level of this machine (kernels.hpp), each on its own Adam.
  const kernel::Simd best = kernel::simd_level();
  for (int level = 0; level <= static_cast<int>(best); ++level) {
    CAPTURE(level);
    kernel::set_simd_cap(static_cast<kernel::Simd>(level));
    const AdamOptions options{0.01, 0.9, 0.999, 1e-7};
    const Eigen::Index n = 61;  // not a multiple of any vector width, above 16 + 8
    Adam adam(n, options);
    Eigen::VectorXf theta(n), g(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      theta(i) = 0.1F * static_cast<float>(i) - 1.0F;
    }
    std::vector<float> ref(theta.data(), theta.data() + n), m(n, 0.0F), v(n, 0.0F);
    double b1t = 1.0, b2t = 1.0;
    for (int t = 1; t <= 5; ++t) {
      for (Eigen::Index i = 0; i < n; ++i) {
        g(i) = std::sin(0.7F * static_cast<float>(i * t)) * 0.5F;
      }
      adam.step(theta, g);
      b1t *= 0.9;
      b2t *= 0.999;
      const float b1 = 0.9F, b2 = 0.999F, lr = 0.01F, eps = 1e-7F;
      const auto c1 = static_cast<float>(1.0 / (1.0 - b1t));
      const auto c2 = static_cast<float>(1.0 / (1.0 - b2t));
      for (std::size_t i = 0; i < ref.size(); ++i) {
        const float gi = g(static_cast<Eigen::Index>(i));
        m[i] = b1 * m[i] + (1.0F - b1) * gi;
        v[i] = b2 * v[i] + (1.0F - b2) * (gi * gi);
        ref[i] = ref[i] - (lr * (c1 * m[i])) / (std::sqrt(c2 * v[i]) + eps);
      }
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      CAPTURE(i);
      CHECK(theta(i) == ref[static_cast<std::size_t>(i)]);
    }
  }
  kernel::set_simd_cap(kernel::Simd::Avx512);
}
