#include "train/point_sampling.h"

#include "core/parallel.h"

#include <algorithm>
#include <limits>

namespace gf {

std::vector<int32_t> FarthestPointSample(const float* points, int n, int count) {
  std::vector<int32_t> chosen(static_cast<size_t>(std::max(count, 0)), 0);
  if (n <= 0 || count <= 0) return chosen;
  // min_d2[i]: squared distance of point i to the chosen set so far.
  std::vector<float> min_d2(static_cast<size_t>(n), std::numeric_limits<float>::infinity());
  int last = 0;
  const int steps = std::min(count, n);
  for (int s = 1; s < steps; ++s) {
    const float lx = points[3 * last], ly = points[3 * last + 1], lz = points[3 * last + 2];
    int best = 0;
    float best_d2 = -1.0f;
    for (int i = 0; i < n; ++i) {
      const float dx = points[3 * i] - lx, dy = points[3 * i + 1] - ly, dz = points[3 * i + 2] - lz;
      const float d2 = dx * dx + dy * dy + dz * dz;
      float& m = min_d2[static_cast<size_t>(i)];
      if (d2 < m) m = d2;
      if (m > best_d2) {
        best_d2 = m;
        best = i;
      }
    }
    chosen[static_cast<size_t>(s)] = best;
    last = best;
  }
  return chosen;
}

std::vector<int32_t> BallQuery(
    const float* points, int n, const float* centroids, int m, float radius, int samples) {
  std::vector<int32_t> out(static_cast<size_t>(std::max(m, 0)) * std::max(samples, 0), 0);
  if (n <= 0 || samples <= 0) return out;
  const float r2 = radius * radius;
  for (int j = 0; j < m; ++j) {
    const float cx = centroids[3 * j], cy = centroids[3 * j + 1], cz = centroids[3 * j + 2];
    int32_t* row = out.data() + static_cast<size_t>(j) * samples;
    int found = 0;
    int nearest = 0;
    float nearest_d2 = std::numeric_limits<float>::infinity();
    for (int i = 0; i < n && found < samples; ++i) {
      const float dx = points[3 * i] - cx, dy = points[3 * i + 1] - cy, dz = points[3 * i + 2] - cz;
      const float d2 = dx * dx + dy * dy + dz * dz;
      if (d2 < r2) row[found++] = i;
      if (d2 < nearest_d2) {
        nearest_d2 = d2;
        nearest = i;
      }
    }
    if (found == 0) row[found++] = nearest;
    std::fill(row + found, row + samples, row[0]);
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
