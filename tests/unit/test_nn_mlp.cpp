// The learning library's MLP (plugins/dqn/nn): backward pass against central
// finite differences, initialisation, no allocation on the inference path,
// and learning small known functions.
#define EIGEN_RUNTIME_NO_MALLOC  // every test file that includes nn/ sets it
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <vector>

#include "nn/adam.hpp"
#include "nn/loss.hpp"
#include "nn/mlp.hpp"

using namespace mrta::nn;

namespace {

template <class T>
using MatrixT = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;

// Uniform matrix in [-scale, scale) from a seeded stream (portable draws).
template <class T>
MatrixT<T> uniform(Eigen::Index rows, Eigen::Index cols, std::mt19937_64& rng, double scale) {
  MatrixT<T> m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    m.data()[i] = static_cast<T>((2.0 * uniform_unit(rng) - 1.0) * scale);
  }
  return m;
}

// Random weights *and* biases, so every parameter has a gradient to check.
template <class T>
void randomise(BasicMlp<T>& net, std::mt19937_64& rng) {
  auto& p = net.parameters();
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    p(i) = static_cast<T>(2.0 * uniform_unit(rng) - 1.0);
  }
}

// The three losses the library is used with: regression on every output
// (MSE, Huber) and the DQN loss on one chosen output per sample.
enum class Kind { Mse, Huber, ChosenAction };

template <class T>
T loss_and_gradient(BasicMlp<T>& net, const MatrixT<T>& x, const MatrixT<T>& y,
                    const std::vector<int>& chosen, Kind kind, MatrixT<T>& dout) {
  const MatrixT<T> out = net.forward_batch(x);
  if (kind == Kind::ChosenAction) {
    const Loss<T> mse{LossKind::Mse};
    dout = MatrixT<T>::Zero(out.rows(), out.cols());
    T total = 0;
    for (Eigen::Index i = 0; i < out.cols(); ++i) {
      const int a = chosen[static_cast<std::size_t>(i)];
      const T r = out(a, i) - y(a, i);
      total += mse.value(r);
      dout(a, i) = mse.derivative(r) / static_cast<T>(out.cols());
    }
    return total / static_cast<T>(out.cols());
  }
  const Loss<T> loss{kind == Kind::Mse ? LossKind::Mse : LossKind::Huber, T(0.3)};
  return regression_loss(loss, out, y, dout);
}

}  // namespace

TEST_CASE("nn: the backward pass matches central finite differences for every parameter") {
  for (const Kind kind : {Kind::Mse, Kind::Huber, Kind::ChosenAction}) {
    CAPTURE(static_cast<int>(kind));
    std::mt19937_64 rng(7);
    BasicMlp<double> net({3, 5, 4, 2}, 6);
    randomise(net, rng);
    const MatrixT<double> x = uniform<double>(3, 6, rng, 1.0);
    const MatrixT<double> y = uniform<double>(2, 6, rng, 1.5);
    const std::vector<int> chosen{0, 1, 1, 0, 1, 0};
    MatrixT<double> dout;
    loss_and_gradient(net, x, y, chosen, kind, dout);
    BasicMlp<double>::Vector analytic;
    net.backward(dout, analytic);
    REQUIRE(analytic.size() == net.parameter_count());
    REQUIRE(net.parameter_count() == 5 * 4 + 4 * 6 + 2 * 5);

    const double h = 1e-6;
    int nonzero = 0;
    for (Eigen::Index i = 0; i < net.parameter_count(); ++i) {
      const double saved = net.parameters()(i);
      net.parameters()(i) = saved + h;
      const double up = loss_and_gradient(net, x, y, chosen, kind, dout);
      net.parameters()(i) = saved - h;
      const double down = loss_and_gradient(net, x, y, chosen, kind, dout);
      net.parameters()(i) = saved;
      const double numeric = (up - down) / (2 * h);
      CAPTURE(i);
      CHECK(analytic(i) == doctest::Approx(numeric).epsilon(1e-6).scale(1.0));
      nonzero += std::abs(numeric) > 1e-9 ? 1 : 0;
    }
    // The check is not vacuous: most parameters have a gradient.
    CHECK(nonzero > net.parameter_count() / 2);
  }
}

