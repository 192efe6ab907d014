#include "train/point_sampling.h"

#include "core/rng.h"

#include <gtest/gtest.h>

#include <limits>

namespace gf {
namespace {

std::vector<float> RandomPoints(int n, uint64_t seed, double scale = 0.1) {
  Rng rng(seed);
  std::vector<float> points(static_cast<size_t>(n) * 3);
  for (float& v : points) v = static_cast<float>(rng.Uniform(-scale, scale));
  return points;
}

float Dist2(const float* a, const float* b) {
  const float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return dx * dx + dy * dy + dz * dz;
}

// Textbook FPS: recompute every point's distance to the whole chosen set at each step.
std::vector<int32_t> BruteForceFps(const std::vector<float>& points, int count) {
  const int n = static_cast<int>(points.size() / 3);
  std::vector<int32_t> chosen = {0};
  while (static_cast<int>(chosen.size()) < count) {
    int best = -1;
    float best_d2 = -1;
    for (int i = 0; i < n; ++i) {
      float d2 = std::numeric_limits<float>::infinity();
      for (int32_t c : chosen) d2 = std::min(d2, Dist2(&points[3 * i], &points[3 * c]));
      if (d2 > best_d2) {
        best_d2 = d2;
        best = i;
      }
    }
    chosen.push_back(best);
  }
  return chosen;
}

std::vector<int32_t> BruteForceBall(const std::vector<float>& points,
                                    const std::vector<float>& centroids,
                                    float radius,
                                    int samples) {
  std::vector<int32_t> out;
  for (size_t j = 0; j < centroids.size() / 3; ++j) {
    std::vector<int32_t> inside;
    for (size_t i = 0; i < points.size() / 3; ++i)
      if (Dist2(&points[3 * i], &centroids[3 * j]) < radius * radius)
        inside.push_back(static_cast<int32_t>(i));
    if (inside.empty()) inside.push_back(-1);  // never expected: centroids are points
    for (int k = 0; k < samples; ++k)
      out.push_back(k < static_cast<int>(inside.size()) ? inside[k] : inside[0]);
  }
  return out;
}

TEST(FarthestPointSample, MatchesBruteForce) {
  for (uint64_t seed : {1, 2, 3}) {
    const std::vector<float> points = RandomPoints(300, seed);
    EXPECT_EQ(FarthestPointSample(points.data(), 300, 40), BruteForceFps(points, 40)) << seed;
  }
}

// The loops run 4, 8 or 16 points at a time (by instruction set) over padded arrays: every size
// around those widths, and exact ties (a grid has many equal distances) go to the lowest index.
TEST(FarthestPointSample, MatchesBruteForceForAnySizeAndTies) {
  for (int n = 1; n <= 40; ++n) {
    const std::vector<float> points = RandomPoints(n, 10 + n);
    EXPECT_EQ(FarthestPointSample(points.data(), n, n), BruteForceFps(points, n)) << n;
  }
  std::vector<float> grid;
  for (int x = 0; x < 5; ++x)
    for (int y = 0; y < 5; ++y)
      for (int z = 0; z < 3; ++z) grid.insert(grid.end(), {float(x), float(y), float(z)});
  const int n = static_cast<int>(grid.size() / 3);  // 75: not a multiple of any width
  EXPECT_EQ(FarthestPointSample(grid.data(), n, 30), BruteForceFps(grid, 30));
}

TEST(FarthestPointSample, PicksDistinctSpreadPoints) {
  // Four corners of a square plus points near its centre: the corners come first.
  std::vector<float> points = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0.5f, 0.5f, 0, 0.4f, 0.5f, 0};
  const std::vector<int32_t> idx = FarthestPointSample(points.data(), 6, 4);
  EXPECT_EQ(idx, (std::vector<int32_t>{0, 2, 1, 3}));
  // Asking for more than there are: a permutation, then index 0 repeated.
  const std::vector<int32_t> all = FarthestPointSample(points.data(), 6, 8);
  EXPECT_EQ(all[6], 0);
  EXPECT_EQ(all[7], 0);
}

TEST(BallQuery, MatchesBruteForce) {
  const std::vector<float> points = RandomPoints(500, 4);
  const std::vector<int32_t> fps = FarthestPointSample(points.data(), 500, 32);
  std::vector<float> centroids;
  for (int32_t i : fps)
    for (int k = 0; k < 3; ++k) centroids.push_back(points[3 * i + k]);
  for (float radius : {0.02f, 0.05f, 0.3f}) {
    EXPECT_EQ(BallQuery(points.data(), 500, centroids.data(), 32, radius, 16),
              BruteForceBall(points, centroids, radius, 16))
        << radius;
  }
}

TEST(BallQuery, EmptyBallTakesNearestPoint) {
  const std::vector<float> points = {0, 0, 0, 1, 0, 0};
  const std::vector<float> centroid = {0.9f, 0, 0};
  EXPECT_EQ(BallQuery(points.data(), 2, centroid.data(), 1, 0.01f, 3),
            (std::vector<int32_t>{1, 1, 1}));
}

TEST(BallQuery, EmptyBallTakesTheLowestOfEquallyNearPoints) {
  // 21 points at (1, 0, i mod 2) and a centroid far above them: with points 17 and 5 raised to
  // z = 2 they tie as the nearest (exactly: the same coordinates), and 5 is taken; lowered back,
  // the ten odd points at z = 1 tie, and 1 is taken.
  std::vector<float> points;
  for (int i = 0; i < 21; ++i) points.insert(points.end(), {1.0f, 0.0f, float(i % 2)});
  points[3 * 17 + 2] = 2.0f;
  points[3 * 5 + 2] = 2.0f;
  const std::vector<float> centroid = {1.0f, 0.0f, 10.0f};
  EXPECT_EQ(BallQuery(points.data(), 21, centroid.data(), 1, 0.01f, 2),
            (std::vector<int32_t>{5, 5}));
  points[3 * 17 + 2] = 1.0f;
  points[3 * 5 + 2] = 1.0f;
  EXPECT_EQ(BallQuery(points.data(), 21, centroid.data(), 1, 0.01f, 1), (std::vector<int32_t>{1}));
}

TEST(BallQuery, StopsAtSamplesInIndexOrder) {
  // 40 points all within the radius: the first 10 indices, whatever the vector width.
  const std::vector<float> points = RandomPoints(40, 6, 0.001);
  const std::vector<float> centroid = {0, 0, 0};
  std::vector<int32_t> first(10);
  for (int i = 0; i < 10; ++i) first[size_t(i)] = i;
  EXPECT_EQ(BallQuery(points.data(), 40, centroid.data(), 1, 0.1f, 10), first);
}

TEST(PointSamplingBatch, SameForAnyThreadCount) {
  const int batch = 7, n = 200;
  const std::vector<float> points = RandomPoints(batch * n, 5);
  const std::vector<int32_t> one = FarthestPointSampleBatch(points.data(), batch, n, 20, 1);
  EXPECT_EQ(one, FarthestPointSampleBatch(points.data(), batch, n, 20, 3));
  for (int b = 0; b < batch; ++b) {
    const std::vector<int32_t> single = FarthestPointSample(points.data() + b * n * 3, n, 20);
    EXPECT_TRUE(std::equal(single.begin(), single.end(), one.begin() + b * 20)) << b;
  }
  std::vector<float> centroids;
  for (int b = 0; b < batch; ++b)
    for (int j = 0; j < 20; ++j)
      for (int k = 0; k < 3; ++k) centroids.push_back(points[(b * n + one[b * 20 + j]) * 3 + k]);
  EXPECT_EQ(BallQueryBatch(points.data(), batch, n, centroids.data(), 20, 0.05f, 8, 1),
            BallQueryBatch(points.data(), batch, n, centroids.data(), 20, 0.05f, 8, 2));
}

}  // namespace
}  // namespace gf
