#include "core/mesh_query.h"

#include "core/parallel.h"
#include "core/rng.h"
#include "core/transform.h"

#include "common/test_meshes.h"
#include <gtest/gtest.h>

namespace gf {
namespace {

OrientedBox Box(const Eigen::Vector3d& center,
                const Eigen::Vector3d& size,
                const Eigen::Matrix3d& rotation = Eigen::Matrix3d::Identity()) {
  OrientedBox box;
  box.center = center;
  box.size = size;
  box.rotation = rotation;
  return box;
}

TEST(MeshQuery, RayHitsTheNearFaceWithItsNormal) {
  const MeshQuery query(testing::MakeBox(Eigen::Vector3d(0.1, 0.2, 0.3)));
  const auto hit = query.FirstHit(Eigen::Vector3d(-1, 0.01, 0.02), Eigen::Vector3d(2, 0, 0));
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->distance, 0.95, 1e-12);
  EXPECT_LT((hit->normal - Eigen::Vector3d(-1, 0, 0)).norm(), 1e-12);
  // From inside, the exit face.
  const auto exit = query.FirstHit(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 1));
  ASSERT_TRUE(exit.has_value());
  EXPECT_NEAR(exit->distance, 0.15, 1e-12);
  EXPECT_FALSE(query.FirstHit(Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(-1, 0, 0)).has_value());
  EXPECT_FALSE(
      query.FirstHit(Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(1, 0, 0), 0.5).has_value());
}

TEST(MeshQuery, ContainsInsideOutsideAndAlongEdges) {
  const MeshQuery query(testing::MakeBox(Eigen::Vector3d(0.1, 0.1, 0.1)));
  EXPECT_TRUE(query.Contains(Eigen::Vector3d(0, 0, 0)));
  EXPECT_TRUE(query.Contains(Eigen::Vector3d(0.049, -0.049, 0.049)));
  EXPECT_FALSE(query.Contains(Eigen::Vector3d(0.051, 0, 0)));
  EXPECT_FALSE(query.Contains(Eigen::Vector3d(1, 1, 1)));
  // Points on the diagonal plane where rays graze the triangles' shared edges.
  Rng rng(3);
  int errors = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d p(
        rng.Uniform(-0.08, 0.08), rng.Uniform(-0.08, 0.08), rng.Uniform(-0.08, 0.08));
    const bool inside = (p.cwiseAbs().array() < 0.05).all();
    errors += query.Contains(p) != inside;
  }
  EXPECT_EQ(errors, 0);
}

TEST(MeshQuery, BoxOverlapCoversCrossingContainmentAndSeparation) {
  const MeshQuery query(testing::MakeBox(Eigen::Vector3d(0.1, 0.1, 0.1)));
  EXPECT_TRUE(query.Overlaps(Box({0.05, 0, 0}, {0.02, 0.02, 0.02})));   // crosses a face
  EXPECT_TRUE(query.Overlaps(Box({0, 0, 0}, {0.01, 0.01, 0.01})));      // inside the object
  EXPECT_TRUE(query.Overlaps(Box({0, 0, 0}, {1, 1, 1})));               // holds the object
  EXPECT_FALSE(query.Overlaps(Box({0.08, 0, 0}, {0.02, 0.02, 0.02})));  // beside it
  // Rotated 45° about z, a box near the corner: its AABB overlaps, the box itself does not.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(kPi / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_FALSE(query.Overlaps(Box({0.075, 0.075, 0}, {0.02, 0.02, 0.02}, R)));
  EXPECT_TRUE(query.Overlaps(Box({0.06, 0.06, 0}, {0.04, 0.04, 0.02}, R)));
}

TEST(BoxIntersectsTriangle, SeparatingAxes) {
  const OrientedBox box = Box({0, 0, 0}, {2, 2, 2});
  EXPECT_TRUE(BoxIntersectsTriangle(box, {0, 0, 0}, {3, 0, 0}, {0, 3, 0}));
  EXPECT_FALSE(BoxIntersectsTriangle(box, {2, 2, 2}, {3, 2, 2}, {2, 3, 2}));
  // A long triangle in the plane x + y = c passes the box's vertical edge at (1, 1): it cuts the
  // box for c < 2 and misses it for c > 2, although its bounds overlap the box in both cases.
  EXPECT_FALSE(BoxIntersectsTriangle(box, {2.1, 0, -5}, {2.1, 0, 5}, {0, 2.1, 0}));
  EXPECT_TRUE(BoxIntersectsTriangle(box, {1.9, 0, -5}, {1.9, 0, 5}, {0, 1.9, 0}));
  // Edge-on: a thin sliver whose plane cuts the box but which lies beside it.
  EXPECT_FALSE(BoxIntersectsTriangle(box, {1.5, 1.5, -5}, {1.5, 1.5, 5}, {3, 3, 0}));
}

TEST(MeshQuery, SurfaceSamplesAreOnTheSurfaceAndAreaWeighted) {
  const MeshQuery query(testing::MakeBox(Eigen::Vector3d(0.1, 0.1, 0.4)));
  Rng rng(8);
  int on_long_sides = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const SurfaceSample s = query.SampleSurface(&rng);
    const Eigen::Vector3d a = s.point.cwiseAbs();
    const bool on_face = std::abs(a.x() - 0.05) < 1e-12 || std::abs(a.y() - 0.05) < 1e-12 ||
                         std::abs(a.z() - 0.2) < 1e-12;
    ASSERT_TRUE(on_face);
    on_long_sides += std::abs(s.normal.z()) < 0.5;
  }
  // Long sides hold 4·0.04 of the 0.18 m² area.
  EXPECT_NEAR(on_long_sides / double(n), 0.16 / 0.18, 0.01);
}

TEST(MeshQuery, ConcurrentQueriesAgree) {
  const MeshQuery query(testing::MakeBox(Eigen::Vector3d(0.1, 0.1, 0.1)));
  std::vector<int> results(4000);
  ParallelFor(results.size(), 2, [&](size_t i, int) {
    Rng rng(1, 0, i);
    const Eigen::Vector3d p(rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1));
    results[i] = query.Contains(p) + 2 * query.Overlaps(Box(p, {0.02, 0.02, 0.02}));
  });
  for (size_t i = 0; i < results.size(); ++i) {
    Rng rng(1, 0, i);
    const Eigen::Vector3d p(rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1));
    EXPECT_EQ(results[i], query.Contains(p) + 2 * query.Overlaps(Box(p, {0.02, 0.02, 0.02})));
  }
}

}  // namespace
}  // namespace gf
