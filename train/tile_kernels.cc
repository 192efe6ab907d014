#include "train/tile_kernels.h"

#include <algorithm>
#include <vector>

namespace gf {

namespace {

// The operands of one SmallGemm call (see train/tile_kernels.h).
struct GemmOperands {
  const float* a;
  int64_t a_row, a_col;
  const float* b;
  int64_t ldb;
  float* c;
  int64_t ldc;
  bool accumulate;
};

// Rows [i0, i0 + R) × columns [j0, j0 + L·W) of C, all of k, with L-float vectors. R·W
// accumulators, W loaded rows of B and a broadcast must fit the register file of the target the
// caller is compiled for (32 registers with AVX-512, 16 with AVX2): spilled accumulators make the
// kernel 20–40× slower.
template <int L, int R, int W>
__attribute__((always_inline)) inline void Block(int64_t i0,
                                                 int64_t j0,
                                                 int64_t k,
                                                 const GemmOperands& o) {
  // Declared here: a vector type passed as a template argument would lose its alignment of 4.
  typedef float V __attribute__((vector_size(4 * L), aligned(4), may_alias));
  V acc[R][W];
  for (int r = 0; r < R; ++r)
    for (int w = 0; w < W; ++w)
      acc[r][w] = o.accumulate ? *reinterpret_cast<const V*>(o.c + (i0 + r) * o.ldc + j0 + L * w)
                               : V{};
  const float* ai = o.a + i0 * o.a_row;
  for (int64_t kk = 0; kk < k; ++kk) {
    V bv[W];
    for (int w = 0; w < W; ++w) bv[w] = *reinterpret_cast<const V*>(o.b + kk * o.ldb + j0 + L * w);
    const float* ak = ai + kk * o.a_col;
    for (int r = 0; r < R; ++r) {
      const float x = ak[r * o.a_row];
      for (int w = 0; w < W; ++w) acc[r][w] = acc[r][w] + x * bv[w];
    }
  }
  for (int r = 0; r < R; ++r)
    for (int w = 0; w < W; ++w)
      *reinterpret_cast<V*>(o.c + (i0 + r) * o.ldc + j0 + L * w) = acc[r][w];
}

// All rows of the L·W columns from j0, in blocks of R rows.
template <int L, int R, int W>
__attribute__((always_inline)) inline void Columns(int64_t m,
                                                   int64_t j0,
                                                   int64_t k,
                                                   const GemmOperands& o) {
  int64_t i = 0;
  for (; i + R <= m; i += R) Block<L, R, W>(i, j0, k, o);
  for (; i < m; ++i) Block<L, 1, W>(i, j0, k, o);
}

// The first n columns (a multiple of 16), one version per instruction set: the blocking depends
// on the vector width and the register count, so these are written out rather than cloned.
__attribute__((target("avx512f"))) void GemmVectorAvx512(int64_t m,
                                                         int64_t n,
                                                         int64_t k,
                                                         const GemmOperands& o) {
  int64_t j = 0;
  for (; j + 32 <= n; j += 32) Columns<16, 6, 2>(m, j, k, o);
  for (; j + 16 <= n; j += 16) Columns<16, 8, 1>(m, j, k, o);
}

__attribute__((target("avx2"))) void GemmVectorAvx2(int64_t m,
                                                    int64_t n,
                                                    int64_t k,
                                                    const GemmOperands& o) {
  for (int64_t j = 0; j + 16 <= n; j += 16) Columns<8, 6, 2>(m, j, k, o);
}

void GemmVectorBaseline(int64_t m, int64_t n, int64_t k, const GemmOperands& o) {
  for (int64_t j = 0; j + 16 <= n; j += 16) Columns<8, 3, 2>(m, j, k, o);
}

void GemmVector(int64_t m, int64_t n, int64_t k, const GemmOperands& o) {
  // Every version computes each element with the same operations in the same order, so the
  // choice changes the speed only, never the bits.
  static const bool avx512 = __builtin_cpu_supports("avx512f");
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx512)
    GemmVectorAvx512(m, n, k, o);
  else if (avx2)
    GemmVectorAvx2(m, n, k, o);
  else
    GemmVectorBaseline(m, n, k, o);
}

}  // namespace

#define GF_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))

GF_CLONES void AffineRelu(const float* __restrict z,
                          int64_t rows,
                          int64_t c,
                          const float* __restrict s,
                          const float* __restrict o,
                          float* __restrict a) {
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t j = 0; j < c; ++j) {
      const float v = z[r * c + j] * s[j] + o[j];
      a[r * c + j] = v > 0.0f ? v : 0.0f;
    }
}

