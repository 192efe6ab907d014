#include "core/part_mass.h"

#include "core/mesh_query.h"

#include "common/test_meshes.h"
#include <gtest/gtest.h>

#include <stdexcept>

namespace gf {
namespace {

constexpr double kLength = 0.2, kSide = 0.04;

TEST(PartMassProperties, BarIsClosedAndLabelled) {
  const TriangleMesh bar = testing::MakeLabelledBar(kLength, kSide, 10, 0.0, {"handle", "head"});
  EXPECT_TRUE(ComputeTopology(bar).IsWatertight());
  EXPECT_NEAR(ComputeMassProperties(bar).volume, kLength * kSide * kSide, 1e-12);
}

TEST(PartMassProperties, EqualDensitiesGiveTheUniformProperties) {
  const MeshQuery query(testing::MakeLabelledBar(kLength, kSide, 10, 0.0, {"handle", "head"}));
  const MassProperties exact = query.properties();
  const MassProperties grid = PartMassProperties(query, {3.0, 3.0});
  EXPECT_EQ(grid.volume, exact.volume);
  EXPECT_LT((grid.centroid - exact.centroid).norm(), 1e-6);
  // The cells tile the bar exactly (20 × 100 × 20 of 2 mm), so the inertia is exact too.
  EXPECT_LT((grid.inertia_unit_density - exact.inertia_unit_density).norm(),
            1e-3 * exact.inertia_unit_density.norm());
}

TEST(PartMassProperties, AHeavyPartMovesTheCentreOfMassAndTheInertia) {
  // Head (x ≥ 0) 9 times as dense as the handle: the centre of mass sits at
  // (9·L/4 − L/4) / 10 = L/5 along x.
  const MeshQuery query(testing::MakeLabelledBar(kLength, kSide, 10, 0.0, {"handle", "head"}));
  const MassProperties p = PartMassProperties(query, {1.0, 9.0});
  EXPECT_NEAR(p.centroid.x(), kLength / 5, 1e-6);
  EXPECT_NEAR(p.centroid.y(), 0.0, 1e-9);
  EXPECT_NEAR(p.centroid.z(), 0.0, 1e-9);
  // Per kg of the whole bar: each half (mass share f, centre at ±L/4) contributes
  // f·((L/2)² + side²)/12 + f·(±L/4 − com)² about the y axis; the x axis is the bar's own.
  const double com = kLength / 5;
  double iyy = 0.0;
  for (const auto& [share, centre] : {std::pair{0.1, -kLength / 4}, std::pair{0.9, kLength / 4}}) {
    iyy += share * ((kLength / 2) * (kLength / 2) + kSide * kSide) / 12.0 +
           share * (centre - com) * (centre - com);
  }
  const double per_kg = 1.0 / p.volume;  // inertia_unit_density · (mass / volume) with mass 1 kg
  EXPECT_NEAR(p.inertia_unit_density(1, 1) * per_kg, iyy, 1e-3 * iyy);
  EXPECT_NEAR(p.inertia_unit_density(0, 0) * per_kg, kSide * kSide / 6.0, 1e-3 * kSide * kSide);
  EXPECT_LT(iyy,
            (kLength * kLength + kSide * kSide) / 12.0);  // mass nearer its centre than uniform
}

TEST(PartMassProperties, SameForAnyThreadCountAndThinObjectsRefineTheGrid) {
  const MeshQuery query(testing::MakeLabelledBar(kLength, kSide, 10, 0.03, {"handle", "head"}));
  const MassProperties one = PartMassProperties(query, {1.0, 7.85}, 0.002, 1);
  const MassProperties two = PartMassProperties(query, {1.0, 7.85}, 0.002, 2);
  EXPECT_EQ(one.centroid, two.centroid);
  EXPECT_EQ(one.inertia_unit_density, two.inertia_unit_density);
  // A 3 mm bar has a single row of 2 mm cells at most: the grid is refined until 4,000 cells lie
  // inside, and the centre of mass comes out right.
  const MeshQuery thin(testing::MakeLabelledBar(kLength, 0.003, 10, 0.0, {"handle", "head"}));
  EXPECT_NEAR(PartMassProperties(thin, {1.0, 9.0}).centroid.x(), kLength / 5, 1e-5);
}

TEST(PartMassProperties, RejectsMissingLabelsAndWrongDensities) {
  const MeshQuery unlabelled(testing::MakeBox(Eigen::Vector3d(0.1, 0.1, 0.1)));
  EXPECT_THROW(PartMassProperties(unlabelled, {1.0}), std::invalid_argument);
  const MeshQuery bar(testing::MakeLabelledBar(kLength, kSide, 4, 0.0, {"handle", "head"}));
  EXPECT_THROW(PartMassProperties(bar, {1.0}), std::invalid_argument);
  EXPECT_THROW(PartMassProperties(bar, {1.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(PartMassProperties(bar, {1.0, -2.0}), std::invalid_argument);
}

}  // namespace
}  // namespace gf
