#include "datasets/shape_builders.h"

#include "core/transform.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace gf {
namespace {

// Volume ratio of a solid revolved with n inscribed segments to the smooth solid: each ring is a
// regular n-gon of area (n/2) r^2 sin(2 pi / n) instead of pi r^2, and between rings the facets are
// planar trapezoids, so the ratio is exact for any polygonal profile.
double PolygonFactor(int n) { return n * std::sin(2.0 * kPi / n) / (2.0 * kPi); }

int FacesOfPart(const TriangleMesh& mesh, const std::string& part) {
  const int index = mesh.PartIndex(part);
  int count = 0;
  for (const int p : mesh.face_parts) count += p == index ? 1 : 0;
  return count;
}

TEST(CosSin, MatchesLibmToAFewUlps) {
  for (int i = -2000; i <= 2000; ++i) {
    const double angle = i * 0.0137;
    const Eigen::Vector2d cs = CosSin(angle);
    EXPECT_NEAR(cs.x(), std::cos(angle), 4e-16) << angle;
    EXPECT_NEAR(cs.y(), std::sin(angle), 4e-16) << angle;
  }
  EXPECT_EQ(CosSin(0.0), Eigen::Vector2d(1.0, 0.0));
  EXPECT_EQ(CosSin(kPi).x(), -1.0);
  EXPECT_THROW(CosSin(std::nan("")), std::invalid_argument);
}

TEST(BuildRevolution, SolidCylinderHasExactPolygonVolume) {
  const double r = 0.03, h = 0.1;
  for (const int n : {8, 48, 96}) {
    const TriangleMesh mesh = BuildRevolution({{0, 0}, {r, 0}, {r, h}, {0, h}}, "body", n);
    EXPECT_TRUE(ComputeTopology(mesh).IsWatertight());
    EXPECT_EQ(mesh.NumVertices(), 2u * n + 2u);
    EXPECT_EQ(mesh.NumFaces(), 4u * n);
    const MassProperties props = ComputeMassProperties(mesh);
    EXPECT_NEAR(props.volume / (kPi * r * r * h * PolygonFactor(n)), 1.0, 1e-12) << n;
    EXPECT_NEAR(props.centroid.z(), 0.5 * h, 1e-12);
    EXPECT_DOUBLE_EQ(props.bbox_max.x(), r);
  }
}

TEST(BuildRevolution, CupShellVolumeAndSegmentLabels) {
  const double R = 0.04, H = 0.1, w = 0.005, b = 0.008;
  const std::vector<Eigen::Vector2d> profile = {
      {0, 0}, {R, 0}, {R, H}, {R - w, H}, {R - w, b}, {0, b}};
  const std::vector<std::string> parts = {"base", "outside", "rim", "inside", "inside"};
  const int n = 48;
  const TriangleMesh mesh = BuildRevolution(profile, parts, n);
  ASSERT_TRUE(ComputeTopology(mesh).IsWatertight());
  const double expected = kPi * (R * R * H - (R - w) * (R - w) * (H - b)) * PolygonFactor(n);
  EXPECT_NEAR(ComputeMassProperties(mesh).volume / expected, 1.0, 1e-12);
  EXPECT_EQ(mesh.part_names, (std::vector<std::string>{"base", "outside", "rim", "inside"}));
  EXPECT_EQ(FacesOfPart(mesh, "base"), n);  // a fan around the pole
  EXPECT_EQ(FacesOfPart(mesh, "outside"), 2 * n);
  EXPECT_EQ(FacesOfPart(mesh, "rim"), 2 * n);
  EXPECT_EQ(FacesOfPart(mesh, "inside"), 3 * n);
}

TEST(BuildRevolution, EitherProfileDirectionGivesOutwardFaces) {
  std::vector<Eigen::Vector2d> profile = {{0, 0}, {0.02, 0}, {0.02, 0.05}, {0, 0.05}};
  const double forward = ComputeMassProperties(BuildRevolution(profile, "p", 16)).volume;
  std::reverse(profile.begin(), profile.end());
  const TriangleMesh reversed = BuildRevolution(profile, "p", 16);
  EXPECT_TRUE(ComputeTopology(reversed).IsWatertight());
  EXPECT_GT(forward, 0.0);
  EXPECT_NEAR(ComputeMassProperties(reversed).volume, forward, 1e-15);
}

TEST(BuildRevolution, RejectsProfilesOffTheAxisOrPinched) {
  EXPECT_THROW(BuildRevolution({{0.01, 0}, {0.02, 0}, {0.02, 0.05}, {0, 0.05}}, "p", 16),
               std::invalid_argument);
  EXPECT_THROW(BuildRevolution({{0, 0}, {0.02, 0}, {0, 0.02}, {0.02, 0.05}, {0, 0.05}}, "p", 16),
               std::invalid_argument);
  EXPECT_THROW(BuildRevolution({{0, 0}, {0.02, 0}, {0, 0.05}}, std::vector<std::string>{"p"}, 16),
               std::invalid_argument);
}

TEST(BuildPrism, SquareWithSquareHoleHasAnnulusVolume) {
  Polygon2d polygon;
  polygon.outer = {{0, 0}, {0.1, 0}, {0.1, 0.1}, {0, 0.1}};
  polygon.holes = {{{0.03, 0.03}, {0.03, 0.07}, {0.07, 0.07}, {0.07, 0.03}}};  // given clockwise
  const TriangleMesh mesh = BuildPrism(polygon, 0.01, 0.03, "plate");
  ASSERT_TRUE(ComputeTopology(mesh).IsWatertight());
  EXPECT_NEAR(ComputeMassProperties(mesh).volume, (0.01 - 0.0016) * 0.02, 1e-15);
  // 8 loop vertices, one hole: 8 + 2 - 2 = 8 cap triangles per side, plus 16 wall triangles.
  EXPECT_EQ(mesh.NumFaces(), 32u);
}

TEST(BuildPrism, TwoFingerRingsInAnEllipse) {
  Polygon2d polygon;
  polygon.outer = EllipsePolygon({0, 0}, {0.05, 0.03}, 64);
  polygon.holes.push_back(EllipsePolygon({-0.02, 0}, {0.01, 0.01}, 32));
  polygon.holes.push_back(EllipsePolygon({0.02, 0}, {0.01, 0.01}, 32));
  const TriangleMesh mesh = BuildPrism(polygon, 0.0, 0.005, "rings");
  ASSERT_TRUE(ComputeTopology(mesh).IsWatertight());
  const double area = 0.5 * (SignedArea2(polygon.outer) - 2.0 * SignedArea2(polygon.holes[0]));
  EXPECT_NEAR(ComputeMassProperties(mesh).volume, area * 0.005, 1e-15);
}

TEST(BuildPrism, RejectsCrossingLoops) {
  Polygon2d polygon;
  polygon.outer = {{0, 0}, {0.1, 0}, {0.1, 0.1}, {0, 0.1}};
  polygon.holes = {
      {{0.05, 0.05}, {0.15, 0.05}, {0.15, 0.08}, {0.05, 0.08}}};  // crosses the outer loop
  EXPECT_THROW(BuildPrism(polygon, 0.0, 0.01, "p"), std::invalid_argument);
  EXPECT_THROW(BuildPrism(Polygon2d{{{0, 0}, {1, 0}, {1, 1}}, {}}, 0.0, 0.0, "p"),
               std::invalid_argument);
}

TEST(BooleanPolygons, UnionAndDifferenceAreas) {
  const std::vector<Eigen::Vector2d> a = {{0, 0}, {2, 0}, {2, 2}, {0, 2}};
  const std::vector<Eigen::Vector2d> b = {{1, 1}, {3, 1}, {3, 3}, {1, 3}};
  const std::vector<Eigen::Vector2d> hole = {{0.2, 0.2}, {0.6, 0.2}, {0.6, 0.6}, {0.2, 0.6}};
  const std::vector<Polygon2d> result = BooleanPolygons({a, b}, {hole});
  ASSERT_EQ(result.size(), 1u);
  ASSERT_EQ(result[0].holes.size(), 1u);
  EXPECT_EQ(result[0].outer.size(), 8u);
  const double area =
      0.5 * (std::abs(SignedArea2(result[0].outer)) - std::abs(SignedArea2(result[0].holes[0])));
  EXPECT_DOUBLE_EQ(area, 7.0 - 0.16);
  const TriangleMesh mesh = BuildPrism(result[0], 0.0, 1.0, "p");
  EXPECT_TRUE(ComputeTopology(mesh).IsWatertight());
  EXPECT_NEAR(ComputeMassProperties(mesh).volume, 6.84, 1e-12);
  // Disjoint inputs stay separate pieces.
  const std::vector<Eigen::Vector2d> far = {{5, 5}, {6, 5}, {6, 6}, {5, 6}};
  EXPECT_EQ(BooleanPolygons({a, far}, {}).size(), 2u);
}

TEST(BuildBox, VolumeFramesAndSubdivision) {
  const Eigen::Vector3d size(0.1, 0.05, 0.02);
  const Eigen::Affine3d pose = Eigen::Translation3d(1.0, 2.0, 3.0) *
                               Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized());
  const TriangleMesh coarse = BuildBox(size, pose, "b");
  EXPECT_EQ(coarse.NumFaces(), 12u);
  EXPECT_EQ(coarse.NumVertices(), 8u);
  const TriangleMesh fine = BuildBox(size, pose, "b", 0.01);
  // 10 x 5 x 2 cells: 2 * (10*5 + 5*2 + 2*10) quads.
  EXPECT_EQ(fine.NumFaces(), 2u * 2u * 80u);
  for (const TriangleMesh* mesh : {&coarse, &fine}) {
    EXPECT_TRUE(ComputeTopology(*mesh).IsWatertight());
    const MassProperties props = ComputeMassProperties(*mesh);
    EXPECT_NEAR(props.volume, 1e-4, 1e-15);
    EXPECT_NEAR((props.centroid - Eigen::Vector3d(1, 2, 3)).norm(), 0.0, 1e-12);
  }
  EXPECT_THROW(BuildBox(Eigen::Vector3d(0.1, 0.0, 0.1), Eigen::Affine3d::Identity(), "b"),
               std::invalid_argument);
}