GF_CLONES void AddScaled(float alpha, const float* __restrict x, int64_t n, float* __restrict y) {
  for (int64_t e = 0; e < n; ++e) y[e] += alpha * x[e];
}

GF_CLONES void ReluInPlace(float* __restrict x, int64_t n) {
  for (int64_t e = 0; e < n; ++e) x[e] = x[e] > 0.0f ? x[e] : 0.0f;
}

GF_CLONES void ScatterGroup(const float* __restrict g,
                            int64_t group,
                            int64_t c,
                            const int64_t* __restrict ball,
                            float* p,
                            float* __restrict q) {
  for (int64_t j = 0; j < c; ++j) q[j] = 0.0f;
  for (int64_t k = 0; k < group; ++k) {
    float* __restrict pr = p + ball[k] * c;
    for (int64_t j = 0; j < c; ++j) {
      pr[j] += g[k * c + j];
      q[j] -= g[k * c + j];
    }
  }
}

GF_CLONES void MaskPositive(const float* __restrict a, const float* d, int64_t n, float* out) {
  for (int64_t e = 0; e < n; ++e) out[e] = a[e] > 0.0f ? d[e] : 0.0f;
}

GF_CLONES void GatherRows(const float* __restrict p,
                          const float* __restrict q,
                          const int64_t* __restrict ball,
                          const float* __restrict b,
                          int64_t c,
                          int64_t g0,
                          int64_t g1,
                          int64_t group,
                          float* __restrict z) {
  for (int64_t g = g0; g < g1; ++g) {
    const float* qg = q + g * c;
    for (int64_t k = 0; k < group; ++k) {
      const int64_t r = g * group + k;
      const float* pr = p + ball[r] * c;
      float* out = z + (r - g0 * group) * c;
      for (int64_t j = 0; j < c; ++j) out[j] = (pr[j] - qg[j]) + b[j];
    }
  }
}

GF_CLONES void AddMoments(const float* __restrict x,
                          int64_t rows,
                          int64_t c,
                          const float* __restrict shift,
                          double* acc) {
  std::vector<float> sv(2 * c, 0.0f);
  float* __restrict s = sv.data();
  float* __restrict q = sv.data() + c;
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t j = 0; j < c; ++j) {
      const float d = x[r * c + j] - shift[j];
      s[j] += d;
      q[j] += d * d;
    }
  for (int64_t j = 0; j < 2 * c; ++j) acc[j] += sv[j];
}

GF_CLONES void AddGradMoments(
    const float* __restrict g, const float* __restrict z, int64_t rows, int64_t c, double* acc) {
  std::vector<float> sv(2 * c, 0.0f);
  float* __restrict s = sv.data();
  float* __restrict q = sv.data() + c;
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t j = 0; j < c; ++j) {
      s[j] += g[r * c + j];
      q[j] += g[r * c + j] * z[r * c + j];
    }
  for (int64_t j = 0; j < 2 * c; ++j) acc[j] += sv[j];
}

GF_CLONES void AddColumnSums(const float* __restrict x, int64_t rows, int64_t c, double* acc) {
  std::vector<float> sv(c, 0.0f);
  float* __restrict s = sv.data();
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t j = 0; j < c; ++j) s[j] += x[r * c + j];
  for (int64_t j = 0; j < c; ++j) acc[j] += sv[j];
}

