#include "datasets/render_observations.h"

#include "core/depth_image.h"
#include "core/json_utils.h"
#include "core/mesh_io.h"
#include "core/mesh_query.h"
#include "core/observation_file.h"
#include "datasets/object_set.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

namespace gf {
namespace {

namespace fs = std::filesystem;

std::string Bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Two procedural objects (a mug with a handle, a box) in a fresh folder.
std::string MakeObjects(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/render_observations_test_" + name;
  fs::remove_all(dir);
  GenerateObjectsOptions options;
  options.output_dir = dir + "/objects";
  options.categories = {"mug", "box"};
  options.objects_per_category = 1;
  RunGenerateObjects(options);
  return dir;
}

RenderObservationsOptions SmallRun(const std::string& dir, const std::string& out, int threads) {
  RenderObservationsOptions options;
  options.objects_dir = dir + "/objects";
  options.output_dir = dir + "/" + out;
  options.clouds_per_object = 3;
  options.render.camera = {160, 120, 96.0, 96.0, 80.0, 60.0};  // the default camera at 1/4 size
  options.render.points_per_cloud = 256;
  options.threads = threads;
  options.progress = false;
  return options;
}

// --depth_png: every view as a 16-bit depth PNG in millimetres with its camera JSON. Read back with
// those intrinsics and turned by T_obj_camera, each pixel lies on the mesh (noise off: only the
// millimetre rounding is left); the observation files do not change.
TEST(RunRenderObservations, DepthPngsHoldEachViewAsADepthCameraWritesIt) {
  const std::string dir = MakeObjects("depth");
  RenderObservationsOptions options = SmallRun(dir, "with_depth", 2);
  options.clouds_per_object = 1;
  options.object_ids = {"mug_000"};
  options.render.noise.enabled = false;
  options.depth_png = true;
  RunRenderObservations(options);
  RenderObservationsOptions plain = options;
  plain.output_dir = dir + "/without_depth";
  plain.depth_png = false;
  RunRenderObservations(plain);
  EXPECT_EQ(Bytes(options.output_dir + "/mug_000.h5"), Bytes(plain.output_dir + "/mug_000.h5"));
  EXPECT_FALSE(fs::exists(plain.output_dir + "/depth"));

  const MeshQuery mesh(ReadObjectPly(dir + "/objects/meshes/mug_000.ply"));
  for (int v = 0; v < 4; ++v) {
    const std::string stem = options.output_dir + "/depth/mug_000_c0_v" + std::to_string(v);
    const CameraIntrinsics camera = ReadCameraJson(stem + ".json");
    EXPECT_EQ(camera.width, 160);
    const nlohmann::json json = ReadJsonFile(stem + ".json");
    Eigen::Matrix4d T_obj_camera;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) T_obj_camera(r, c) = json.at("T_obj_camera")[r][c].get<double>();
    int64_t missing = 0;
    const std::vector<Eigen::Vector3f> points = ReadDepthPng(stem + ".png", camera, &missing);
    ASSERT_GT(points.size(), 100u) << stem;
    EXPECT_EQ(static_cast<int64_t>(points.size()) + missing, 160 * 120);
    double worst = 0.0;
    for (const Eigen::Vector3f& p : points) {
      const Eigen::Vector3d p_obj = (T_obj_camera * p.cast<double>().homogeneous()).head<3>();
      worst = std::max(worst, mesh.Nearest(p_obj).first);
    }
    EXPECT_LT(worst, 0.0012) << stem;  // ≤ 0.5 mm of depth rounding, along a slanted ray
  }
}

TEST(RunRenderObservations, WritesLabelledCloudsIdenticalForAnyThreadCount) {
  const std::string dir = MakeObjects("threads");
  const RenderObservationsSummary one = RunRenderObservations(SmallRun(dir, "one", 1));
  EXPECT_EQ(one.objects.written, 2);
  EXPECT_TRUE(one.objects.failed.empty());
  EXPECT_EQ(one.views, 2 * 3 * 4);
  RunRenderObservations(SmallRun(dir, "two", 2));
  for (const std::string id : {"box_000", "mug_000"}) {
    EXPECT_EQ(Bytes(dir + "/one/" + id + ".h5"), Bytes(dir + "/two/" + id + ".h5")) << id;
  }
  const ObservationSet mug = ReadObservationFile(dir + "/one/mug_000.h5");
  EXPECT_EQ(mug.object_id, "mug_000");
  EXPECT_EQ(mug.size(), 3u);
  EXPECT_EQ(mug.points_per_cloud(), 256u);
  EXPECT_EQ(mug.views_per_cloud(), 4u);
  ASSERT_EQ(mug.part_names, (std::vector<std::string>{"body", "handle"}));
  int handle_points = 0;
  for (const ObservedCloud& c : mug.clouds) {
    for (int32_t l : c.part_labels) handle_points += l == 1;
  }
  EXPECT_GT(handle_points, 0);  // four views around the mug always see its handle
  EXPECT_TRUE(fs::exists(dir + "/one/render_options.json"));
}

TEST(RunRenderObservations, KeepsFinishedFilesAndReportsBadObjects) {
  const std::string dir = MakeObjects("rerun");
  RunRenderObservations(SmallRun(dir, "obs", 2));
  const RenderObservationsSummary again = RunRenderObservations(SmallRun(dir, "obs", 2));
  EXPECT_EQ(again.objects.written, 0);
  EXPECT_EQ(again.objects.already_done, 2);

  fs::remove(dir + "/obs/box_000.h5");
  std::ofstream(dir + "/objects/meshes/box_000.ply") << "ply\nformat ascii 1.0\nend_header\n";
  const RenderObservationsSummary broken = RunRenderObservations(SmallRun(dir, "obs", 2));
  ASSERT_EQ(broken.objects.failed.size(), 1u);
  EXPECT_EQ(broken.objects.failed[0].first, "box_000");
  EXPECT_NE(broken.objects.failed[0].second.find("box_000.ply"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir + "/obs/box_000.h5"));
}

}  // namespace
}  // namespace gf
