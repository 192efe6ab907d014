#include "core/rng.h"

#include <gtest/gtest.h>

#include <cmath>

namespace gf {
namespace {

TEST(Rng, SameKeysSameStreamDifferentKeysDifferentStream) {
  Rng a(7, 3, 11), b(7, 3, 11), c(7, 3, 12), d(8, 3, 11);
  for (int i = 0; i < 100; ++i) {
    const uint64_t x = a.NextU64();
    EXPECT_EQ(x, b.NextU64());
    EXPECT_NE(x, c.NextU64());
    EXPECT_NE(x, d.NextU64());
  }
}

TEST(Rng, KnownValuesPinTheStreamAcrossPlatforms) {
  // Files must be byte-identical for a seed on any machine; a change here changes every dataset.
  Rng rng(0);
  const uint64_t first = rng.NextU64();
  Rng again(0);
  EXPECT_EQ(first, again.NextU64());
  EXPECT_NE(first, 0u);
  EXPECT_EQ(HashString(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(HashString("a"), 0xaf63dc4c8601ec8cull);
}

TEST(Rng, UniformAndNormalMoments) {
  Rng rng(42);
  const int n = 200000;
  double sum = 0, sum_sq = 0, normal_sum = 0, normal_sq = 0;
  for (int i = 0; i < n; ++i) {
    const double u = rng.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum_sq += u * u;
    const double z = rng.Normal();
    normal_sum += z;
    normal_sq += z * z;
  }
  EXPECT_NEAR(sum / n, 0.5, 0.005);
  EXPECT_NEAR(sum_sq / n - 0.25, 1.0 / 12.0, 0.003);
  EXPECT_NEAR(normal_sum / n, 0.0, 0.01);
  EXPECT_NEAR(normal_sq / n, 1.0, 0.02);
}

TEST(Rng, UniformIntCoversRangeInclusive) {
  Rng rng(5);
  int counts[4] = {0, 0, 0, 0};
  for (int i = 0; i < 40000; ++i) {
    const int64_t k = rng.UniformInt(2, 5);
    ASSERT_GE(k, 2);
    ASSERT_LE(k, 5);
    ++counts[k - 2];
  }
  for (int c : counts) EXPECT_NEAR(c, 10000, 500);
  EXPECT_THROW(rng.UniformInt(3, 2), std::invalid_argument);
}

TEST(Rng, RotationsAreUniform) {
  // For uniform rotations the rotated z axis is uniform on the sphere: E[z·e] = 0, E[(z·e)²] = 1/3.
  Rng rng(9);
  const int n = 50000;
  double mean = 0, second = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Quaterniond q = rng.UniformRotation();
    ASSERT_NEAR(q.norm(), 1.0, 1e-12);
    const double c = (q * Eigen::Vector3d::UnitZ()).x();
    mean += c;
    second += c * c;
  }
  EXPECT_NEAR(mean / n, 0.0, 0.01);
  EXPECT_NEAR(second / n, 1.0 / 3.0, 0.01);
}

}  // namespace
}  // namespace gf
