#include "datasets/render_observations.h"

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