TEST(BuildTube, StraightTubeIsAPolygonCylinder) {
  const int n = 24;
  const double r = 0.01, length = 0.2;
  const Eigen::Vector3d dir = Eigen::Vector3d(1, 1, 1).normalized();
  const TriangleMesh mesh = BuildTube({Eigen::Vector3d::Zero(), length * dir}, r, n, "t");
  ASSERT_TRUE(ComputeTopology(mesh).IsWatertight());
  EXPECT_NEAR(
      ComputeMassProperties(mesh).volume / (kPi * r * r * length * PolygonFactor(n)), 1.0, 1e-12);
}

TEST(BuildTube, HalfTorusArcVolumeByPappus) {
  // Half a torus (major radius 0.04, tube radius 0.006): Pappus gives area x centre-line length.
  const int n = 48, steps = 64;
  const double major = 0.04, r = 0.006;
  std::vector<Eigen::Vector3d> path;
  for (const Eigen::Vector2d& p : EllipseArc({0, 0}, {major, major}, 0.0, kPi, steps)) {
    path.emplace_back(p.x(), 0.0, p.y());
  }
  const TriangleMesh mesh = BuildTube(path, r, n, "handle");
  ASSERT_TRUE(ComputeTopology(mesh).IsWatertight());
  // The centre line is a chord polygon (length ratio sin(x)/x, x = pi / 2 steps) and rings at the
  // joints sit in the bisector planes, so expect the inscribed values to within 0.1 %.
  const double half_angle = kPi / (2 * steps);
  const double expected =
      kPi * r * r * PolygonFactor(n) * kPi * major * std::sin(half_angle) / half_angle;
  EXPECT_NEAR(ComputeMassProperties(mesh).volume / expected, 1.0, 1e-3);
  EXPECT_THROW(BuildTube({{0, 0, 0}, {1, 0, 0}, {0, 0, 0.1}}, 0.01, 8, "t"), std::invalid_argument);
}