TEST_CASE("nn: the float network computes the same gradient as the double one") {
  std::mt19937_64 rng(11);
  BasicMlp<double> wide({9, 32, 32, 3}, 24);
  randomise(wide, rng);
  BasicMlp<float> narrow({9, 32, 32, 3}, 24);
  narrow.parameters() = wide.parameters().cast<float>();
  const MatrixT<double> x = uniform<double>(9, 24, rng, 1.0);
  const MatrixT<double> y = uniform<double>(3, 24, rng, 1.0);
  const std::vector<int> chosen(24, 1);
  MatrixT<double> dd;
  MatrixT<float> df;
  loss_and_gradient(wide, x, y, chosen, Kind::Mse, dd);
  loss_and_gradient<float>(narrow, x.cast<float>(), y.cast<float>(), chosen, Kind::Mse, df);
  BasicMlp<double>::Vector gd;
  BasicMlp<float>::Vector gf;
  wide.backward(dd, gd);
  narrow.backward(df, gf);
  const double scale = gd.cwiseAbs().maxCoeff();
  REQUIRE(scale > 0.0);
  CHECK((gf.cast<double>() - gd).cwiseAbs().maxCoeff() < 1e-4 * scale);
}

TEST_CASE("nn: forward of one state equals the batch forward, bit for bit") {
  std::mt19937_64 rng(3);
  Mlp net({9, 32, 32, 3}, 24);
  net.init_glorot(rng);
  const Eigen::MatrixXf x = uniform<float>(9, 24, rng, 1.0);
  const Eigen::MatrixXf batch = net.forward_batch(x);
  for (Eigen::Index i = 0; i < x.cols(); ++i) {
    float q[3];
    net.forward(x.col(i).data(), q);
    for (int a = 0; a < 3; ++a) {
      CHECK(q[a] == batch(a, i));
    }
  }
  // And it is a real network: a hand-computed forward agrees.
  Eigen::VectorXf h = x.col(0);
  for (int l = 0; l < net.layers(); ++l) {
    Eigen::VectorXf z = net.weights(l) * h + net.bias(l);
    h = l + 1 < net.layers() ? Eigen::VectorXf(z.cwiseMax(0.0F)) : z;
  }
  for (int a = 0; a < 3; ++a) {
    CHECK(batch(a, 0) == doctest::Approx(h(a)).epsilon(1e-5));
  }
}

TEST_CASE("nn: inference and the backward pass do not allocate") {
  std::mt19937_64 rng(5);
  Mlp net({9, 32, 32, 3}, 24);
  net.init_glorot(rng);
  Mlp::Vector grad(net.parameter_count());
  const Eigen::MatrixXf x = uniform<float>(9, 24, rng, 1.0);
  const Eigen::MatrixXf dout = uniform<float>(3, 24, rng, 1.0);
  float q[3];
  Eigen::internal::set_is_malloc_allowed(false);
  net.forward(x.data(), q);  // Eigen asserts if anything allocates here
  net.forward_batch(x);
  net.backward(dout, grad);
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(std::isfinite(q[0]));
  CHECK(grad.allFinite());
}

