#include "datasets/observation_renderer.h"

#include "core/rng.h"
#include "core/transform.h"

#include "common/test_meshes.h"
#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace gf {
namespace {

// A 10 cm cube centred at the origin whose top face (z = +5 cm) is part "lid" and the rest "body".
TriangleMesh LabelledCube() {
  TriangleMesh mesh = testing::MakeBox(Eigen::Vector3d(0.1, 0.1, 0.1));
  mesh.part_names = {"body", "lid"};
  mesh.face_parts.assign(mesh.NumFaces(), 0);
  mesh.face_parts[2] = mesh.face_parts[3] = 1;  // the quad {4, 5, 7, 6}: z = +0.05
  return mesh;
}

DepthNoiseOptions NoNoise() {
  DepthNoiseOptions noise;
  noise.enabled = false;
  return noise;
}

TEST(LookAtCamera, LooksAtTheTargetWithImageUpAlongUp) {
  const Eigen::Matrix4d T = LookAtCamera(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d::Zero());
  EXPECT_TRUE(IsRigidTransform(T));
  EXPECT_TRUE((T.block<3, 1>(0, 2).isApprox(Eigen::Vector3d(-1, 0, 0))));  // z: forward
  EXPECT_TRUE((T.block<3, 1>(0, 1).isApprox(Eigen::Vector3d(0, 0, -1))));  // y: image down
  // Straight down along up: still a valid rotation.
  EXPECT_TRUE(IsRigidTransform(LookAtCamera(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d::Zero())));
}

TEST(RenderDepthView, BoxFromAboveHasTheExpectedDepthsAndPixelCount) {
  const MeshQuery cube(LabelledCube());
  const CameraIntrinsics camera;
  const Eigen::Matrix4d T_obj_camera =
      LookAtCamera(Eigen::Vector3d(0, 0, 0.5), Eigen::Vector3d::Zero());
  Rng rng(1);
  const DepthView view = RenderDepthView(cube, camera, T_obj_camera, NoNoise(), &rng);
  ASSERT_FALSE(view.points_camera.empty());
  for (size_t i = 0; i < view.points_camera.size(); ++i) {
    EXPECT_NEAR(view.points_camera[i].z(), 0.45, 1e-6);  // the top face, 45 cm away
    EXPECT_EQ(view.part_labels[i], 1);
  }
  // The 10 cm face at 45 cm covers (0.1 · 383 / 0.45)² ≈ 7244 pixels.
  const double expected = std::pow(0.1 * camera.fx / 0.45, 2);
  EXPECT_NEAR(static_cast<double>(view.points_camera.size()), expected, 0.03 * expected);
  // Only pixels that can see the cube were cast, far fewer than the image.
  EXPECT_LT(view.rays_cast, camera.width * camera.height / 10);
}

TEST(RenderDepthView, SideViewSeesOnlyTheBodyAndNoiseGrowsWithRange) {
  const MeshQuery cube(LabelledCube());
  const CameraIntrinsics camera;
  Rng rng(2);
  const DepthView side =
      RenderDepthView(cube,
                      camera,
                      LookAtCamera(Eigen::Vector3d(0.6, 0, 0), Eigen::Vector3d::Zero()),
                      NoNoise(),
                      &rng);
  ASSERT_FALSE(side.points_camera.empty());
  for (int32_t label : side.part_labels) EXPECT_EQ(label, 0);

  DepthNoiseOptions noise;
  noise.edge_dropout = 0.0;
  double sum = 0, sum2 = 0;
  const Eigen::Matrix4d top = LookAtCamera(Eigen::Vector3d(0, 0, 0.65), Eigen::Vector3d::Zero());
  const DepthView noisy = RenderDepthView(cube, camera, top, noise, &rng);
  for (const Eigen::Vector3f& p : noisy.points_camera) sum += p.z(), sum2 += p.z() * p.z();
  const double n = static_cast<double>(noisy.points_camera.size());
  const double mean = sum / n, stddev = std::sqrt(sum2 / n - mean * mean);
  const double sigma = noise.base + noise.quadratic * 0.6 * 0.6;  // depth 0.6 m
  EXPECT_NEAR(mean, 0.6, 1e-4);
  EXPECT_NEAR(stddev, sigma, 0.1 * sigma);
}

TEST(RenderDepthView, GrazingSurfacesAndEdgesDropOut) {
  const MeshQuery cube(LabelledCube());
  const CameraIntrinsics camera;
  // Nearly edge-on to the top face: 80° between its normal and the ray.
  const Eigen::Vector3d eye(0.5 * std::cos(0.1745), 0.0, 0.05 + 0.5 * std::sin(0.1745));
  const Eigen::Matrix4d T = LookAtCamera(eye, Eigen::Vector3d(0, 0, 0.05));
  Rng a(3), b(3);
  const DepthView clean = RenderDepthView(cube, camera, T, NoNoise(), &a);
  DepthNoiseOptions noise;
  const DepthView noisy = RenderDepthView(cube, camera, T, noise, &b);
  int lid_clean = 0, lid_noisy = 0;
  for (int32_t l : clean.part_labels) lid_clean += l == 1;
  for (int32_t l : noisy.part_labels) lid_noisy += l == 1;
  ASSERT_GT(lid_clean, 100);
  EXPECT_LT(lid_noisy, 0.75 * lid_clean);  // (80° − 75°)/15° = 1/3 dropped, plus edges
  EXPECT_LT(noisy.points_camera.size(), clean.points_camera.size());
}

TEST(RenderFusedCloud, FusesViewsInTheObjectFrameDeterministically) {
  const MeshQuery cube(LabelledCube());
  RenderOptions options;
  options.points_per_cloud = 512;
  const ObservedCloud cloud = RenderFusedCloud(cube, options, 7, "cube", 0);
  ASSERT_EQ(cloud.points_obj.size(), 512u);
  ASSERT_EQ(cloud.T_obj_camera.size(), 4u);
  std::set<int32_t> labels(cloud.part_labels.begin(), cloud.part_labels.end());
  EXPECT_EQ(labels, (std::set<int32_t>{0, 1}));  // views from above see the lid and the sides
  for (const Eigen::Vector3f& p : cloud.points_obj) {
    // On the cube's surface (noise is a few mm at most).
    EXPECT_LT(p.cwiseAbs().maxCoeff(), 0.05 + 0.006);
    EXPECT_GT(p.cwiseAbs().maxCoeff(), 0.05 - 0.006);
  }
  const ObservedCloud again = RenderFusedCloud(cube, options, 7, "cube", 0);
  EXPECT_EQ(again.points_obj, cloud.points_obj);
  EXPECT_EQ(again.part_labels, cloud.part_labels);
  const ObservedCloud other = RenderFusedCloud(cube, options, 7, "cube", 1);
  EXPECT_NE(other.points_obj, cloud.points_obj);
}

TEST(VoxelDownsample, OnePointPerVoxelWithTheMajorityLabel) {
  std::vector<Eigen::Vector3f> points = {{0.001f, 0.001f, 0.001f},
                                         {0.002f, 0.002f, 0.002f},
                                         {0.0015f, 0.001f, 0.002f},
                                         {0.021f, 0.001f, 0.001f}};
  std::vector<int32_t> labels = {2, 1, 2, 0};
  VoxelDownsample(0.01, &points, &labels);
  ASSERT_EQ(points.size(), 2u);
  EXPECT_NEAR(points[0].x(), 0.0015f, 1e-6);
  EXPECT_NEAR(points[0].z(), 0.0016667f, 1e-6);
  EXPECT_EQ(labels, (std::vector<int32_t>{2, 0}));
}

TEST(ResampleToCount, SubsetWhenMorePaddedWhenFewerErrorWhenNone) {
  std::vector<Eigen::Vector3f> points;
  std::vector<int32_t> labels;
  for (int i = 0; i < 10; ++i) points.emplace_back(i, 0, 0), labels.push_back(i);
  Rng rng(4);
  auto p = points;
  auto l = labels;
  ResampleToCount(4, &rng, &p, &l);
  ASSERT_EQ(p.size(), 4u);
  EXPECT_EQ(std::set<int32_t>(l.begin(), l.end()).size(), 4u);  // no repeats
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ(p[i].x(), l[i]);     // labels follow their points
  p = points, l = labels;
  ResampleToCount(25, &rng, &p, &l);
  ASSERT_EQ(p.size(), 25u);
  EXPECT_EQ(std::set<int32_t>(l.begin(), l.end()).size(), 10u);  // every point kept
  std::vector<Eigen::Vector3f> none;
  std::vector<int32_t> no_labels;
  EXPECT_THROW(ResampleToCount(4, &rng, &none, &no_labels), std::invalid_argument);
}

}  // namespace
}  // namespace gf