TEST(UnionMeshes, OverlappingBoxesHaveAnalyticVolumeAndBothLabels) {
  // a: [0, 0.1] x [0, 0.1] x [0, 0.1]; b: [0.05, 0.15] x [0.02, 0.08] x [0.03, 0.2].
  const TriangleMesh a = BuildBox(Eigen::Vector3d(0.1, 0.1, 0.1),
                                  Eigen::Affine3d(Eigen::Translation3d(0.05, 0.05, 0.05)),
                                  "a",
                                  0.03);
  const TriangleMesh b = BuildBox(Eigen::Vector3d(0.1, 0.06, 0.17),
                                  Eigen::Affine3d(Eigen::Translation3d(0.1, 0.05, 0.115)),
                                  "b");
  const TriangleMesh u = UnionMeshes(a, b);
  ASSERT_TRUE(ComputeTopology(u).IsWatertight());
  const double overlap = 0.05 * 0.06 * 0.07;
  EXPECT_NEAR(ComputeMassProperties(u).volume, 1e-3 + 0.1 * 0.06 * 0.17 - overlap, 1e-15);
  EXPECT_EQ(u.part_names, (std::vector<std::string>{"a", "b"}));
  ASSERT_EQ(u.face_parts.size(), u.NumFaces());
  // Faces strictly outside the other box carry their own box's label.
  int a_faces = 0, b_faces = 0;
  for (size_t i = 0; i < u.NumFaces(); ++i) {
    const Eigen::Vector3i& f = u.faces[i];
    const Eigen::Vector3d c = (u.vertices[f[0]] + u.vertices[f[1]] + u.vertices[f[2]]) / 3.0;
    if (c.x() < 0.049) {
      EXPECT_EQ(u.part_names[u.face_parts[i]], "a");
    }
    if (c.x() > 0.101 || c.z() > 0.101) {
      EXPECT_EQ(u.part_names[u.face_parts[i]], "b");
    }
    (u.face_parts[i] == 0 ? a_faces : b_faces)++;
  }
  EXPECT_GT(a_faces, 0);
  EXPECT_GT(b_faces, 0);
}

