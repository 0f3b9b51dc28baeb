// Small dense matrix products for the MLP, written as register-blocked loops.
//
// The networks are tiny (9-32-32-3, batches of 24): general GEMM routines
// spend most of their time packing and dispatching at these sizes. These
// loops keep a block of the result in fixed-size Eigen vectors, which Eigen
// maps onto SIMD registers (plain SSE2 on x86-64; no -march or fast-math
// needed). Every sum is accumulated in a fixed order spelled out in the code,
// so the results are the same whatever the vector width the compiler picks.
//
// All matrices are column-major with a leading dimension (column stride).
#ifndef MRTA_NN_KERNELS_HPP
#define MRTA_NN_KERNELS_HPP

#include "eigen.hpp"

#include <cstddef>
#include <type_traits>

// Run-time AVX dispatch on x86-64 with GCC or Clang (define MRTA_NN_NO_AVX
// to build the portable code only).
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(MRTA_NN_NO_AVX)
#define MRTA_NN_AVX_DISPATCH 1
#include <immintrin.h>
#else
#define MRTA_NN_AVX_DISPATCH 0
#endif

namespace mrta::nn::kernel {

using Index = std::ptrdiff_t;

namespace detail {

// C[i0..i0+MR, j0..j0+NR] = init + sum_k A[i, k] B(k, j), where
// B(k, j) = b[k * brs + j * bcs] and init is bias[i] (or 0 when bias is
// null); ReLU on store when relu is set. The k loop is outermost, so each
// accumulator sums in k order.
template <class T, int MR, int NR>
inline void block_nn(Index K, const T* a, Index lda, const T* b, Index brs, Index bcs, T* c,
                     Index ldc, const T* bias, bool relu) {
  using Column = Eigen::Matrix<T, MR, 1>;
  Column acc[NR];
  for (int j = 0; j < NR; ++j) {
    if (bias != nullptr) {
      acc[j] = Eigen::Map<const Column>(bias);
    } else {
      acc[j].setZero();
    }
  }
  for (Index k = 0; k < K; ++k) {
    const Eigen::Map<const Column> ak(a + k * lda);
    const T* bk = b + k * brs;
    for (int j = 0; j < NR; ++j) {
      acc[j] += ak * bk[j * bcs];
    }
  }
  for (int j = 0; j < NR; ++j) {
    Eigen::Map<Column> cj(c + j * ldc);
    if (relu) {
      cj = acc[j].cwiseMax(T(0));
    } else {
      cj = acc[j];
    }
  }
}

template <class T, int NR>
inline void columns_nn(Index M, Index K, const T* a, Index lda, const T* b, Index brs, Index bcs,
                       T* c, Index ldc, const T* bias, bool relu) {
  Index i = 0;
  if constexpr (NR == 1) {
    // One column (inference): wide row blocks for enough accumulators.
    for (; i + 32 <= M; i += 32) {
      block_nn<T, 32, 1>(K, a + i, lda, b, brs, bcs, c + i, ldc, bias ? bias + i : nullptr, relu);
    }
    for (; i + 16 <= M; i += 16) {
      block_nn<T, 16, 1>(K, a + i, lda, b, brs, bcs, c + i, ldc, bias ? bias + i : nullptr, relu);
    }
  }
  for (; i + 8 <= M; i += 8) {
    block_nn<T, 8, NR>(K, a + i, lda, b, brs, bcs, c + i, ldc, bias ? bias + i : nullptr, relu);
  }
  for (; i + 4 <= M; i += 4) {
    block_nn<T, 4, NR>(K, a + i, lda, b, brs, bcs, c + i, ldc, bias ? bias + i : nullptr, relu);
  }
}

// The last 1..3 rows of C (the 3 outputs of the DQN network): copied once
// into a panel padded with zero rows to a full 4-row packet, so that they
// take vector instructions too. The real rows get exactly the operations of
// the unpadded code, in the same order.
template <class T>
inline void tail_rows(Index rows, Index N, Index K, const T* a, Index lda, const T* b, Index brs,
                      Index bcs, T* c, Index ldc, const T* bias, bool relu) {
  constexpr Index kMaxDepth = 256;
  if (K > kMaxDepth) {
    for (Index r = 0; r < rows; ++r) {
      for (Index j = 0; j < N; ++j) {
        block_nn<T, 1, 1>(K, a + r, lda, b + j * bcs, brs, bcs, c + r + j * ldc, ldc,
                          bias != nullptr ? bias + r : nullptr, relu);
      }
    }
    return;
  }
  alignas(32) T panel[4 * kMaxDepth];
  alignas(32) T panel_bias[4] = {};
  for (Index k = 0; k < K; ++k) {
    for (Index r = 0; r < 4; ++r) {
      panel[4 * k + r] = r < rows ? a[r + k * lda] : T(0);
    }
  }
  for (Index r = 0; r < rows && bias != nullptr; ++r) {
    panel_bias[r] = bias[r];
  }
  const T* pb = bias != nullptr ? panel_bias : nullptr;
  alignas(32) T out[16];
  Index j = 0;
  for (; j + 4 <= N; j += 4) {
    block_nn<T, 4, 4>(K, panel, 4, b + j * bcs, brs, bcs, out, 4, pb, relu);
    for (Index jj = 0; jj < 4; ++jj) {
      for (Index r = 0; r < rows; ++r) {
        c[r + (j + jj) * ldc] = out[r + 4 * jj];
      }
    }
  }
  for (; j < N; ++j) {
    block_nn<T, 4, 1>(K, panel, 4, b + j * bcs, brs, bcs, out, 4, pb, relu);
    for (Index r = 0; r < rows; ++r) {
      c[r + j * ldc] = out[r];
    }
  }
}

}  // namespace detail

// C (M x N) = [bias] + A (M x K) B, with B(k, j) = b[k * brs + j * bcs]
// (portable code: Eigen's packets, SSE2 on x86-64)
// (brs = 1, bcs = ldb: B column-major; brs = ldb, bcs = 1: B transposed);
// bias (M entries) may be null; ReLU applied when relu is set.
template <class T>
void gemm_nn_portable(Index M, Index N, Index K, const T* a, Index lda, const T* b, Index brs,
                      Index bcs, T* c, Index ldc, const T* bias = nullptr, bool relu = false) {
  // Rows in multiples of 4 here, the last 1..3 in detail::tail_rows.
  const Index tail = M % 4;
  const Index body = M - tail;
  Index j = 0;
  // SSE has no broadcast load, so one column at a time with a tall block of
  // A (one broadcast per 32 multiply-adds) is the fastest shape when M is
  // large; a short A takes four columns at once instead, for enough
  // independent sums.
  if (body > 0) {
    if (body < 16) {
      for (; j + 4 <= N; j += 4) {
        detail::columns_nn<T, 4>(body, K, a, lda, b + j * bcs, brs, bcs, c + j * ldc, ldc, bias,
                                 relu);
      }
    }
    for (; j < N; ++j) {
      detail::columns_nn<T, 1>(body, K, a, lda, b + j * bcs, brs, bcs, c + j * ldc, ldc, bias,
                               relu);
    }
  }
  if (tail > 0 && N >= 4) {
    detail::tail_rows<T>(tail, N, K, a + body, lda, b, brs, bcs, c + body, ldc,
                         bias != nullptr ? bias + body : nullptr, relu);
  } else if (tail > 0) {
    // A few columns (inference): not worth packing.
    const T* tail_bias = bias != nullptr ? bias + body : nullptr;
    for (Index jj = 0; jj < N; ++jj) {
      const T* bj = b + jj * bcs;
      T* cj = c + body + jj * ldc;
      switch (tail) {
        case 3:
          detail::block_nn<T, 3, 1>(K, a + body, lda, bj, brs, bcs, cj, ldc, tail_bias, relu);
          break;
        case 2:
          detail::block_nn<T, 2, 1>(K, a + body, lda, bj, brs, bcs, cj, ldc, tail_bias, relu);
          break;
        default:
          detail::block_nn<T, 1, 1>(K, a + body, lda, bj, brs, bcs, cj, ldc, tail_bias, relu);
          break;
      }
    }
  }
}

#if MRTA_NN_AVX_DISPATCH
namespace detail {

// 32 rows x NR columns of C with AVX: the same operations as block_nn (a
// product rounded, then a sum rounded, k in order; no fused multiply-add),
// eight lanes at a time, so the same bits as the SSE2 code.
template <int NR>
__attribute__((target("avx"))) inline void block32_avx(Index K, const float* a, Index lda,
                                                       const float* b, Index brs, Index bcs,
                                                       float* c, Index ldc, const float* bias,
                                                       bool relu) {
  static_assert(NR == 1 || NR == 2);
  // Named accumulators (not an array), so that they stay in registers.
  __m256 x0, x1, x2, x3, y0, y1, y2, y3;
  if (bias != nullptr) {
    x0 = _mm256_loadu_ps(bias);
    x1 = _mm256_loadu_ps(bias + 8);
    x2 = _mm256_loadu_ps(bias + 16);
    x3 = _mm256_loadu_ps(bias + 24);
  } else {
    x0 = x1 = x2 = x3 = _mm256_setzero_ps();
  }
  y0 = x0;
  y1 = x1;
  y2 = x2;
  y3 = x3;
  for (Index k = 0; k < K; ++k) {
    const float* ak = a + k * lda;
    const __m256 a0 = _mm256_loadu_ps(ak);
    const __m256 a1 = _mm256_loadu_ps(ak + 8);
    const __m256 a2 = _mm256_loadu_ps(ak + 16);
    const __m256 a3 = _mm256_loadu_ps(ak + 24);
    const __m256 p = _mm256_broadcast_ss(b + k * brs);
    x0 = _mm256_add_ps(x0, _mm256_mul_ps(a0, p));
    x1 = _mm256_add_ps(x1, _mm256_mul_ps(a1, p));
    x2 = _mm256_add_ps(x2, _mm256_mul_ps(a2, p));
    x3 = _mm256_add_ps(x3, _mm256_mul_ps(a3, p));
    if constexpr (NR == 2) {
      const __m256 q = _mm256_broadcast_ss(b + k * brs + bcs);
      y0 = _mm256_add_ps(y0, _mm256_mul_ps(a0, q));
      y1 = _mm256_add_ps(y1, _mm256_mul_ps(a1, q));
      y2 = _mm256_add_ps(y2, _mm256_mul_ps(a2, q));
      y3 = _mm256_add_ps(y3, _mm256_mul_ps(a3, q));
    }
  }
  // max(0, x) in this operand order returns x for x = -0 and NaN, as
  // Eigen's pmax does in the portable code.
  const __m256 zero = _mm256_setzero_ps();
  if (relu) {
    x0 = _mm256_max_ps(zero, x0);
    x1 = _mm256_max_ps(zero, x1);
    x2 = _mm256_max_ps(zero, x2);
    x3 = _mm256_max_ps(zero, x3);
    y0 = _mm256_max_ps(zero, y0);
    y1 = _mm256_max_ps(zero, y1);
    y2 = _mm256_max_ps(zero, y2);
    y3 = _mm256_max_ps(zero, y3);
  }
  _mm256_storeu_ps(c, x0);
  _mm256_storeu_ps(c + 8, x1);
  _mm256_storeu_ps(c + 16, x2);
  _mm256_storeu_ps(c + 24, x3);
  if constexpr (NR == 2) {
    _mm256_storeu_ps(c + ldc, y0);
    _mm256_storeu_ps(c + ldc + 8, y1);
    _mm256_storeu_ps(c + ldc + 16, y2);
    _mm256_storeu_ps(c + ldc + 24, y3);
  }
}

// 32 rows x NR columns of C with AVX-512: block32_avx's operations (and so
// block_nn's), sixteen lanes at a time. Only AVX-512F instructions; the
// library is compiled with -ffp-contract=off, so the separate multiply and
// add are never fused into the FMA that AVX-512F also offers.
template <int NR>
__attribute__((target("avx512f"))) inline void block32_avx512(Index K, const float* a, Index lda,
                                                              const float* b, Index brs, Index bcs,
                                                              float* c, Index ldc,
                                                              const float* bias, bool relu) {
  static_assert(NR == 1 || NR == 2 || NR == 4);
  __m512 x0, x1, y0, y1, z0, z1, w0, w1;
  if (bias != nullptr) {
    x0 = _mm512_loadu_ps(bias);
    x1 = _mm512_loadu_ps(bias + 16);
  } else {
    x0 = x1 = _mm512_setzero_ps();
  }
  y0 = z0 = w0 = x0;
  y1 = z1 = w1 = x1;
  for (Index k = 0; k < K; ++k) {
    const float* ak = a + k * lda;
    const float* bk = b + k * brs;
    const __m512 a0 = _mm512_loadu_ps(ak);
    const __m512 a1 = _mm512_loadu_ps(ak + 16);
    const __m512 p = _mm512_set1_ps(bk[0]);
    x0 = _mm512_add_ps(x0, _mm512_mul_ps(a0, p));
    x1 = _mm512_add_ps(x1, _mm512_mul_ps(a1, p));
    if constexpr (NR >= 2) {
      const __m512 q = _mm512_set1_ps(bk[bcs]);
      y0 = _mm512_add_ps(y0, _mm512_mul_ps(a0, q));
      y1 = _mm512_add_ps(y1, _mm512_mul_ps(a1, q));
    }
    if constexpr (NR == 4) {
      const __m512 r = _mm512_set1_ps(bk[2 * bcs]);
      const __m512 t = _mm512_set1_ps(bk[3 * bcs]);
      z0 = _mm512_add_ps(z0, _mm512_mul_ps(a0, r));
      z1 = _mm512_add_ps(z1, _mm512_mul_ps(a1, r));
      w0 = _mm512_add_ps(w0, _mm512_mul_ps(a0, t));
      w1 = _mm512_add_ps(w1, _mm512_mul_ps(a1, t));
    }
  }
  // max(0, x) in this operand order, as in block32_avx (the masked form
  // with every lane set: the plain _mm512_max_ps trips GCC 12's
  // maybe-uninitialized warning inside its header).
  const __m512 zero = _mm512_setzero_ps();
  const __mmask16 all = 0xFFFF;
  if (relu) {
    x0 = _mm512_mask_max_ps(zero, all, zero, x0);
    x1 = _mm512_mask_max_ps(zero, all, zero, x1);
    y0 = _mm512_mask_max_ps(zero, all, zero, y0);
    y1 = _mm512_mask_max_ps(zero, all, zero, y1);
    z0 = _mm512_mask_max_ps(zero, all, zero, z0);
    z1 = _mm512_mask_max_ps(zero, all, zero, z1);
    w0 = _mm512_mask_max_ps(zero, all, zero, w0);
    w1 = _mm512_mask_max_ps(zero, all, zero, w1);
  }
  _mm512_storeu_ps(c, x0);
  _mm512_storeu_ps(c + 16, x1);
  if constexpr (NR >= 2) {
    _mm512_storeu_ps(c + ldc, y0);
    _mm512_storeu_ps(c + ldc + 16, y1);
  }
  if constexpr (NR == 4) {
    _mm512_storeu_ps(c + 2 * ldc, z0);
    _mm512_storeu_ps(c + 2 * ldc + 16, z1);
    _mm512_storeu_ps(c + 3 * ldc, w0);
    _mm512_storeu_ps(c + 3 * ldc + 16, w1);
  }
}

// The last 1..3 rows of C from a 4-row panel (see tail_rows), NR columns at
// a time in 128-bit registers: block_nn<float, 4, NR>'s operations, with
// AVX's broadcast loads instead of SSE2's shuffles.
template <int NR>
__attribute__((target("avx"))) inline void panel4_avx(Index rows, Index K, const float* panel,
                                                      const float* b, Index brs, Index bcs,
                                                      float* c, Index ldc, const float* bias,
                                                      bool relu) {
  __m128 acc[NR];
  const __m128 init = bias != nullptr ? _mm_load_ps(bias) : _mm_setzero_ps();
  for (int j = 0; j < NR; ++j) {
    acc[j] = init;
  }
  for (Index k = 0; k < K; ++k) {
    const __m128 ak = _mm_load_ps(panel + 4 * k);
    const float* bk = b + k * brs;
    for (int j = 0; j < NR; ++j) {
      acc[j] = _mm_add_ps(acc[j], _mm_mul_ps(ak, _mm_broadcast_ss(bk + j * bcs)));
    }
  }
  alignas(16) float out[4];
  for (int j = 0; j < NR; ++j) {
    const __m128 v = relu ? _mm_max_ps(_mm_setzero_ps(), acc[j]) : acc[j];
    _mm_store_ps(out, v);
    for (Index r = 0; r < rows; ++r) {
      c[r + j * ldc] = out[r];
    }
  }
}

// detail::tail_rows with AVX: the same panel, 8 columns at a time.
__attribute__((target("avx"))) inline void tail_rows_avx(Index rows, Index N, Index K,
                                                         const float* a, Index lda, const float* b,
                                                         Index brs, Index bcs, float* c, Index ldc,
                                                         const float* bias, bool relu) {
  constexpr Index kMaxDepth = 256;
  alignas(32) float panel[4 * kMaxDepth];
  alignas(16) float panel_bias[4] = {};
  for (Index k = 0; k < K; ++k) {
    for (Index r = 0; r < 4; ++r) {
      panel[4 * k + r] = r < rows ? a[r + k * lda] : 0.0F;
    }
  }
  for (Index r = 0; r < rows && bias != nullptr; ++r) {
    panel_bias[r] = bias[r];
  }
  const float* pb = bias != nullptr ? panel_bias : nullptr;
  Index j = 0;
  for (; j + 8 <= N; j += 8) {
    panel4_avx<8>(rows, K, panel, b + j * bcs, brs, bcs, c + j * ldc, ldc, pb, relu);
  }
  for (; j + 4 <= N; j += 4) {
    panel4_avx<4>(rows, K, panel, b + j * bcs, brs, bcs, c + j * ldc, ldc, pb, relu);
  }
  for (; j < N; ++j) {
    panel4_avx<1>(rows, K, panel, b + j * bcs, brs, bcs, c + j * ldc, ldc, pb, relu);
  }
}

inline bool cpu_has_avx() {
  static const bool has = __builtin_cpu_supports("avx") != 0;
  return has;
}

inline bool cpu_has_avx512() {
  static const bool has = __builtin_cpu_supports("avx512f") != 0;
  return has;
}

}  // namespace detail
#endif

// The instruction sets the kernels may use, in increasing order. Every level
// gives the same bits; only the speed differs.
enum class Simd { Portable = 0, Avx = 1, Avx512 = 2 };

namespace detail {
// The highest level the kernels may take (tests lower it to compare the
// paths on one machine).
inline Simd& simd_cap() {
  static Simd cap = Simd::Avx512;
  return cap;
}
}  // namespace detail

// The best level of this processor, within the cap.
inline Simd simd_level() {
#if MRTA_NN_AVX_DISPATCH
  const Simd cap = detail::simd_cap();
  if (cap >= Simd::Avx512 && detail::cpu_has_avx512()) {
    return Simd::Avx512;
  }
  if (cap >= Simd::Avx && detail::cpu_has_avx()) {
    return Simd::Avx;
  }
#endif
  return Simd::Portable;
}

// Caps the level the kernels take (for tests; the default is the highest).
inline void set_simd_cap(Simd cap) {
  detail::simd_cap() = cap;
}

// Whether gemm_nn uses vector code beyond SSE2 on this machine (same results
// either way).
inline bool simd_dispatch() {
  return simd_level() != Simd::Portable;
}

// C (M x N) = [bias] + A (M x K) B as gemm_nn_portable, bit for bit; for
// float on an x86-64 processor with AVX, blocks of 32 rows take 256-bit
// registers (chosen at run time: the build stays plain x86-64).
template <class T>
void gemm_nn(Index M, Index N, Index K, const T* a, Index lda, const T* b, Index brs, Index bcs,
             T* c, Index ldc, const T* bias = nullptr, bool relu = false) {
  Index i = 0;
#if MRTA_NN_AVX_DISPATCH
  if constexpr (std::is_same_v<T, float>) {
    const Simd level = simd_level();
    if (M >= 32 && level == Simd::Avx512) {
      for (; i + 32 <= M; i += 32) {
        const float* bias_i = bias != nullptr ? bias + i : nullptr;
        Index j = 0;
        for (; j + 4 <= N; j += 4) {
          detail::block32_avx512<4>(K, a + i, lda, b + j * bcs, brs, bcs, c + i + j * ldc, ldc,
                                    bias_i, relu);
        }
        for (; j + 2 <= N; j += 2) {
          detail::block32_avx512<2>(K, a + i, lda, b + j * bcs, brs, bcs, c + i + j * ldc, ldc,
                                    bias_i, relu);
        }
        for (; j < N; ++j) {
          detail::block32_avx512<1>(K, a + i, lda, b + j * bcs, brs, bcs, c + i + j * ldc, ldc,
                                    bias_i, relu);
        }
      }
    } else if (M >= 32 && level == Simd::Avx) {
      for (; i + 32 <= M; i += 32) {
        const float* bias_i = bias != nullptr ? bias + i : nullptr;
        Index j = 0;
        for (; j + 2 <= N; j += 2) {
          detail::block32_avx<2>(K, a + i, lda, b + j * bcs, brs, bcs, c + i + j * ldc, ldc, bias_i,
                                 relu);
        }
        for (; j < N; ++j) {
          detail::block32_avx<1>(K, a + i, lda, b + j * bcs, brs, bcs, c + i + j * ldc, ldc, bias_i,
                                 relu);
        }
      }
    }
  }
#endif
#if MRTA_NN_AVX_DISPATCH
  if constexpr (std::is_same_v<T, float>) {
    // The 3 outputs of the DQN network, in a batch.
    if (M - i > 0 && M - i < 4 && N >= 4 && K <= 256 && simd_level() != Simd::Portable) {
      detail::tail_rows_avx(M - i, N, K, a + i, lda, b, brs, bcs, c + i, ldc,
                            bias != nullptr ? bias + i : nullptr, relu);
      return;
    }
  }
#endif
  if (i < M) {
    gemm_nn_portable<T>(M - i, N, K, a + i, lda, b, brs, bcs, c + i, ldc,
                        bias != nullptr ? bias + i : nullptr, relu);
  }
}

#if MRTA_NN_AVX_DISPATCH
namespace detail {

// dst (8 x 8, leading dimension ldd) = src (8 x 8, leading dimension lds)
// transposed, in registers.
__attribute__((target("avx"))) inline void transpose8_avx(const float* src, Index lds, float* dst,
                                                          Index ldd) {
  __m256 r0 = _mm256_loadu_ps(src), r1 = _mm256_loadu_ps(src + lds);
  __m256 r2 = _mm256_loadu_ps(src + 2 * lds), r3 = _mm256_loadu_ps(src + 3 * lds);
  __m256 r4 = _mm256_loadu_ps(src + 4 * lds), r5 = _mm256_loadu_ps(src + 5 * lds);
  __m256 r6 = _mm256_loadu_ps(src + 6 * lds), r7 = _mm256_loadu_ps(src + 7 * lds);
  const __m256 t0 = _mm256_unpacklo_ps(r0, r1), t1 = _mm256_unpackhi_ps(r0, r1);
  const __m256 t2 = _mm256_unpacklo_ps(r2, r3), t3 = _mm256_unpackhi_ps(r2, r3);
  const __m256 t4 = _mm256_unpacklo_ps(r4, r5), t5 = _mm256_unpackhi_ps(r4, r5);
  const __m256 t6 = _mm256_unpacklo_ps(r6, r7), t7 = _mm256_unpackhi_ps(r6, r7);
  r0 = _mm256_shuffle_ps(t0, t2, 0x44);
  r1 = _mm256_shuffle_ps(t0, t2, 0xEE);
  r2 = _mm256_shuffle_ps(t1, t3, 0x44);
  r3 = _mm256_shuffle_ps(t1, t3, 0xEE);
  r4 = _mm256_shuffle_ps(t4, t6, 0x44);
  r5 = _mm256_shuffle_ps(t4, t6, 0xEE);
  r6 = _mm256_shuffle_ps(t5, t7, 0x44);
  r7 = _mm256_shuffle_ps(t5, t7, 0xEE);
  _mm256_storeu_ps(dst, _mm256_permute2f128_ps(r0, r4, 0x20));
  _mm256_storeu_ps(dst + ldd, _mm256_permute2f128_ps(r1, r5, 0x20));
  _mm256_storeu_ps(dst + 2 * ldd, _mm256_permute2f128_ps(r2, r6, 0x20));
  _mm256_storeu_ps(dst + 3 * ldd, _mm256_permute2f128_ps(r3, r7, 0x20));
  _mm256_storeu_ps(dst + 4 * ldd, _mm256_permute2f128_ps(r0, r4, 0x31));
  _mm256_storeu_ps(dst + 5 * ldd, _mm256_permute2f128_ps(r1, r5, 0x31));
  _mm256_storeu_ps(dst + 6 * ldd, _mm256_permute2f128_ps(r2, r6, 0x31));
  _mm256_storeu_ps(dst + 7 * ldd, _mm256_permute2f128_ps(r3, r7, 0x31));
}

}  // namespace detail
#endif

// dst (cols x rows) = src (rows x cols) transposed, both column-major with
// leading dimensions lds and ldd. Only moves numbers: the same bits on
// every path. 8 x 8 blocks in registers where AVX is available.
template <class T>
void transpose(Index rows, Index cols, const T* src, Index lds, T* dst, Index ldd) {
  Index j0 = 0;
#if MRTA_NN_AVX_DISPATCH
  if constexpr (std::is_same_v<T, float>) {
    if (rows >= 8 && cols >= 8 && simd_level() != Simd::Portable) {
      const Index rows8 = rows - rows % 8;
      const Index cols8 = cols - cols % 8;
      for (Index j = 0; j < cols8; j += 8) {
        for (Index i = 0; i < rows8; i += 8) {
          detail::transpose8_avx(src + i + j * lds, lds, dst + j + i * ldd, ldd);
        }
        for (Index jj = j; jj < j + 8; ++jj) {
          for (Index i = rows8; i < rows; ++i) {
            dst[jj + i * ldd] = src[i + jj * lds];
          }
        }
      }
      j0 = cols8;
    }
  }
#endif
  for (Index j = j0; j < cols; ++j) {
    for (Index i = 0; i < rows; ++i) {
      dst[j + i * ldd] = src[i + j * lds];
    }
  }
}

}  // namespace mrta::nn::kernel

#endif  // MRTA_NN_KERNELS_HPP
