#include "train/tile_kernels.h"

#include <algorithm>
#include <vector>

namespace gf {

namespace {

// GCC vector extensions: 16 floats (one AVX-512 register, two AVX2 ones, four SSE ones).
typedef float V16 __attribute__((vector_size(64), aligned(4), may_alias));

// Unaligned loads and stores (macros: a function returning a vector type would change the ABI
// outside the AVX-512 clone).
#define GF_LOAD16(p) (*reinterpret_cast<const V16*>(p))
#define GF_STORE16(p, v) (*reinterpret_cast<V16*>(p) = (v))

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

// Rows [i0, i0 + R) × columns [j0, j0 + 16·W) of C, all of k.
template <int R, int W>
__attribute__((always_inline)) inline void Block(int64_t i0,
                                                 int64_t j0,
                                                 int64_t k,
                                                 const GemmOperands& o) {
  V16 acc[R][W];
  for (int r = 0; r < R; ++r)
    for (int w = 0; w < W; ++w)
      acc[r][w] = o.accumulate ? GF_LOAD16(o.c + (i0 + r) * o.ldc + j0 + 16 * w) : V16{};
  const float* ai = o.a + i0 * o.a_row;
  for (int64_t kk = 0; kk < k; ++kk) {
    V16 bv[W];
    for (int w = 0; w < W; ++w) bv[w] = GF_LOAD16(o.b + kk * o.ldb + j0 + 16 * w);
    const float* ak = ai + kk * o.a_col;
    for (int r = 0; r < R; ++r) {
      const float x = ak[r * o.a_row];
      for (int w = 0; w < W; ++w) acc[r][w] = acc[r][w] + x * bv[w];
    }
  }
  for (int r = 0; r < R; ++r)
    for (int w = 0; w < W; ++w) GF_STORE16(o.c + (i0 + r) * o.ldc + j0 + 16 * w, acc[r][w]);
}

// All rows of the 16·W columns from j0, in blocks of R rows.
template <int W>
__attribute__((always_inline)) inline void Columns(int64_t m,
                                                   int64_t j0,
                                                   int64_t k,
                                                   const GemmOperands& o) {
  constexpr int R = W == 2 ? 6 : 8;
  int64_t i = 0;
  for (; i + R <= m; i += R) Block<R, W>(i, j0, k, o);
  for (; i < m; ++i) Block<1, W>(i, j0, k, o);
}

// The first n columns (a multiple of 16).
__attribute__((target_clones("avx512f", "avx2", "default"))) void GemmVector(
    int64_t m, int64_t n, int64_t k, const GemmOperands& o) {
  int64_t j = 0;
  for (; j + 32 <= n; j += 32) Columns<2>(m, j, k, o);
  for (; j + 16 <= n; j += 16) Columns<1>(m, j, k, o);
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

// Running max (Greater) or min of 16 channels over the rows, with the first row reaching it,
// held in registers.
template <bool Greater>
__attribute__((always_inline)) inline void Extreme16(
    const float* x, int64_t group, int64_t c, float* best, int32_t* which) {
  typedef int32_t V16i __attribute__((vector_size(64), aligned(4), may_alias));
  V16 b = GF_LOAD16(x);
  V16i w = V16i{};
  for (int64_t k = 1; k < group; ++k) {
    const V16 v = GF_LOAD16(x + k * c);
    const V16i take = Greater ? (v > b) : (v < b);
    b = take ? v : b;
    w = take ? V16i{} + static_cast<int32_t>(k) : w;
  }
  GF_STORE16(best, b);
  *reinterpret_cast<V16i*>(which) = w;
}

template <bool Greater>
__attribute__((always_inline)) inline void Extreme(const float* __restrict x,
                                                   int64_t group,
                                                   int64_t c,
                                                   float* __restrict best,
                                                   int32_t* __restrict which) {
  int64_t j0 = 0;
  for (; j0 + 16 <= c; j0 += 16) Extreme16<Greater>(x + j0, group, c, best + j0, which + j0);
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

GF_CLONES void GroupArgMax(const float* x, int64_t group, int64_t c, float* best, int32_t* which) {
  Extreme<true>(x, group, c, best, which);
}

GF_CLONES void GroupArgMin(const float* x, int64_t group, int64_t c, float* best, int32_t* which) {
  Extreme<false>(x, group, c, best, which);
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