// A tetrahedron whose edge AB also has a point M in its middle: the bottom is split at M, and the
// side ABD's edge AB is closed by the zero-area face (B, A, M). The surface is closed, but the
// sliver has no normal, and ComputeTopology counts it degenerate and its edges open.
TEST(RemoveZeroAreaFaces, FlipsASliverAwayKeepingTheSolidAndItsLabels) {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.5, 0, 0}};  // A B C D M
  const int A = 0, B = 1, C = 2, D = 3, M = 4;
  mesh.faces = {{A, C, M}, {M, C, B}, {A, B, D}, {A, D, C}, {B, C, D}, {B, A, M}};
  const int bottom = mesh.AddPart("bottom"), side = mesh.AddPart("side");
  mesh.face_parts = {bottom, bottom, side, side, side, side};
  const MeshTopology before = ComputeTopology(mesh);
  EXPECT_EQ(before.degenerate_faces, 1);
  EXPECT_FALSE(before.IsWatertight());

  EXPECT_EQ(RemoveZeroAreaFaces(&mesh), 1);
  EXPECT_TRUE(ComputeTopology(mesh).IsWatertight());
  EXPECT_NEAR(ComputeMassProperties(mesh).volume, 1.0 / 6.0, 1e-15);
  ASSERT_EQ(mesh.face_parts.size(), mesh.NumFaces());
  EXPECT_EQ(FacesOfPart(mesh, "bottom"), 2);  // the bottom is untouched
  for (size_t i = 0; i < mesh.NumFaces(); ++i) EXPECT_GT(FaceArea(mesh, static_cast<int>(i)), 0.0);

  // A mesh without such faces is left as it is.
  const TriangleMesh box =
      BuildBox(Eigen::Vector3d(0.1, 0.2, 0.3), Eigen::Affine3d::Identity(), "b");
  TriangleMesh same = box;
  EXPECT_EQ(RemoveZeroAreaFaces(&same), 0);
  EXPECT_EQ(same.vertices, box.vertices);
  EXPECT_EQ(same.faces, box.faces);
}

