// Adam (Kingma & Ba, "Adam: A Method for Stochastic Optimization", ICLR 2015,
// Algorithm 1), on a flat parameter vector. At step t, with gradient g:
//   m <- beta1 m + (1 - beta1) g
//   v <- beta2 v + (1 - beta2) g^2
//   m_hat = m / (1 - beta1^t),  v_hat = v / (1 - beta2^t)
//   theta <- theta - learning_rate m_hat / (sqrt(v_hat) + epsilon)
// (moments below 1e-30 in magnitude are flushed to 0, see kTiny)
// The defaults are Keras's (beta1 0.9, beta2 0.999, epsilon 1e-7, model 10).
#ifndef MRTA_NN_ADAM_HPP
#define MRTA_NN_ADAM_HPP

#include "eigen.hpp"

#include <cstdint>
#include <stdexcept>
#include <type_traits>

#include "kernels.hpp"  // the AVX dispatch

namespace mrta::nn {

struct AdamOptions {
  double learning_rate = 0.001;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double epsilon = 1e-7;
};

template <class T>
class BasicAdam {
 public:
  using Vector = Eigen::Matrix<T, Eigen::Dynamic, 1>;
  using ArrayT = Eigen::Array<T, Eigen::Dynamic, 1>;

  // Moments below this magnitude are set to 0. A weight whose gradient
  // stays 0 (a dead ReLU unit) sees its first moment decay by beta1 per
  // step into the denormal range, where arithmetic is very slow on many
  // processors; the flush changes its step by less than 1e-20.
  static constexpr float kTiny = 1e-30F;

  BasicAdam(Eigen::Index parameters, const AdamOptions& options)
      : options_(options), m_(Vector::Zero(parameters)), v_(Vector::Zero(parameters)) {
    if (!(options.learning_rate > 0.0)) {
      throw std::invalid_argument("adam: learning_rate must be > 0");
    }
    if (!(options.beta1 >= 0.0 && options.beta1 < 1.0)) {
      throw std::invalid_argument("adam: beta1 must be in [0, 1)");
    }
    if (!(options.beta2 >= 0.0 && options.beta2 < 1.0)) {
      throw std::invalid_argument("adam: beta2 must be in [0, 1)");
    }
    if (!(options.epsilon > 0.0)) {
      throw std::invalid_argument("adam: epsilon must be > 0");
    }
  }

  // One step of Algorithm 1 on theta with gradient g. No heap allocation.
  void step(Eigen::Ref<Vector> theta, const Eigen::Ref<const Vector>& g) {
    if (theta.size() != m_.size() || g.size() != m_.size()) {
      throw std::invalid_argument("adam: parameter and gradient sizes differ");
    }
    ++t_;
    // beta^t as running products, in double: 1 - beta^t is the delicate part.
    beta1_t_ *= options_.beta1;
    beta2_t_ *= options_.beta2;
    const T b1 = static_cast<T>(options_.beta1);
    const T b2 = static_cast<T>(options_.beta2);
    const T c1 = static_cast<T>(1.0 / (1.0 - beta1_t_));
    const T c2 = static_cast<T>(1.0 / (1.0 - beta2_t_));
    const T lr = static_cast<T>(options_.learning_rate);
    const T eps = static_cast<T>(options_.epsilon);
    T* theta_p = theta.data();
    const T* g_p = g.data();
    T* m_p = m_.data();
    T* v_p = v_.data();
    const Eigen::Index n = m_.size();
    Eigen::Index i = 0;
#if MRTA_NN_AVX_DISPATCH
    if constexpr (std::is_same_v<T, float>) {
      const kernel::Simd level = kernel::simd_level();
      if (level == kernel::Simd::Avx512) {
        i = adam_avx512(n, b1, b2, c1, c2, lr, eps, theta_p, g_p, m_p, v_p);
      }
      if (level != kernel::Simd::Portable) {
        i += adam_avx(n - i, b1, b2, c1, c2, lr, eps, theta_p + i, g_p + i, m_p + i, v_p + i);
      }
    }
#endif
    // Portable code (Eigen's packets), from i on; per element exactly the
    // operations of adam_avx, so the same bits.
    const Eigen::Index rest = n - i;
    if (rest > 0) {
      Eigen::Map<ArrayT> m(m_p + i, rest), v(v_p + i, rest), th(theta_p + i, rest);
      const Eigen::Map<const ArrayT> gr(g_p + i, rest);
      m = b1 * m + (T(1) - b1) * gr;
      v = b2 * v + (T(1) - b2) * (gr * gr);
      m = (m.abs() < T(kTiny)).select(T(0), m);
      v = (v < T(kTiny)).select(T(0), v);
      th = th - (lr * (c1 * m)) / ((c2 * v).sqrt() + eps);
    }
  }

  [[nodiscard]] std::int64_t steps() const {
    return t_;
  }
  [[nodiscard]] const AdamOptions& options() const {
    return options_;
  }
  [[nodiscard]] const Vector& first_moment() const {
    return m_;
  }
  [[nodiscard]] const Vector& second_moment() const {
    return v_;
  }
  // Forgets the moments and the step count (a fresh start).
  void reset() {
    m_.setZero();
    v_.setZero();
    t_ = 0;
    beta1_t_ = 1.0;
    beta2_t_ = 1.0;
  }

