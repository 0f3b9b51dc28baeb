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

inline bool cpu_has_avx() {
  static const bool has = __builtin_cpu_supports("avx") != 0;
  return has;
}

}  // namespace detail
#endif

// Whether gemm_nn uses the AVX code on this machine (same results either way).
inline bool simd_dispatch() {
#if MRTA_NN_AVX_DISPATCH
  return detail::cpu_has_avx();
#else
  return false;
#endif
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
    if (M >= 32 && detail::cpu_has_avx()) {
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
  if (i < M) {
    gemm_nn_portable<T>(M - i, N, K, a + i, lda, b, brs, bcs, c + i, ldc,
                        bias != nullptr ? bias + i : nullptr, relu);
  }
}

}  // namespace mrta::nn::kernel

#endif  // MRTA_NN_KERNELS_HPP