TEST(UnionMeshes, CylinderThroughBoxKeepsPartsAndIsDeterministic) {
  const TriangleMesh box =
      BuildBox(Eigen::Vector3d(0.05, 0.05, 0.05), Eigen::Affine3d::Identity(), "box");
  const TriangleMesh rod = BuildTube({{-0.1, 0.001, 0.002}, {0.1, 0.001, 0.002}}, 0.01, 32, "rod");
  const TriangleMesh u1 = UnionMeshes(box, rod);
  const TriangleMesh u2 = UnionMeshes(box, rod);
  ASSERT_TRUE(ComputeTopology(u1).IsWatertight());
  const double rod_area = 16.0 * 0.01 * 0.01 * std::sin(2.0 * kPi / 32.0);
  EXPECT_NEAR(ComputeMassProperties(u1).volume, 0.05 * 0.05 * 0.05 + rod_area * 0.15, 1e-12);
  EXPECT_EQ(u1.vertices, u2.vertices);
  EXPECT_EQ(u1.faces, u2.faces);
  EXPECT_EQ(u1.face_parts, u2.face_parts);
  EXPECT_GT(FacesOfPart(u1, "box"), 0);
  EXPECT_GT(FacesOfPart(u1, "rod"), 0);
  EXPECT_THROW(UnionMeshes(TriangleMesh{}, rod), std::invalid_argument);
}

TEST(BuildSuperquadric, EllipsoidBoxyAndPinchedVolumes) {
  const Eigen::Vector3d semi(0.03, 0.02, 0.05);
  const double ellipsoid = 4.0 / 3.0 * kPi * semi.prod();
  const double box = 8.0 * semi.prod();
  const Eigen::Affine3d pose(Eigen::Translation3d(0.1, -0.2, 0.3));
  const TriangleMesh round = BuildSuperquadric(semi, 1.0, 1.0, 64, pose, "q");
  ASSERT_TRUE(ComputeTopology(round).IsWatertight());
  const MassProperties round_props = ComputeMassProperties(round);
  EXPECT_NEAR(round_props.volume / ellipsoid, 1.0, 0.01);  // inscribed facets: a little smaller
  EXPECT_LT(round_props.volume, ellipsoid);
  EXPECT_NEAR((round_props.bbox_max - round_props.bbox_min - 2.0 * semi).norm(), 0.0, 1e-12);
  EXPECT_NEAR((round_props.centroid - pose.translation()).norm(), 0.0, 1e-9);
  // Squarer than the ellipsoid below 1, towards the octahedron (volume 8abc/6) at 2.
  const double boxy =
      ComputeMassProperties(BuildSuperquadric(semi, 0.5, 0.5, 64, pose, "q")).volume;
  const double pinched =
      ComputeMassProperties(BuildSuperquadric(semi, 2.0, 2.0, 64, pose, "q")).volume;
  EXPECT_GT(boxy, round_props.volume);
  EXPECT_LT(boxy, box);
  EXPECT_NEAR(pinched / (box / 6.0), 1.0, 0.01);
  EXPECT_EQ(BuildSuperquadric(semi, 0.75, 1.5, 32, pose, "q").vertices,
            BuildSuperquadric(semi, 0.75, 1.5, 32, pose, "q").vertices);
  EXPECT_THROW(BuildSuperquadric(semi, 0.3, 1.0, 32, pose, "q"), std::invalid_argument);
  EXPECT_THROW(BuildSuperquadric(semi, 0.25, 1.0, 32, pose, "q"), std::invalid_argument);
  EXPECT_THROW(BuildSuperquadric(semi, 1.0, 1.0, 31, pose, "q"), std::invalid_argument);
  EXPECT_THROW(BuildSuperquadric(-semi, 1.0, 1.0, 32, pose, "q"), std::invalid_argument);
}

