// Tile kernels of the grouped set abstractions (train/grouped_mlp.h), torch-free: small float
// GEMMs and the elementwise passes around them, on raw row-major arrays [rows, c].
//
// The grouped levels multiply a few hundred rows at a time (a tile of groups that stays in L1/L2)
// by a 16–256-wide weight; OpenBLAS runs such shapes far below its large-GEMM rate and libtorch
// adds a per-call cost, so the fused kernels (train/grouped_mlp.h) call these on raw arrays.
//
// Every output element is one sum in a fixed order (multiply, then add: no fused multiply-add),
// vectorised across channels only, so results do not depend on the tiling, the vector width or
// the machine; the AVX-512 / AVX2 / baseline versions are chosen at run time (the GEMM and the
// max/min pools pick their vector width and register blocking per instruction set, the
// elementwise passes are target_clones).
#pragma once

#include <cstdint>

namespace gf {

// C[i, j] = (accumulate ? C[i, j] : 0) + Σ_k A(i, k) · B[k, j] for i < m, j < n, k in order, with
// A(i, k) = a[i·a_row + k·a_col] (so A or Aᵀ of a row-major array), B row-major with `ldb`, C with
// `ldc`.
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
               bool accumulate);

// a = max(0, z·s + o) per channel.
void AffineRelu(const float* z, int64_t rows, int64_t c, const float* s, const float* o, float* a);
// y += alpha·x (n elements).
void AddScaled(float alpha, const float* x, int64_t n, float* y);
// x = max(0, x).
void ReluInPlace(float* x, int64_t n);
// p_rows[ball[k]] += g[k] for the `group` rows of a group; q = −Σ g (overwritten).
void ScatterGroup(
    const float* g, int64_t group, int64_t c, const int64_t* ball, float* p, float* q);
// out = a > 0 ? d : 0 (n elements; out may be d).
void MaskPositive(const float* a, const float* d, int64_t n, float* out);
// z[(g − g0)·group + k] = (p[ball[g·group + k]] − q[g]) + b for the groups [g0, g1).
void GatherRows(const float* p,
                const float* q,
                const int64_t* ball,
                const float* b,
                int64_t c,
                int64_t g0,
                int64_t g1,
                int64_t group,
                float* z);
// Float sums over rows added into acc (double): acc[j] += Σ (x − shift), acc[c + j] += Σ
// (x − shift)².
void AddMoments(const float* x, int64_t rows, int64_t c, const float* shift, double* acc);
// acc[j] += Σ g, acc[c + j] += Σ g·z.
void AddGradMoments(const float* g, const float* z, int64_t rows, int64_t c, double* acc);
// Column sums added into acc (double).
void AddColumnSums(const float* x, int64_t rows, int64_t c, double* acc);
// Over the `group` rows of x: max and min per channel with the first row reaching each.
void GroupExtremes(const float* x,
                   int64_t group,
                   int64_t c,
                   float* hi,
                   int32_t* arg_hi,
                   float* lo,
                   int32_t* arg_lo);
// Max per channel with the first row reaching it.
void GroupArgMax(const float* x, int64_t group, int64_t c, float* best, int32_t* which);
// Batch-norm backward of rows: dz = a·g + b0 + b1·z; the column sums of dz added into acc.
void NormBackwardRows(const float* g,
                      const float* z,
                      int64_t rows,
                      int64_t c,
                      const float* a,
                      const float* b0,
                      const float* b1,
                      float* dz,
                      double* acc);
// Layer-0 scatter of a group: d = a·g + b0 + b1·z per row k; p_rows[ball[k]] += d; q −= Σ d (q is
// overwritten); column sums of d added into acc.
void NormBackwardScatter(const float* g,
                         const float* z,
                         int64_t group,
                         int64_t c,
                         const float* a,
                         const float* b0,
                         const float* b1,
                         const int64_t* ball,
                         float* p,
                         float* q,
                         float* acc);

}  // namespace gf
