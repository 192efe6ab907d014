#include "refine/scan_input.h"

#include "core/depth_image.h"
#include "core/errors.h"
#include "core/file_utils.h"
#include "core/gripper.h"
#include "core/json_utils.h"
#include "core/mesh.h"
#include "core/mesh_query.h"
#include "core/png_plot.h"
#include "core/rng.h"
#include "datasets/observation_renderer.h"
#include "refine/refine.h"

#include "common/temp_dir.h"
#include "common/test_meshes.h"
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace gf {
namespace {

// Two boxes on a table (top at z = 0 of the base frame), seen by one camera: a 6×6×10 cm box at
// (0.45, 0.12) and a smaller 4×4×6 cm one at (0.55, −0.1).
struct SyntheticScan {
  std::string scan;
  std::string camera_pose;
  Eigen::Matrix4d T_base_camera;
  std::string depth_png;    // the same view as a 16-bit depth image (mm)
  std::string camera_json;  // and its intrinsics
};

SyntheticScan RenderScan(const std::string& dir, bool with_table, bool with_objects) {
  TriangleMesh scene;
  if (with_table) {
    AppendMesh(testing::MakeBox({0.8, 0.8, 0.02}, {0.5, 0.0, -0.01}), "table", &scene);
  }
  if (with_objects) {
    AppendMesh(testing::MakeBox({0.06, 0.06, 0.10}, {0.45, 0.12, 0.05}), "big", &scene);
    AppendMesh(testing::MakeBox({0.04, 0.04, 0.06}, {0.55, -0.10, 0.03}), "small", &scene);
  }
  CameraIntrinsics camera;
  camera.width = 320;
  camera.height = 240;
  camera.fx = camera.fy = 190.0;
  camera.cx = 160.0;
  camera.cy = 120.0;
  SyntheticScan out;
  out.T_base_camera = LookAtCamera({0.95, 0.05, 0.55}, {0.5, 0.0, 0.03});
  Rng rng(3, 0, 0);
  const DepthView view =
      RenderDepthView(MeshQuery(scene), camera, out.T_base_camera, DepthNoiseOptions{}, &rng);
  std::vector<Eigen::Vector3f> points = view.points_camera;
  // The renderer casts pixel u's ray through u + 0.5: the standard convention's principal point is
  // half a pixel less (core/depth_image.h).
  CameraIntrinsics standard = camera;
  standard.cx -= 0.5;
  standard.cy -= 0.5;
  out.depth_png = dir + "/depth.png";
  out.camera_json = dir + "/camera.json";
  WriteDepthPng(out.depth_png, standard, points);
  WriteCameraJson(out.camera_json, standard);
  // Dropout pixels, as a depth camera writes them: NaN and inf between the valid ones.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (size_t i = 0; i < points.size(); i += 7) {
    points.insert(points.begin() + i, Eigen::Vector3f(nan, nan, nan));
  }
  points.push_back(Eigen::Vector3f(std::numeric_limits<float>::infinity(), 0, 1));
  out.scan = dir + "/scan.pcd";
  WritePcdWithLabels(out.scan, points, {});
  nlohmann::json pose = {{"T_base_camera", nlohmann::json::array()}};
  for (int r = 0; r < 4; ++r) {
    pose["T_base_camera"].push_back({out.T_base_camera(r, 0),
                                     out.T_base_camera(r, 1),
                                     out.T_base_camera(r, 2),
                                     out.T_base_camera(r, 3)});
  }
  out.camera_pose = dir + "/pose.json";
  WriteJsonFile(out.camera_pose, pose);
  return out;
}

std::string ErrorOf(const std::function<void()>& f);

// A depth image of the same view finds the same table and objects as the cloud, within the
// millimetre rounding of its depths; pixels without depth are counted like NaN points.
TEST(SegmentScan, ReadsADepthImageWithItsIntrinsics) {
  const std::string dir = FreshTempDir("scan_depth_png");
  const SyntheticScan scan = RenderScan(dir, true, true);
  ScanOptions options;
  options.camera_pose = scan.camera_pose;
  const SegmentedScan from_cloud = SegmentScan(scan.scan, options);
  EXPECT_NE(ErrorOf([&] { SegmentScan(scan.depth_png, options); }).find("--camera_intrinsics"),
            std::string::npos);
  options.camera_intrinsics = scan.camera_json;
  const SegmentedScan from_image = SegmentScan(scan.depth_png, options);
  ASSERT_EQ(from_image.cluster_sizes.size(), 2u);
  EXPECT_GT(from_image.object.removed_non_finite, 1000);  // the background has no depth
  EXPECT_NEAR(from_image.plane_base.w(), from_cloud.plane_base.w(), 1e-3);
  EXPECT_LT(
      (from_image.T_base_obj.topRightCorner<3, 1>() - from_cloud.T_base_obj.topRightCorner<3, 1>())
          .norm(),
      2e-3);
  EXPECT_NEAR(
      from_image.cluster_sizes[0], from_cloud.cluster_sizes[0], 0.05 * from_cloud.cluster_sizes[0]);
  // An 8-bit image, or one of another size than the camera's, is refused naming the file.
  RgbImage rgb = BlankImage(320, 240);
  WritePng(dir + "/colour.png", rgb);
  EXPECT_NE(ErrorOf([&] { SegmentScan(dir + "/colour.png", options); }).find("16-bit"),
            std::string::npos);
  CameraIntrinsics small;
  small.width = 100;
  small.height = 80;
  WriteCameraJson(dir + "/small.json", small);
  options.camera_intrinsics = dir + "/small.json";
  EXPECT_NE(ErrorOf([&] { SegmentScan(scan.depth_png, options); }).find("320x240"),
            std::string::npos);
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SegmentScan, FindsTheTableAndTheObjects) {
  const std::string dir = FreshTempDir("scan_segment");
  const SyntheticScan scan = RenderScan(dir, true, true);
  ScanOptions options;
  options.camera_pose = scan.camera_pose;
  const SegmentedScan largest = SegmentScan(scan.scan, options);
  EXPECT_GT(largest.object.removed_non_finite, 100);
  EXPECT_NEAR(largest.plane_base.z(), 1.0, 1e-3);
  EXPECT_NEAR(largest.plane_base.w(), 0.0, 2e-3);
  ASSERT_EQ(largest.cluster_sizes.size(), 2u);
  EXPECT_NEAR(largest.T_base_obj(0, 3), 0.45, 0.03);
  EXPECT_NEAR(largest.T_base_obj(1, 3), 0.12, 0.03);
  EXPECT_NEAR(largest.T_base_obj(2, 3), 0.0, 3e-3);
  // The object frame: points above z = 0, the camera where it was.
  for (const Eigen::Vector3f& p : largest.object.points) EXPECT_GT(p.z(), 0.0f);
  const Eigen::Vector3d camera_base =
      (largest.T_base_obj * largest.object.T_obj_camera[0]).topRightCorner<3, 1>();
  EXPECT_NEAR((camera_base - Eigen::Vector3d(0.95, 0.05, 0.55)).norm(), 0.0, 1e-6);
  // The scene's table is z = 0 of its world; the object lies on it.
  EXPECT_NEAR(largest.scene.T_world_obj(2, 3), 0.0, 3e-3);
  options.object = "1";
  const SegmentedScan small = SegmentScan(scan.scan, options);
  EXPECT_NEAR(small.T_base_obj(1, 3), -0.10, 0.03);
  options.object = "nearest";  // to the base: the big box (0.47 m against 0.56 m)
  EXPECT_NEAR(SegmentScan(scan.scan, options).T_base_obj(1, 3), 0.12, 0.03);
}

TEST(RunRefine, GraspsFromAScanLandOnTheChosenObjectAndStayOutOfTheTable) {
  const std::string dir = FreshTempDir("scan_refine");
  const SyntheticScan scan = RenderScan(dir, true, true);
  RefineOptions options;
  options.execution.scene = scan.scan;
  options.scan.camera_pose = scan.camera_pose;
  options.scan.object = "1";  // the small box at (0.55, −0.10)
  options.classifiers = {"E"};
  options.sampler.sampler = "gpd,antipodal";
  options.sampler.count = 40;
  options.top = 10;
  options.flow.steps = 5;
  options.out = dir + "/out/grasps.h5";
  options.threads = 2;
  options.quiet = true;
  const RefineSummary summary = RunRefine(options);
  ASSERT_TRUE(summary.T_base_obj.has_value());
  ASSERT_EQ(summary.ranked.size(), 10u);
  const GripperModel gripper = LoadGripper(ResolveGripperPath("franka_panda"));
  for (const RefinedGrasp& grasp : summary.ranked) {
    const Eigen::Matrix4d T_base_grasp = *summary.T_base_obj * grasp.T_obj_grasp;
    const Eigen::Vector3d tcp =
        (T_base_grasp * Eigen::Vector4d(0, 0, gripper.tcp_depth, 1)).head<3>();
    EXPECT_LT((tcp.head<2>() - Eigen::Vector2d(0.55, -0.10)).norm(), 0.05) << tcp.transpose();
    EXPECT_LT(tcp.z(), 0.08);
    for (const OrientedBox& box : gripper.CollisionBoxes(gripper.max_opening)) {
      for (const Eigen::Vector3d& c : box.Corners()) {
        EXPECT_GT((T_base_grasp * c.homogeneous()).z(), -0.003);  // the table top is z = 0
      }
    }
  }
  EXPECT_TRUE(FileExists(dir + "/out/grasps_base.csv"));
  EXPECT_TRUE(FileExists(dir + "/out/grasps.csv"));
}

TEST(SegmentScan, BadScansGetOneLineErrors) {
  const std::string dir = FreshTempDir("scan_errors");
  ScanOptions options;
  // An empty table.
  const SyntheticScan table_only = RenderScan(dir, true, false);
  options.camera_pose = table_only.camera_pose;
  EXPECT_NE(ErrorOf([&] { SegmentScan(table_only.scan, options); }).find("no object on the table"),
            std::string::npos);
  // A wall (the plane x = 0.8 of the base frame): no horizontal plane.
  std::vector<Eigen::Vector3f> wall;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) wall.emplace_back(0.8f, 0.01f * i, 0.01f * j);
  WritePcdWithLabels(dir + "/wall.pcd", wall, {});
  options.camera_pose.clear();
  options.T_base_camera = "1 0 0 0  0 1 0 0  0 0 1 0  0 0 0 1";
  EXPECT_NE(ErrorOf([&] { SegmentScan(dir + "/wall.pcd", options); }).find("no table plane"),
            std::string::npos);
  // Camera poses that are not one.
  options.T_base_camera = "1 0 0 0  0 2 0 0  0 0 1 0  0 0 0 1";
  EXPECT_NE(ErrorOf([&] { ReadCameraPose(options); }).find("rigid"), std::string::npos);
  options.T_base_camera = "1 0 0 0  0 1 0 0  0 0 1 nan  0 0 0 1";
  EXPECT_NE(ErrorOf([&] { ReadCameraPose(options); }).find("finite"), std::string::npos);
  options.T_base_camera = "1 0 0";
  EXPECT_NE(ErrorOf([&] { ReadCameraPose(options); }).find("16 numbers"), std::string::npos);
  options.T_base_camera.clear();
  EXPECT_NE(ErrorOf([&] { ReadCameraPose(options); }).find("camera's pose"), std::string::npos);
  // An object index the scan does not have.
  const SyntheticScan full = RenderScan(dir, true, true);
  options.camera_pose = full.camera_pose;
  options.object = "5";
  EXPECT_NE(ErrorOf([&] { SegmentScan(full.scan, options); }).find("2 object cluster(s)"),
            std::string::npos);
}

}  // namespace
}  // namespace gf