TEST_CASE("nn: Glorot-uniform initialisation: bounded weights, zero biases, seeded") {
  std::mt19937_64 a(42), b(42), c(43);
  Mlp x({200, 100, 3}), y({200, 100, 3}), z({200, 100, 3});
  x.parameters().setOnes();  // init must overwrite the biases too
  x.init_glorot(a);
  y.init_glorot(b);
  z.init_glorot(c);
  CHECK(x.parameters() == y.parameters());
  CHECK(x.parameters() != z.parameters());
  const double limit = std::sqrt(6.0 / 300.0);
  const auto w = x.weights(0);
  CHECK(w.cwiseAbs().maxCoeff() <= limit);
  CHECK(x.bias(0).isZero());
  CHECK(x.bias(1).isZero());
  // U(-a, a) has mean 0 and variance a^2 / 3.
  const double mean = w.cast<double>().mean();
  const double var = (w.cast<double>().array() - mean).square().mean();
  CHECK(std::abs(mean) < 0.01);
  CHECK(var == doctest::Approx(limit * limit / 3).epsilon(0.03));
  CHECK(x.weights(1).cwiseAbs().maxCoeff() <= std::sqrt(6.0 / 103.0));
}

TEST_CASE("nn: a network learns XOR to a low loss") {
  std::mt19937_64 rng(1);
  Mlp net({2, 16, 1}, 4);
  net.init_glorot(rng);
  Eigen::MatrixXf x(2, 4);
  x << 0, 0, 1, 1, 0, 1, 0, 1;
  Eigen::MatrixXf y(1, 4);
  y << 0, 1, 1, 0;
  AdamOptions options;
  options.learning_rate = 0.01;
  Adam adam(net.parameter_count(), options);
  const Loss<float> mse{LossKind::Mse};
  Eigen::MatrixXf dout;
  Mlp::Vector grad;
  float first = 0.0F, loss = 0.0F;
  for (int step = 0; step < 2000; ++step) {
    loss = regression_loss(mse, net.forward_batch(x), y, dout);
    first = step == 0 ? loss : first;
    net.backward(dout, grad);
    adam.step(net.parameters(), grad);
  }
  CHECK(first > 0.1F);
  CHECK(loss < 1e-3F);
  const Eigen::MatrixXf out = net.forward_batch(x);
  for (int i = 0; i < 4; ++i) {
    CHECK(std::abs(out(0, i) - y(0, i)) < 0.05F);
  }
}

TEST_CASE("nn: a network recovers a linear map") {
  std::mt19937_64 rng(2);
  Eigen::MatrixXf map(2, 3);
  map << 0.5F, -1.0F, 2.0F, 1.5F, 0.25F, -0.75F;
  const Eigen::Vector2f offset(0.1F, -0.3F);
  const Eigen::MatrixXf x = uniform<float>(3, 32, rng, 1.0);
  const Eigen::MatrixXf y = (map * x).colwise() + offset;
  Mlp net({3, 2}, 32);  // no hidden layer: an affine map
  net.init_glorot(rng);
  AdamOptions options;
  options.learning_rate = 0.02;
  Adam adam(net.parameter_count(), options);
  const Loss<float> mse{LossKind::Mse};
  Eigen::MatrixXf dout;
  Mlp::Vector grad;
  float loss = 0.0F;
  for (int step = 0; step < 3000; ++step) {
    loss = regression_loss(mse, net.forward_batch(x), y, dout);
    net.backward(dout, grad);
    adam.step(net.parameters(), grad);
  }
  CHECK(loss < 1e-6F);
  CHECK((net.weights(0) - map).cwiseAbs().maxCoeff() < 1e-3F);
  CHECK((net.bias(0) - offset).cwiseAbs().maxCoeff() < 1e-3F);
}

TEST_CASE("nn: the losses and their derivatives") {
  const Loss<double> mse{LossKind::Mse};
  const Loss<double> huber{LossKind::Huber, 1.0};
  CHECK(mse.value(-3.0) == 9.0);
  CHECK(mse.derivative(-3.0) == -6.0);
  CHECK(huber.value(0.5) == 0.125);  // r^2 / 2 inside
  CHECK(huber.value(-3.0) == 2.5);   // delta (|r| - delta / 2) outside
  CHECK(huber.derivative(0.5) == 0.5);
  CHECK(huber.derivative(-3.0) == -1.0);
  CHECK(huber.derivative(3.0) == 1.0);
  CHECK(parse_loss("huber") == LossKind::Huber);
  CHECK_THROWS_WITH_AS(parse_loss("l1"), doctest::Contains("\"mse\" or \"huber\""),
                       std::invalid_argument);
}

