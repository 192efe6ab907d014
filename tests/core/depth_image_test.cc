// Depth images in a depth camera driver's format, and the camera JSON beside them.
#include "core/depth_image.h"

#include "core/errors.h"
#include "core/json_utils.h"
#include "core/png_plot.h"

#include "common/mutations.h"
#include "common/temp_dir.h"
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace gf {
namespace {

CameraIntrinsics SmallCamera() {
  CameraIntrinsics camera;
  camera.width = 64;
  camera.height = 48;
  camera.fx = camera.fy = 50.0;
  camera.cx = 31.5;
  camera.cy = 23.5;
  return camera;
}

// Points on the rays of pixel centres come back at the millimetre; of two points on one pixel the
// nearer is kept; points behind the camera, outside the image or not finite are left out.
TEST(DepthImage, PointsComeBackOnTheirPixelsInWholeMillimetres) {
  const std::string dir = FreshTempDir("depth_image");
  const CameraIntrinsics camera = SmallCamera();
  const auto on_pixel = [&](int u, int v, double z) {
    return Eigen::Vector3f(static_cast<float>((u - camera.cx) * z / camera.fx),
                           static_cast<float>((v - camera.cy) * z / camera.fy),
                           static_cast<float>(z));
  };
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<Eigen::Vector3f> points = {on_pixel(3, 4, 0.6012),
                                               on_pixel(3, 4, 0.9),  // hidden behind the first
                                               on_pixel(40, 30, 1.25),
                                               Eigen::Vector3f(0.0f, 0.0f, -1.0f),
                                               on_pixel(200, 4, 0.5),
                                               Eigen::Vector3f(nan, nan, nan)};
  WriteDepthPng(dir + "/depth.png", camera, points);
  int64_t missing = 0;
  const std::vector<Eigen::Vector3f> read = ReadDepthPng(dir + "/depth.png", camera, &missing);
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(missing, 64 * 48 - 2);
  EXPECT_LT((read[0] - on_pixel(3, 4, 0.601)).norm(), 1e-6);  // row-major: (3, 4) first
  EXPECT_LT((read[1] - on_pixel(40, 30, 1.25)).norm(), 1e-6);
}

TEST(DepthImage, CameraJsonRoundTripsAndRefusesOtherUnits) {
  const std::string dir = FreshTempDir("depth_camera");
  const CameraIntrinsics camera = SmallCamera();
  WriteCameraJson(dir + "/camera.json", camera, Eigen::Matrix4d::Identity());
  const CameraIntrinsics read = ReadCameraJson(dir + "/camera.json");
  EXPECT_EQ(read.width, 64);
  EXPECT_EQ(read.height, 48);
  EXPECT_DOUBLE_EQ(read.cx, 31.5);
  nlohmann::json json = ReadJsonFile(dir + "/camera.json");
  json["depth_unit"] = 0.0001;
  WriteJsonFile(dir + "/tenth_mm.json", json);
  try {
    ReadCameraJson(dir + "/tenth_mm.json");
    FAIL() << "a depth unit of 0.1 mm was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("depth_unit"), std::string::npos) << e.what();
  }
  json.erase("depth_unit");
  json["fx"] = -1.0;
  WriteJsonFile(dir + "/bad_fx.json", json);
  EXPECT_THROW(ReadCameraJson(dir + "/bad_fx.json"), InputError);
}

// A colour PNG, one of another size and mutated depth images: points or an error naming the file.
TEST(DepthImage, ForeignAndMutatedFilesEndInPointsOrAClearError) {
  const std::string dir = FreshTempDir("depth_mutations");
  const CameraIntrinsics camera = SmallCamera();
  WritePng(dir + "/colour.png", BlankImage(64, 48));
  EXPECT_THROW(ReadDepthPng(dir + "/colour.png", camera), InputError);
  CameraIntrinsics other = camera;
  other.width = 32;
  std::vector<Eigen::Vector3f> wall;
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 64; ++u) {
      const double z = 1.0 + 0.001 * u;  // a slanted wall filling the image
      wall.emplace_back(static_cast<float>((u - camera.cx) * z / camera.fx),
                        static_cast<float>((v - camera.cy) * z / camera.fy),
                        static_cast<float>(z));
    }
  WriteDepthPng(dir + "/seed.png", camera, wall);
  EXPECT_THROW(ReadDepthPng(dir + "/seed.png", other), InputError);
  EXPECT_EQ(ReadDepthPng(dir + "/seed.png", camera).size(), 64u * 48u);
  const testing::MutationTally tally = testing::RunMutations(
      dir + "/seed.png", dir + "/mutated.png", 300, [&](const std::string& p) {
        ReadDepthPng(p, camera);
      });
  EXPECT_GT(tally.refused, 30);
}

}  // namespace
}  // namespace gf