TEST(BooleanMeshes, UnionsAndADrilledHoleHaveAnalyticVolumes) {
  // Three boxes in a row overlapping by 1 cm, minus a hexagonal rod through the middle one.
  const Eigen::Vector3d size(0.05, 0.04, 0.03);
  std::vector<TriangleMesh> row;
  for (int i = 0; i < 3; ++i) {
    row.push_back(BuildBox(size,
                           Eigen::Affine3d(Eigen::Translation3d(0.04 * i, 0.0, 0.0)),
                           "box" + std::to_string(i)));
  }
  const std::vector<Eigen::Vector2d> rod_profile = {
      {0.0, -0.1}, {0.01, -0.1}, {0.01, 0.1}, {0.0, 0.1}};
  TriangleMesh rod = BuildRevolution(rod_profile, "hole", 6);
  TransformMesh(Eigen::Affine3d(Eigen::Translation3d(0.04, 0.0, 0.0)), &rod);
  const TriangleMesh united = BooleanMeshes(row, {});
  ASSERT_TRUE(ComputeTopology(united).IsWatertight());
  const double row_volume = size.prod() * (3.0 - 2.0 * 0.01 / 0.05);
  EXPECT_NEAR(ComputeMassProperties(united).volume, row_volume, 1e-15);
  const TriangleMesh drilled = BooleanMeshes(row, {rod});
  ASSERT_TRUE(ComputeTopology(drilled).IsWatertight());
  const double hexagon = 1.5 * std::sqrt(3.0) * 0.01 * 0.01;
  EXPECT_NEAR(ComputeMassProperties(drilled).volume, row_volume - hexagon * size.z(), 1e-15);
  EXPECT_EQ(drilled.part_names, (std::vector<std::string>{"box0", "box1", "box2", "hole"}));
  EXPECT_GT(FacesOfPart(drilled, "hole"), 0);  // the hole's walls
  EXPECT_EQ(BooleanMeshes(row, {rod}).vertices, drilled.vertices);
  EXPECT_THROW(BooleanMeshes({}, {rod}), std::invalid_argument);
  // Everything carved away.
  EXPECT_THROW(BooleanMeshes({row[1]},
                             {BuildBox(Eigen::Vector3d(1, 1, 1),
                                       Eigen::Affine3d(Eigen::Translation3d(0.04, 0, 0)),
                                       "all")}),
               std::runtime_error);
}

TEST(LabelFacesByCentroid, SplitsByPlaneAndRestOnGroundCentres) {
  TriangleMesh mesh = BuildBox(Eigen::Vector3d(0.2, 0.1, 0.04),
                               Eigen::Affine3d(Eigen::Translation3d(0.3, -0.2, 0.5)),
                               "x",
                               0.02);
  LabelFacesByCentroid(
      {"left", "right"}, [](const Eigen::Vector3d& c) { return c.x() < 0.3 ? 0 : 1; }, &mesh);
  EXPECT_EQ(FacesOfPart(mesh, "left"), FacesOfPart(mesh, "right"));
  RestOnGround(&mesh);
  const MassProperties props = ComputeMassProperties(mesh);
  EXPECT_EQ(props.bbox_min.z(), 0.0);
  EXPECT_NEAR(props.bbox_min.x() + props.bbox_max.x(), 0.0, 1e-15);
  EXPECT_NEAR(props.bbox_min.y() + props.bbox_max.y(), 0.0, 1e-15);
}

}  // namespace
}  // namespace gf
