#include "core/object_batch.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/options.h"
#include "core/progress.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace gf {
namespace {
namespace fs = std::filesystem;

// A manifest of five objects in `dir` (no meshes: the driver never opens them).
std::string FiveObjects(const std::string& name) {
  const std::string dir =
      ::testing::TempDir() + "/object_batch_" + name + "_" + std::to_string(getpid());
  fs::remove_all(dir);
  fs::create_directories(dir);
  ObjectManifest manifest;
  for (int i = 0; i < 5; ++i) {
    ObjectRecord r;
    r.id = "box_00" + std::to_string(i);
    r.category = "box";
    r.mesh = "meshes/" + r.id + ".ply";
    r.split = i % 2 == 0 ? "train" : "test";
    manifest.Upsert(r);
  }
  WriteManifest(dir + "/manifest.json", manifest);
  return dir;
}

std::vector<std::string> Ids(const std::vector<const ObjectRecord*>& records) {
  std::vector<std::string> ids;
  for (const ObjectRecord* r : records) ids.push_back(r->id);
  return ids;
}

TEST(ShardSpec, ParsesAndRejects) {
  const ShardSpec s = ShardSpec::Parse("2/5");
  EXPECT_EQ(s.index, 2);
  EXPECT_EQ(s.count, 5);
  EXPECT_TRUE(s.Owns(7));
  EXPECT_FALSE(s.Owns(8));
  EXPECT_THROW(ShardSpec::Parse("5/5"), OptionError);
  EXPECT_THROW(ShardSpec::Parse("1-4"), OptionError);
  setenv("SLURM_ARRAY_TASK_ID", "4", 1);
  setenv("SLURM_ARRAY_TASK_COUNT", "4", 1);
  setenv("SLURM_ARRAY_TASK_MIN", "1", 1);
  const ShardSpec slurm = ShardSpec::Parse("");
  EXPECT_EQ(slurm.index, 3);
  EXPECT_EQ(slurm.count, 4);
  unsetenv("SLURM_ARRAY_TASK_ID");
  unsetenv("SLURM_ARRAY_TASK_COUNT");
  unsetenv("SLURM_ARRAY_TASK_MIN");
  EXPECT_EQ(ShardSpec::Parse("").count, 1);
}

TEST(SelectObjects, FiltersByIdSplitAndShardOverTheWholeManifest) {
  const std::string dir = FiveObjects("select");
  const ObjectManifest manifest = ReadManifest(dir + "/manifest.json");
  EXPECT_EQ(Ids(SelectObjects(manifest, {}, "train", ShardSpec{}, dir)),
            (std::vector<std::string>{"box_000", "box_002", "box_004"}));
  // The deal is by index in the manifest, so the split never moves an object to another shard.
  EXPECT_EQ(Ids(SelectObjects(manifest, {}, "train", ShardSpec::Parse("1/2"), dir)),
            (std::vector<std::string>{}));
  EXPECT_EQ(Ids(SelectObjects(manifest, {}, "", ShardSpec::Parse("1/2"), dir)),
            (std::vector<std::string>{"box_001", "box_003"}));
  // The validation split: one of the three train boxes (the category keeps two to train on),
  // the one ValidationObjectIds names, which is what gf-train --eval_split validation holds out.
  const std::vector<std::string> validation = ValidationObjectIds(manifest, 1);
  ASSERT_EQ(validation.size(), 1u);
  EXPECT_EQ(Ids(SelectObjects(manifest, {}, "validation", ShardSpec{}, dir)), validation);
  EXPECT_EQ(ValidationObjectIds(manifest, 5).size(), 2u);
  EXPECT_EQ(manifest.Find(validation[0])->split, "train");
  EXPECT_EQ(Ids(SelectObjects(manifest, {"box_003", "box_000"}, "", ShardSpec{}, dir)),
            (std::vector<std::string>{"box_000", "box_003"}));
  for (const char* split : {"", "train", "test", "validation"}) EXPECT_TRUE(IsObjectSplit(split));
  for (const char* split : {"Test", "val", "all", " train"}) {
    EXPECT_FALSE(IsObjectSplit(split)) << split;
    EXPECT_THROW(SelectObjects(manifest, {}, split, ShardSpec{}, dir), OptionError) << split;
  }
  try {
    SelectObjects(manifest, {"mug_000"}, "", ShardSpec{}, dir);
    FAIL() << "an unknown id was accepted";
  } catch (const OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("'mug_000' is not in " + dir + "/manifest.json"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

TEST(ObjectBatch, ResumesIsolatesFailuresSkipsAndWritesTheOptions) {
  const std::string dir = FiveObjects("run");
  ObjectBatchSpec spec;
  spec.stage = "teststage";
  spec.objects_dir = dir;
  spec.output_dir = dir + "/out";
  spec.options_json = "{\"seed\": 3}";
  {
    // An earlier run finished box_001.
    fs::create_directories(spec.output_dir);
    std::ofstream(spec.output_dir + "/box_001.h5") << "done";
  }
  const ObjectBatch batch(spec);
  EXPECT_EQ(batch.selected().size(), 5u);
  EXPECT_EQ(batch.already_done(), 1);
  EXPECT_EQ(Ids(batch.todo()),
            (std::vector<std::string>{"box_000", "box_002", "box_003", "box_004"}));
  EXPECT_EQ(batch.OutputPath(*batch.todo()[0]), spec.output_dir + "/box_000.h5");
  std::ifstream options(spec.output_dir + "/teststage_options.json");
  std::string text((std::istreambuf_iterator<char>(options)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, spec.options_json);

  std::vector<std::string> visited;
  ProgressBar progress("test", 4, false);
  const ObjectBatchReport report = batch.Run(
      [&](const ObjectRecord& r) {
        visited.push_back(r.id);
        if (r.id == "box_002") throw InputError("box_002.ply: broken on purpose");
        progress.Advance();
      },
      &progress,
      [](const ObjectRecord& r) { return r.id == "box_004" ? std::string("not mine") : ""; });
  // The failure stops only its own object; the skipped one is never run.
  EXPECT_EQ(visited, (std::vector<std::string>{"box_000", "box_002", "box_003"}));
  EXPECT_EQ(report.written, 2);
  EXPECT_EQ(report.already_done, 1);
  ASSERT_EQ(report.failed.size(), 1u);
  EXPECT_EQ(report.failed[0].first, "box_002");
  EXPECT_EQ(report.failed[0].second, "box_002.ply: broken on purpose");
  ASSERT_EQ(report.skipped.size(), 1u);
  EXPECT_EQ(report.skipped[0], std::make_pair(std::string("box_004"), std::string("not mine")));
  EXPECT_FALSE(report.ok());
  EXPECT_GE(batch.Seconds(), 0.0);
  fs::remove_all(dir);
}

TEST(ObjectBatch, WithoutResumeRunsEverySelectedObject) {
  const std::string dir = FiveObjects("noresume");
  ObjectBatchSpec spec;
  spec.stage = "teststage";
  spec.objects_dir = dir;
  spec.split = "test";
  spec.output_dir = dir + "/out";
  spec.resume = false;
  fs::create_directories(spec.output_dir);
  std::ofstream(spec.output_dir + "/box_001.h5") << "old";
  const ObjectBatch batch(spec);
  EXPECT_EQ(Ids(batch.todo()), (std::vector<std::string>{"box_001", "box_003"}));
  EXPECT_EQ(batch.already_done(), 0);
  // No options JSON given: none written.
  EXPECT_FALSE(FileExists(spec.output_dir + "/teststage_options.json"));
  const ObjectBatchReport report = batch.Run([](const ObjectRecord&) {});
  EXPECT_EQ(report.written, 2);
  EXPECT_TRUE(report.ok());
  fs::remove_all(dir);
}

TEST(ObjectBatch, AMissingManifestIsNamedAndNothingIsWritten) {
  const std::string dir =
      ::testing::TempDir() + "/object_batch_missing_" + std::to_string(getpid());
  fs::remove_all(dir);
  ObjectBatchSpec spec;
  spec.stage = "teststage";
  spec.objects_dir = dir;
  spec.output_dir = dir + "/out";
  spec.options_json = "{}";
  try {
    const ObjectBatch batch(spec);
    FAIL() << "no manifest was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(dir + "/manifest.json"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(spec.output_dir));
}

}  // namespace
}  // namespace gf
