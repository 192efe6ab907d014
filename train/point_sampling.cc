#include "train/point_sampling.h"

#include "core/parallel.h"

#include <algorithm>
#include <cstring>
#include <limits>

namespace gf {

namespace {

// Lanes the point arrays are padded to: the widest vector (AVX-512, 16 floats).
constexpr int kPad = 16;

// The cloud as three coordinate arrays, padded to a multiple of kPad with points at +infinity,
// which are never within a radius, never nearest and never farthest (their FPS distance is held
// at −1).
struct PaddedCloud {
  std::vector<float> x, y, z;
  int padded = 0;
};

PaddedCloud Pad(const float* points, int n) {
  PaddedCloud c;
  c.padded = (n + kPad - 1) / kPad * kPad;
  const float inf = std::numeric_limits<float>::infinity();
  c.x.assign(static_cast<size_t>(c.padded), inf);
  c.y.assign(static_cast<size_t>(c.padded), inf);
  c.z.assign(static_cast<size_t>(c.padded), inf);
  for (int i = 0; i < n; ++i) {
    c.x[size_t(i)] = points[3 * i];
    c.y[size_t(i)] = points[3 * i + 1];
    c.z[size_t(i)] = points[3 * i + 2];
  }
  return c;
}

// 0, 1, …, L − 1 in the lanes of an int vector.
template <int L>
__attribute__((always_inline)) inline void SetLaneIndices(void* lanes) {
  int32_t values[L];
  for (int l = 0; l < L; ++l) values[l] = l;
  std::memcpy(lanes, values, sizeof values);
}

// The index of the largest (Greater) or smallest value over L lanes of a float vector, the lowest
// index among equal values; `values` and `indices` point at the vectors.
template <int L, bool Greater>
__attribute__((always_inline)) inline int32_t BestLane(const void* values, const void* indices) {
  float v[L];
  int32_t k[L];
  std::memcpy(v, values, sizeof v);
  std::memcpy(k, indices, sizeof k);
  float value = v[0];
  int32_t index = k[0];
  for (int l = 1; l < L; ++l) {
    if ((Greater ? v[l] > value : v[l] < value) || (v[l] == value && k[l] < index)) {
      value = v[l];
      index = k[l];
    }
  }
  return index;
}

// Both loops compute each squared distance as (dx·dx + dy·dy) + dz·dz in float, lane by lane,
// and keep the lowest index among equal values (per lane by strict comparisons in index order,
// then across lanes), so every lane count gives the indices of the one-point-at-a-time loop.
template <int L>
__attribute__((always_inline)) inline void FpsLoop(const PaddedCloud& c,
                                                   int steps,
                                                   float* min_d2,
                                                   int32_t* chosen) {
  typedef float V __attribute__((vector_size(4 * L), aligned(4), may_alias));
  typedef int32_t I __attribute__((vector_size(4 * L), aligned(4), may_alias));
  I lane;
  SetLaneIndices<L>(&lane);
  int last = 0;
  for (int s = 1; s < steps; ++s) {
    const float lx = c.x[size_t(last)], ly = c.y[size_t(last)], lz = c.z[size_t(last)];
    V best = V{} - 1.0f;
    I best_i = I{};
    for (int i = 0; i < c.padded; i += L) {
      const V dx = *reinterpret_cast<const V*>(c.x.data() + i) - lx;
      const V dy = *reinterpret_cast<const V*>(c.y.data() + i) - ly;
      const V dz = *reinterpret_cast<const V*>(c.z.data() + i) - lz;
      const V d2 = dx * dx + dy * dy + dz * dz;
      V& m = *reinterpret_cast<V*>(min_d2 + i);
      m = d2 < m ? d2 : m;
      const I better = m > best;
      best = better ? m : best;
      best_i = better ? lane + i : best_i;
    }
    last = BestLane<L, true>(&best, &best_i);
    chosen[s] = last;
  }
}

template <int L>
__attribute__((always_inline)) inline void BallLoop(
    const PaddedCloud& c, float cx, float cy, float cz, float r2, int samples, int32_t* row) {
  typedef float V __attribute__((vector_size(4 * L), aligned(4), may_alias));
  typedef int32_t I __attribute__((vector_size(4 * L), aligned(4), may_alias));
  I lane;
  SetLaneIndices<L>(&lane);
  const float inf = std::numeric_limits<float>::infinity();
  V nearest = V{} + inf;
  I nearest_i = I{};
  int found = 0;
  for (int i = 0; i < c.padded && found < samples; i += L) {
    const V dx = *reinterpret_cast<const V*>(c.x.data() + i) - cx;
    const V dy = *reinterpret_cast<const V*>(c.y.data() + i) - cy;
    const V dz = *reinterpret_cast<const V*>(c.z.data() + i) - cz;
    const V d2 = dx * dx + dy * dy + dz * dz;
    int32_t in[L];
    const I inside = d2 < r2;
    std::memcpy(in, &inside, sizeof in);
    for (int l = 0; l < L && found < samples; ++l) {
      if (in[l]) row[found++] = i + l;
    }
    const I nearer = d2 < nearest;
    nearest = nearer ? d2 : nearest;
    nearest_i = nearer ? lane + i : nearest_i;
  }
  if (found == 0) {
    // Only reached after a full scan, so this is the nearest point of the whole cloud.
    row[found++] = BestLane<L, false>(&nearest, &nearest_i);
  }
  std::fill(row + found, row + samples, row[0]);
}

// One version per instruction set, as train/tile_kernels.cc's: the lane count follows the
// vector width.
__attribute__((target("avx512f"))) void FpsAvx512(const PaddedCloud& c,
                                                  int steps,
                                                  float* m,
                                                  int32_t* chosen) {
  FpsLoop<16>(c, steps, m, chosen);
}
__attribute__((target("avx2"))) void FpsAvx2(const PaddedCloud& c,
                                             int steps,
                                             float* m,
                                             int32_t* chosen) {
  FpsLoop<8>(c, steps, m, chosen);
}
__attribute__((target("avx512f"))) void BallAvx512(
    const PaddedCloud& c, float cx, float cy, float cz, float r2, int samples, int32_t* row) {
  BallLoop<16>(c, cx, cy, cz, r2, samples, row);
}
__attribute__((target("avx2"))) void BallAvx2(
    const PaddedCloud& c, float cx, float cy, float cz, float r2, int samples, int32_t* row) {
  BallLoop<8>(c, cx, cy, cz, r2, samples, row);
}

bool HasAvx512() {
  static const bool avx512 = __builtin_cpu_supports("avx512f");
  return avx512;
}
bool HasAvx2() {
  static const bool avx2 = __builtin_cpu_supports("avx2");
  return avx2;
}

}  // namespace

std::vector<int32_t> FarthestPointSample(const float* points, int n, int count) {
  std::vector<int32_t> chosen(static_cast<size_t>(std::max(count, 0)), 0);
  if (n <= 0 || count <= 0) return chosen;
  const PaddedCloud cloud = Pad(points, n);
  // min_d2[i]: squared distance of point i to the chosen set so far (−1 on the padding).
  std::vector<float> min_d2(static_cast<size_t>(cloud.padded), -1.0f);
  std::fill(min_d2.begin(), min_d2.begin() + n, std::numeric_limits<float>::infinity());
  const int steps = std::min(count, n);
  if (HasAvx512()) {
    FpsAvx512(cloud, steps, min_d2.data(), chosen.data());
  } else if (HasAvx2()) {
    FpsAvx2(cloud, steps, min_d2.data(), chosen.data());
  } else {
    FpsLoop<4>(cloud, steps, min_d2.data(), chosen.data());
  }
  return chosen;
}

std::vector<int32_t> BallQuery(
    const float* points, int n, const float* centroids, int m, float radius, int samples) {
  std::vector<int32_t> out(static_cast<size_t>(std::max(m, 0)) * std::max(samples, 0), 0);
  if (n <= 0 || samples <= 0) return out;
  const PaddedCloud cloud = Pad(points, n);
  const float r2 = radius * radius;
  for (int j = 0; j < m; ++j) {
    const float cx = centroids[3 * j], cy = centroids[3 * j + 1], cz = centroids[3 * j + 2];
    int32_t* row = out.data() + static_cast<size_t>(j) * samples;
    if (HasAvx512()) {
      BallAvx512(cloud, cx, cy, cz, r2, samples, row);
    } else if (HasAvx2()) {
      BallAvx2(cloud, cx, cy, cz, r2, samples, row);
    } else {
      BallLoop<4>(cloud, cx, cy, cz, r2, samples, row);
    }
  }
  return out;
}

std::vector<int32_t> FarthestPointSampleBatch(
    const float* points, int batch, int n, int count, int threads) {
  std::vector<int32_t> out(static_cast<size_t>(batch) * count);
  ParallelFor(static_cast<size_t>(batch), threads, [&](size_t b, int) {
    const std::vector<int32_t> one = FarthestPointSample(points + b * n * 3, n, count);
    std::copy(one.begin(), one.end(), out.begin() + b * count);
  });
  return out;
}

std::vector<int32_t> BallQueryBatch(const float* points,
                                    int batch,
                                    int n,
                                    const float* centroids,
                                    int m,
                                    float radius,
                                    int samples,
                                    int threads) {
  std::vector<int32_t> out(static_cast<size_t>(batch) * m * samples);
  ParallelFor(static_cast<size_t>(batch), threads, [&](size_t b, int) {
    const std::vector<int32_t> one =
        BallQuery(points + b * n * 3, n, centroids + b * m * 3, m, radius, samples);
    std::copy(one.begin(), one.end(), out.begin() + b * m * samples);
  });
  return out;
}

}  // namespace gf
