#include "datagen/datagen.h"

#include "core/file_utils.h"
#include "core/grasp_file.h"
#include "datasets/object_set.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <thread>

namespace gf {
namespace {
namespace fs = std::filesystem;

// One small object set shared by the tests in this file (generated once).
const std::string& ObjectSet() {
  static const std::string dir = [] {
    // Per process: ctest runs each test case as its own process, several at once.
    const std::string d =
        ::testing::TempDir() + "/datagen_test_objects_" + std::to_string(getpid());
    fs::remove_all(d);
    GenerateObjectsOptions options;
    options.output_dir = d;
    options.categories = {"box", "cylinder", "mug"};
    options.objects_per_category = 1;
    options.seed = 3;
    RunGenerateObjects(options);
    return d;
  }();
  return dir;
}

DatagenOptions SmallRun(const std::string& output) {
  DatagenOptions options;
  options.objects_dir = ObjectSet();
  options.output_dir = output;
  fs::remove_all(output);
  options.seed = 9;
  options.candidates.antipodal_per_object = 60;
  options.candidates.random_per_object = 20;
  options.candidates.far_per_object = 4;
  options.chunk_size = 25;
  options.progress = false;
  return options;
}

std::string Bytes(const std::string& dir, const std::string& id) {
  return ReadFileToString(dir + "/" + id + ".h5");
}

const std::vector<std::string> kIds = {"box_000", "cylinder_000", "mug_000"};

TEST(RunDatagen, LabelsEveryObjectWithEveryReason) {
  const DatagenOptions options = SmallRun(::testing::TempDir() + "/datagen_basic");
  const DatagenSummary summary = RunDatagen(options);
  EXPECT_EQ(summary.objects.written, 3);
  EXPECT_TRUE(summary.objects.failed.empty());
  EXPECT_EQ(summary.candidates, 3 * 84);
  EXPECT_GT(summary.simulated, 0);
  EXPECT_GT(summary.positives(), 0);
  EXPECT_GT(summary.per_reason[static_cast<int>(GraspReason::kCollision)], 0);
  EXPECT_GT(summary.per_reason[static_cast<int>(GraspReason::kEmpty)], 0);
  for (const std::string& id : kIds) {
    const GraspSet set = ReadGraspFile(options.output_dir + "/" + id + ".h5");
    ASSERT_EQ(set.size(), 84u);
    EXPECT_EQ(set.gripper_type, "franka_panda");
    for (size_t i = 0; i < set.size(); ++i) {
      EXPECT_EQ(set.candidate_index[i], static_cast<int64_t>(i));
      EXPECT_EQ(set.object_in_gripper[i] == 1,
                set.reason[i] == static_cast<uint8_t>(GraspReason::kHeld));
    }
    // Far negatives (the last 4) are never in contact.
    for (size_t i = 80; i < 84; ++i)
      EXPECT_EQ(set.reason[i], static_cast<uint8_t>(GraspReason::kEmpty));
  }
  // Nothing of the checkpoints is left once an object is finished.
  EXPECT_FALSE(fs::exists(options.output_dir + "/.parts/box_000"));
  EXPECT_TRUE(fs::exists(options.output_dir + "/datagen_options.json"));
  // A second run finds everything done.
  const DatagenSummary again = RunDatagen(options);
  EXPECT_EQ(again.objects.written, 0);
  EXPECT_EQ(again.objects.already_done, 3);
}

TEST(RunDatagen, OneAndTwoThreadsGiveIdenticalFiles) {
  DatagenOptions one = SmallRun(::testing::TempDir() + "/datagen_t1");
  one.threads = 1;
  RunDatagen(one);
  DatagenOptions two = SmallRun(::testing::TempDir() + "/datagen_t2");
  two.threads = 2;
  two.chunk_size = 7;  // a different checkpoint layout too
  RunDatagen(two);
  for (const std::string& id : kIds) {
    EXPECT_EQ(ReadGraspFile(one.output_dir + "/" + id + ".h5").reason,
              ReadGraspFile(two.output_dir + "/" + id + ".h5").reason);
  }
  // The files differ only by chunk_size in the recorded options; equal settings give equal bytes.
  two.chunk_size = 25;
  two.output_dir = ::testing::TempDir() + "/datagen_t2b";
  fs::remove_all(two.output_dir);
  RunDatagen(two);
  for (const std::string& id : kIds)
    EXPECT_TRUE(Bytes(one.output_dir, id) == Bytes(two.output_dir, id)) << id;
}

TEST(RunDatagen, ThreeShardsMergedEqualOneRun) {
  const DatagenOptions whole = SmallRun(::testing::TempDir() + "/datagen_whole");
  RunDatagen(whole);
  const std::string sharded = ::testing::TempDir() + "/datagen_sharded";
  fs::remove_all(sharded);
  int written = 0;
  for (int k = 0; k < 3; ++k) {
    DatagenOptions shard = SmallRun(sharded + "_tmp");
    shard.output_dir = sharded;
    shard.shard = std::to_string(k) + "/3";
    const DatagenSummary summary = RunDatagen(shard);
    EXPECT_EQ(summary.objects.written, 1) << k;  // 3 objects dealt round-robin
    written += summary.objects.written;
  }
  EXPECT_EQ(written, 3);
  for (const std::string& id : kIds)
    EXPECT_TRUE(Bytes(whole.output_dir, id) == Bytes(sharded, id)) << id;
}

TEST(RunDatagen, KilledAndResumedEqualsUninterrupted) {
  const DatagenOptions whole = SmallRun(::testing::TempDir() + "/datagen_uninterrupted");
  RunDatagen(whole);
  DatagenOptions resumed = SmallRun(::testing::TempDir() + "/datagen_killed");
  resumed.threads = 1;
  // A child process runs datagen and is killed with SIGKILL once the first checkpoint exists.
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    RunDatagen(resumed);
    _exit(0);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  bool checkpointed = false;
  while (std::chrono::steady_clock::now() < deadline) {
    if (fs::exists(resumed.output_dir + "/.parts/box_000/chunk_0.h5")) {
      checkpointed = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(checkpointed);
  ASSERT_FALSE(fs::exists(resumed.output_dir + "/mug_000.h5"));  // it really was interrupted
  RunDatagen(resumed);
  for (const std::string& id : kIds)
    EXPECT_TRUE(Bytes(whole.output_dir, id) == Bytes(resumed.output_dir, id)) << id;
  // No temporary file survives the restart.
  for (const auto& entry : fs::recursive_directory_iterator(resumed.output_dir)) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp."), std::string::npos) << entry.path();
  }
}

}  // namespace
}  // namespace gf