 private:
#if MRTA_NN_AVX_DISPATCH
  // Eight parameters at a time: the portable code's operations, in its order
  // (IEEE products, sums, square root and quotient are exact-rounded at any
  // vector width). Returns how many it updated.
  __attribute__((target("avx"))) static Eigen::Index adam_avx(Eigen::Index n, float b1, float b2,
                                                              float c1, float c2, float lr,
                                                              float eps, float* theta,
                                                              const float* g, float* m, float* v) {
    const __m256 vb1 = _mm256_set1_ps(b1), vb1c = _mm256_set1_ps(1.0F - b1);
    const __m256 vb2 = _mm256_set1_ps(b2), vb2c = _mm256_set1_ps(1.0F - b2);
    const __m256 vc1 = _mm256_set1_ps(c1), vc2 = _mm256_set1_ps(c2);
    const __m256 vlr = _mm256_set1_ps(lr), veps = _mm256_set1_ps(eps);
    const __m256 tiny = _mm256_set1_ps(kTiny), sign = _mm256_set1_ps(-0.0F);
    Eigen::Index i = 0;
    for (; i + 8 <= n; i += 8) {
      const __m256 gi = _mm256_loadu_ps(g + i);
      __m256 mi =
          _mm256_add_ps(_mm256_mul_ps(vb1, _mm256_loadu_ps(m + i)), _mm256_mul_ps(vb1c, gi));
      __m256 vi = _mm256_add_ps(_mm256_mul_ps(vb2, _mm256_loadu_ps(v + i)),
                                _mm256_mul_ps(vb2c, _mm256_mul_ps(gi, gi)));
      // Flush tiny moments to zero (see kTiny).
      mi = _mm256_andnot_ps(_mm256_cmp_ps(_mm256_andnot_ps(sign, mi), tiny, _CMP_LT_OQ), mi);
      vi = _mm256_andnot_ps(_mm256_cmp_ps(vi, tiny, _CMP_LT_OQ), vi);
      const __m256 step =
          _mm256_div_ps(_mm256_mul_ps(vlr, _mm256_mul_ps(vc1, mi)),
                        _mm256_add_ps(_mm256_sqrt_ps(_mm256_mul_ps(vc2, vi)), veps));
      _mm256_storeu_ps(m + i, mi);
      _mm256_storeu_ps(v + i, vi);
      _mm256_storeu_ps(theta + i, _mm256_sub_ps(_mm256_loadu_ps(theta + i), step));
    }
    return i;
  }

  // Sixteen parameters at a time, adam_avx's operations (AVX-512F only).
  __attribute__((target("avx512f"))) static Eigen::Index adam_avx512(Eigen::Index n, float b1,
                                                                     float b2, float c1, float c2,
                                                                     float lr, float eps,
                                                                     float* theta, const float* g,
                                                                     float* m, float* v) {
    const __m512 vb1 = _mm512_set1_ps(b1), vb1c = _mm512_set1_ps(1.0F - b1);
    const __m512 vb2 = _mm512_set1_ps(b2), vb2c = _mm512_set1_ps(1.0F - b2);
    const __m512 vc1 = _mm512_set1_ps(c1), vc2 = _mm512_set1_ps(c2);
    const __m512 vlr = _mm512_set1_ps(lr), veps = _mm512_set1_ps(eps);
    const __m512 tiny = _mm512_set1_ps(kTiny);
    // The masked square root, every lane set: the plain one trips GCC 12's
    // maybe-uninitialized warning inside its header.
    const __mmask16 all = 0xFFFF;
    Eigen::Index i = 0;
    for (; i + 16 <= n; i += 16) {
      const __m512 gi = _mm512_loadu_ps(g + i);
      __m512 mi =
          _mm512_add_ps(_mm512_mul_ps(vb1, _mm512_loadu_ps(m + i)), _mm512_mul_ps(vb1c, gi));
      __m512 vi = _mm512_add_ps(_mm512_mul_ps(vb2, _mm512_loadu_ps(v + i)),
                                _mm512_mul_ps(vb2c, _mm512_mul_ps(gi, gi)));
      // Flush tiny moments to zero (see kTiny): keep the lanes not below it.
      mi = _mm512_maskz_mov_ps(_mm512_cmp_ps_mask(_mm512_abs_ps(mi), tiny, _CMP_NLT_UQ), mi);
      vi = _mm512_maskz_mov_ps(_mm512_cmp_ps_mask(vi, tiny, _CMP_NLT_UQ), vi);
      const __m512 step =
          _mm512_div_ps(_mm512_mul_ps(vlr, _mm512_mul_ps(vc1, mi)),
                        _mm512_add_ps(_mm512_maskz_sqrt_ps(all, _mm512_mul_ps(vc2, vi)), veps));
      _mm512_storeu_ps(m + i, mi);
      _mm512_storeu_ps(v + i, vi);
      _mm512_storeu_ps(theta + i, _mm512_sub_ps(_mm512_loadu_ps(theta + i), step));
    }
    return i;
  }
#endif

  AdamOptions options_;
  Vector m_, v_;
  std::int64_t t_ = 0;
  double beta1_t_ = 1.0, beta2_t_ = 1.0;
};

using Adam = BasicAdam<float>;

}  // namespace mrta::nn

#endif  // MRTA_NN_ADAM_HPP
