#include "refine/samplers.h"

#include "core/gripper.h"
#include "core/rng.h"

#include <gtest/gtest.h>

namespace gf {
namespace {

// Points on the surface of an axis-aligned box centred at the origin, ~2 mm apart.
std::vector<Eigen::Vector3f> BoxCloud(const Eigen::Vector3f& size, double spacing = 0.003) {
  std::vector<Eigen::Vector3f> points;
  const Eigen::Vector3f h = 0.5f * size;
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    const int nu = static_cast<int>(size[u] / spacing), nv = static_cast<int>(size[v] / spacing);
    for (int side = -1; side <= 1; side += 2) {
      for (int i = 0; i <= nu; ++i) {
        for (int j = 0; j <= nv; ++j) {
          Eigen::Vector3f p;
          p[axis] = side * h[axis];
          p[u] = -h[u] + size[u] * i / nu;
          p[v] = -h[v] + size[v] * j / nv;
          points.push_back(p);
        }
      }
    }
  }
  return points;
}

GripperModel Panda() { return LoadGripper(ResolveGripperPath("franka_panda")); }

TEST(EstimateNormals, BoxFacesPointOutward) {
  const std::vector<Eigen::Vector3f> cloud = BoxCloud(Eigen::Vector3f(0.05f, 0.05f, 0.1f));
  const std::vector<Eigen::Vector3f> normals = EstimateNormals(cloud, 0.008);
  int good = 0, face_points = 0;
  for (size_t i = 0; i < cloud.size(); ++i) {
    if (std::abs(cloud[i].z()) > 0.0499f && cloud[i].head<2>().cwiseAbs().maxCoeff() < 0.015f) {
      ++face_points;
      good += normals[i].z() * (cloud[i].z() > 0 ? 1 : -1) > 0.95f;
    }
  }
  ASSERT_GT(face_points, 10);
  EXPECT_EQ(good, face_points);
}

class SamplerTest : public ::testing::TestWithParam<const char*> {};

TEST_P(SamplerTest, GraspsAreCollisionFreeAndHoldThePart) {
  const GripperModel gripper = Panda();
  const std::vector<Eigen::Vector3f> cloud = BoxCloud(Eigen::Vector3f(0.04f, 0.05f, 0.12f));
  SamplerOptions options;
  options.sampler = GetParam();
  options.count = 20;
  options.threads = 2;
  const std::vector<Eigen::Matrix4d> grasps = SampleGrasps(cloud, gripper, options, 3, "box_000");
  ASSERT_EQ(grasps.size(), 20u);
  for (const Eigen::Matrix4d& T : grasps) {
    EXPECT_EQ(CountGripperCollisions(cloud, gripper, T, 0.0), 0);
    // Something lies between the fingers.
    int inside = 0;
    const Eigen::Matrix4d T_grasp_obj = T.inverse();
    for (const Eigen::Vector3f& p : cloud) {
      inside +=
          gripper.closing_volume.Contains((T_grasp_obj * p.cast<double>().homogeneous()).head<3>());
    }
    EXPECT_GT(inside, 3);
  }
  // Same seed → same grasps, whatever the thread count.
  options.threads = 1;
  const std::vector<Eigen::Matrix4d> again = SampleGrasps(cloud, gripper, options, 3, "box_000");
  ASSERT_EQ(again.size(), grasps.size());
  for (size_t i = 0; i < grasps.size(); ++i) EXPECT_EQ(again[i], grasps[i]);
}

INSTANTIATE_TEST_SUITE_P(CloudSamplers, SamplerTest, ::testing::Values("gpd", "antipodal"));

TEST(SamplerChain, SplitsAndValidates) {
  EXPECT_EQ(SamplerChain("gpd,uniform"), (std::vector<std::string>{"gpd", "uniform"}));
  EXPECT_EQ(SamplerChain("gpd"), (std::vector<std::string>{"gpd"}));
  SamplerOptions options;
  options.sampler = "gpd,uniform";
  EXPECT_NO_THROW(options.Check());
  options.sampler = "gpd,vae";
  EXPECT_ANY_THROW(options.Check());
}

TEST(UniformSampler, CoversTheGrownBox) {
  const std::vector<Eigen::Vector3f> cloud = BoxCloud(Eigen::Vector3f(0.04f, 0.05f, 0.12f), 0.01);
  SamplerOptions options;
  options.sampler = "uniform";
  options.count = 100;
  const std::vector<Eigen::Matrix4d> grasps = SampleGrasps(cloud, Panda(), options, 0, "x");
  ASSERT_EQ(grasps.size(), 100u);
  double max_x = -1;
  for (const Eigen::Matrix4d& T : grasps) {
    EXPECT_LE(std::abs(T(0, 3)), 0.02 + 0.1123 + 1e-9);
    max_x = std::max(max_x, T(0, 3));
  }
  EXPECT_GT(max_x, 0.05);
}

}  // namespace
}  // namespace gf