namespace {

// Running max (Greater) or min of L channels over the rows, with the first row reaching it,
// held in registers.
template <int L, bool Greater>
__attribute__((always_inline)) inline void ExtremeLanes(
    const float* x, int64_t group, int64_t c, float* best, int32_t* which) {
  typedef float V __attribute__((vector_size(4 * L), aligned(4), may_alias));
  typedef int32_t Vi __attribute__((vector_size(4 * L), aligned(4), may_alias));
  V b = *reinterpret_cast<const V*>(x);
  Vi w = Vi{};
  for (int64_t k = 1; k < group; ++k) {
    const V v = *reinterpret_cast<const V*>(x + k * c);
    const Vi take = Greater ? (v > b) : (v < b);
    b = take ? v : b;
    w = take ? Vi{} + static_cast<int32_t>(k) : w;
  }
  *reinterpret_cast<V*>(best) = b;
  *reinterpret_cast<Vi*>(which) = w;
}

template <int L, bool Greater>
__attribute__((always_inline)) inline void Extreme(const float* __restrict x,
                                                   int64_t group,
                                                   int64_t c,
                                                   float* __restrict best,
                                                   int32_t* __restrict which) {
  int64_t j0 = 0;
  for (; j0 + L <= c; j0 += L)
    ExtremeLanes<L, Greater>(x + j0, group, c, best + j0, which + j0);
  for (int64_t j = j0; j < c; ++j) {
    best[j] = x[j];
    which[j] = 0;
  }
  for (int64_t k = 1; k < group && j0 < c; ++k) {
    const float* row = x + k * c;
    const int32_t kk = static_cast<int32_t>(k);
    for (int64_t j = j0; j < c; ++j) {  // branch-free
      const bool take = Greater ? row[j] > best[j] : row[j] < best[j];
      best[j] = take ? row[j] : best[j];
      which[j] = take ? kk : which[j];
    }
  }
}

// As GemmVector: the lane count follows the instruction set (a 16-lane compare on AVX2 is
// scalarised); a max or min is exact, so every version gives the same result.
template <bool Greater>
__attribute__((target("avx512f"))) void ExtremeAvx512(
    const float* x, int64_t group, int64_t c, float* best, int32_t* which) {
  Extreme<16, Greater>(x, group, c, best, which);
}

template <bool Greater>
__attribute__((target("avx2"))) void ExtremeAvx2(
    const float* x, int64_t group, int64_t c, float* best, int32_t* which) {
  Extreme<8, Greater>(x, group, c, best, which);
}

template <bool Greater>
void ExtremeDispatch(const float* x, int64_t group, int64_t c, float* best, int32_t* which) {
  static const bool avx512 = __builtin_cpu_supports("avx512f");
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx512)
    ExtremeAvx512<Greater>(x, group, c, best, which);
  else if (avx2)
    ExtremeAvx2<Greater>(x, group, c, best, which);
  else
    Extreme<4, Greater>(x, group, c, best, which);
}

}  // namespace

void GroupArgMax(const float* x, int64_t group, int64_t c, float* best, int32_t* which) {
  ExtremeDispatch<true>(x, group, c, best, which);
}

void GroupArgMin(const float* x, int64_t group, int64_t c, float* best, int32_t* which) {
  ExtremeDispatch<false>(x, group, c, best, which);
}

void GroupExtremes(const float* x,
                   int64_t group,
                   int64_t c,
                   float* hi,
                   int32_t* arg_hi,
                   float* lo,
                   int32_t* arg_lo) {
  GroupArgMax(x, group, c, hi, arg_hi);
  GroupArgMin(x, group, c, lo, arg_lo);
}

GF_CLONES void NormBackwardRows(const float* __restrict g,
                                const float* __restrict z,
                                int64_t rows,
                                int64_t c,
                                const float* __restrict a,
                                const float* __restrict b0,
                                const float* __restrict b1,
                                float* __restrict dz,
                                double* acc) {
  std::vector<float> sv(c, 0.0f);
  float* __restrict s = sv.data();
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t j = 0; j < c; ++j) {
      const float d = a[j] * g[r * c + j] + b0[j] + b1[j] * z[r * c + j];
      dz[r * c + j] = d;
      s[j] += d;
    }
  for (int64_t j = 0; j < c; ++j) acc[j] += sv[j];
}

GF_CLONES void NormBackwardScatter(const float* __restrict g,
                                   const float* __restrict z,
                                   int64_t group,
                                   int64_t c,
                                   const float* __restrict a,
                                   const float* __restrict b0,
                                   const float* __restrict b1,
                                   const int64_t* __restrict ball,
                                   float* p,
                                   float* __restrict q,
                                   float* __restrict acc) {
  for (int64_t j = 0; j < c; ++j) q[j] = 0.0f;
  for (int64_t k = 0; k < group; ++k) {
    float* __restrict pr = p + ball[k] * c;
    for (int64_t j = 0; j < c; ++j) {
      const float d = a[j] * g[k * c + j] + b0[j] + b1[j] * z[k * c + j];
      pr[j] += d;
      q[j] -= d;
      acc[j] += d;
    }
  }
}

void SmallGemm(int64_t m,
               int64_t n,
               int64_t k,
               const float* a,
               int64_t a_row,
               int64_t a_col,
               const float* b,
               int64_t ldb,
               float* c,
               int64_t ldc,
               bool accumulate) {
  const int64_t vector_n = n / 16 * 16;
  if (vector_n > 0)
    GemmVector(m, vector_n, k, GemmOperands{a, a_row, a_col, b, ldb, c, ldc, accumulate});
  // Remaining columns (widths that are not a multiple of 16), in the same order of k.
  for (int64_t i = 0; i < m; ++i) {
    for (int64_t j = vector_n; j < n; ++j) {
      float s = accumulate ? c[i * ldc + j] : 0.0f;
      for (int64_t kk = 0; kk < k; ++kk) s = s + a[i * a_row + kk * a_col] * b[kk * ldb + j];
      c[i * ldc + j] = s;
    }
  }
}

}  // namespace gf
