#include "core/observation_file.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/grasp_file.h"
#include "core/rng.h"
#include "core/transform.h"

#include "common/h5_mutations.h"
#include "common/mutations.h"
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

namespace gf {
namespace {

namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/observation_file_test_" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string Bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

ObservationSet MakeSet(int clouds, int points, int views) {
  Rng rng(3);
  ObservationSet set;
  set.object_id = "mug_000";
  set.part_names = {"body", "handle"};
  set.camera.width = 320;
  set.camera.height = 240;
  for (int c = 0; c < clouds; ++c) {
    ObservedCloud cloud;
    for (int i = 0; i < points; ++i) {
      cloud.points_obj.emplace_back(rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1), rng.Uniform());
      cloud.part_labels.push_back(static_cast<int32_t>(rng.UniformInt(-1, 1)));
    }
    for (int v = 0; v < views; ++v) {
      cloud.T_obj_camera.push_back(
          MakeTransform(rng.UniformRotation(), Eigen::Vector3d(0.5, 0.1 * v, 0.3)));
    }
    set.clouds.push_back(cloud);
  }
  set.seed = 0xfeedbeefcafeULL;
  set.options_json = "{\"views\": 4}";
  set.producer = "test";
  return set;
}

TEST(ObservationFile, RoundTripIsExactAndBytesAreDeterministic) {
  const std::string dir = TempDir("round_trip");
  const ObservationSet set = MakeSet(3, 100, 4);
  WriteObservationFile(dir + "/a.h5", set);
  WriteObservationFile(dir + "/b.h5", set);
  EXPECT_EQ(Bytes(dir + "/a.h5"), Bytes(dir + "/b.h5"));
  const ObservationSet back = ReadObservationFile(dir + "/a.h5");
  EXPECT_EQ(back.object_id, set.object_id);
  EXPECT_EQ(back.part_names, set.part_names);
  EXPECT_EQ(back.camera.width, 320);
  EXPECT_EQ(back.camera.fx, set.camera.fx);
  EXPECT_EQ(back.seed, set.seed);
  EXPECT_EQ(back.options_json, set.options_json);
  ASSERT_EQ(back.size(), 3u);
  for (size_t c = 0; c < 3; ++c) {
    EXPECT_EQ(back.clouds[c].points_obj, set.clouds[c].points_obj);
    EXPECT_EQ(back.clouds[c].part_labels, set.clouds[c].part_labels);
    EXPECT_EQ(back.clouds[c].T_obj_camera, set.clouds[c].T_obj_camera);
  }
  // Only the final file: no temporaries left.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 2);
}

TEST(ObservationFile, RejectsInconsistentSetsBeforeWriting) {
  const std::string dir = TempDir("reject");
  ObservationSet set = MakeSet(2, 10, 4);
  set.clouds[1].points_obj.pop_back();
  set.clouds[1].part_labels.pop_back();
  EXPECT_THROW(WriteObservationFile(dir + "/x.h5", set), std::invalid_argument);
  set = MakeSet(2, 10, 4);
  set.clouds[0].part_labels[3] = 2;  // only two parts
  EXPECT_THROW(WriteObservationFile(dir + "/x.h5", set), std::invalid_argument);
  set = MakeSet(2, 10, 4);
  set.clouds[0].points_obj[0].x() = std::nanf("");
  EXPECT_THROW(WriteObservationFile(dir + "/x.h5", set), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir + "/x.h5"));
}

TEST(ObservationFile, NamesTheFileWhenTheGroupIsMissing) {
  const std::string dir = TempDir("missing");
  GraspSet grasps;
  grasps.object.file = "meshes/x.ply";
  WriteGraspFile(dir + "/grasps.h5", grasps);
  try {
    ReadObservationFile(dir + "/grasps.h5");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("grasps.h5"), std::string::npos) << message;
    EXPECT_NE(message.find("observations"), std::string::npos) << message;
  }
  EXPECT_THROW(ReadObservationFile(dir + "/none.h5"), InputError);
}

// Mutated observation files (issue 19): a set or an error naming the file, never a crash.
TEST(ObservationFile, MutatedFilesEndInASetOrAClearError) {
  const std::string dir = TempDir("mutations");
  WriteObservationFile(dir + "/seed.h5", MakeSet(2, 50, 4));
  const testing::MutationTally tally =
      testing::RunMutations(dir + "/seed.h5", dir + "/mutated.h5", 300, [](const std::string& p) {
        ReadObservationFile(p);
      });
  EXPECT_GT(tally.refused, 30);
}

// Structural mutations (issue 19): every dataset missing, retyped, reshaped, resized or declared
// with 2^32 unwritten rows; a set or an error naming the file, with no huge allocation.
TEST(ObservationFile, StructurallyMutatedFilesEndInASetOrAClearError) {
  const std::string dir = TempDir("structural");
  WriteObservationFile(dir + "/seed.h5", MakeSet(2, 50, 4));
  const testing::MutationTally tally = testing::RunH5Mutations(
      dir + "/seed.h5", dir + "/mutated.h5", [](const std::string& p) { ReadObservationFile(p); });
  EXPECT_GT(tally.refused, tally.accepted);
}

}  // namespace
}  // namespace gf