TEST_CASE("nn: bad network shapes are refused") {
  CHECK_THROWS_AS(Mlp({9}), std::invalid_argument);
  CHECK_THROWS_AS(Mlp({9, 0, 3}), std::invalid_argument);
  CHECK_THROWS_AS(Mlp({9, 3}, 0), std::invalid_argument);
  Mlp net({2, 2}, 2);
  CHECK_THROWS_AS(net.forward_batch(Eigen::MatrixXf::Zero(2, 3)), std::invalid_argument);
  CHECK(shape_text({9, 32, 32, 3}) == "9-32-32-3");
}

TEST_CASE("nn: the run-time AVX and AVX-512 kernels give the same bits as the portable code") {
  const int here = static_cast<int>(kernel::simd_level());
  MESSAGE("vector level of this machine (0 SSE2, 1 AVX, 2 AVX-512): " << here);
  std::mt19937_64 rng(13);
  struct Shape {
    Eigen::Index m, n, k;
    bool transposed_b, bias, relu;
  };
  const Shape shapes[] = {{32, 24, 9, false, true, true},   {32, 24, 32, false, true, true},
                          {3, 24, 32, false, true, false},  {32, 9, 24, true, false, false},
                          {32, 32, 24, true, false, false}, {64, 1, 32, false, true, true},
                          {40, 7, 5, false, true, true},    {32, 24, 3, false, false, false},
                          {3, 48, 32, false, true, false},  {2, 13, 7, true, true, true},
                          {32, 48, 32, false, true, true},  {35, 6, 32, false, false, true}};
  // Every level this machine has, each against the portable code.
  const kernel::Simd best = kernel::simd_level();
  for (int level = 0; level <= static_cast<int>(best); ++level) {
    CAPTURE(level);
    kernel::set_simd_cap(static_cast<kernel::Simd>(level));
    REQUIRE(static_cast<int>(kernel::simd_level()) == level);
    for (const Shape& s : shapes) {
      CAPTURE(s.m);
      CAPTURE(s.n);
      CAPTURE(s.k);
      const Eigen::MatrixXf a = uniform<float>(s.m, s.k, rng, 1.0);
      const Eigen::MatrixXf b =
          s.transposed_b ? uniform<float>(s.n, s.k, rng, 1.0) : uniform<float>(s.k, s.n, rng, 1.0);
      const Eigen::VectorXf bias = uniform<float>(s.m, 1, rng, 0.5);
      const Eigen::Index brs = s.transposed_b ? s.n : 1;
      const Eigen::Index bcs = s.transposed_b ? 1 : s.k;
      Eigen::MatrixXf fast(s.m, s.n), portable(s.m, s.n);
      kernel::gemm_nn<float>(s.m, s.n, s.k, a.data(), s.m, b.data(), brs, bcs, fast.data(), s.m,
                             s.bias ? bias.data() : nullptr, s.relu);
      kernel::gemm_nn_portable<float>(s.m, s.n, s.k, a.data(), s.m, b.data(), brs, bcs,
                                      portable.data(), s.m, s.bias ? bias.data() : nullptr, s.relu);
      CHECK(fast == portable);
      // And both compute the product.
      const Eigen::MatrixXf bb = s.transposed_b ? Eigen::MatrixXf(b.transpose()) : b;
      Eigen::MatrixXf expected = a * bb;
      if (s.bias) {
        expected.colwise() += bias;
      }
      if (s.relu) {
        expected = expected.cwiseMax(0.0F);
      }
      CHECK((fast - expected).cwiseAbs().maxCoeff() < 1e-4F);
    }
  }
  kernel::set_simd_cap(kernel::Simd::Avx512);
}
