#include "core/file_utils.h"
#include "core/manifest.h"
#include "core/mesh_io.h"
#include "datasets/object_set.h"
#include "datasets/procedural.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace gf {
namespace {
namespace fs = std::filesystem;

std::string FreshDir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/generate_test_" + name;
  fs::remove_all(dir);
  return dir;
}

TEST(RunGenerateObjects, WritesEveryCategoryWithLabelsAndSplits) {
  GenerateObjectsOptions options;
  options.output_dir = FreshDir("all");
  options.objects_per_category = 2;
  const ObjectSetSummary summary = RunGenerateObjects(options);
  EXPECT_TRUE(summary.failed.empty());
  const ObjectManifest manifest = ReadManifest(summary.manifest_path);
  ASSERT_EQ(manifest.objects.size(), 20u);
  std::map<std::string, int> test_per_category;
  for (const ObjectRecord& r : manifest.objects) {
    EXPECT_TRUE(r.watertight) << r.id;
    EXPECT_GT(r.volume, 0.0) << r.id;
    EXPECT_EQ(r.parts, CategoryPartNames(ParseObjectCategory(r.category))) << r.id;
    test_per_category[r.category] += r.split == "test";
    const TriangleMesh mesh = ReadObjectPly(options.output_dir + "/" + r.mesh);
    EXPECT_EQ(mesh.part_names, r.parts);
  }
  EXPECT_EQ(test_per_category.size(), 10u);  // the paper's categories; composite only when asked
  for (const auto& [category, n] : test_per_category) EXPECT_EQ(n, 1) << category;
}

TEST(RunGenerateObjects, PartDensitiesOnlyWhenAskedAndOnlyForMixedMaterials) {
  GenerateObjectsOptions options;
  options.output_dir = FreshDir("densities");
  options.categories = {"hammer", "scissors", "mug"};
  options.objects_per_category = 1;
  RunGenerateObjects(options);
  for (const ObjectRecord& r : ReadManifest(options.output_dir + "/manifest.json").objects) {
    EXPECT_TRUE(r.part_densities.empty()) << r.id;
  }
  options.part_densities = true;
  RunGenerateObjects(options);
  for (const ObjectRecord& r : ReadManifest(options.output_dir + "/manifest.json").objects) {
    EXPECT_EQ(r.part_densities, CategoryPartDensities(ParseObjectCategory(r.category))) << r.id;
    EXPECT_EQ(r.part_densities.empty(), r.category == "mug") << r.id;
  }
  EXPECT_EQ(CategoryPartDensities(ObjectCategory::kHammer), (std::vector<double>{7850.0, 700.0}));
}

TEST(RunGenerateObjects, SameSeedSameBytesForAnyThreadCount) {
  GenerateObjectsOptions options;
  options.categories = {"mug", "scissors", "pan", "composite"};
  options.objects_per_category = 2;
  options.seed = 11;
  options.threads = 1;
  options.output_dir = FreshDir("one_thread");
  RunGenerateObjects(options);
  const std::string first = options.output_dir;
  options.threads = 2;
  options.output_dir = FreshDir("two_threads");
  RunGenerateObjects(options);
  for (const std::string id : {"mug_000", "mug_001", "scissors_001", "pan_000", "composite_001"}) {
    EXPECT_EQ(ReadFileToString(first + "/meshes/" + id + ".ply"),
              ReadFileToString(options.output_dir + "/meshes/" + id + ".ply"))
        << id;
  }
  EXPECT_EQ(ReadFileToString(first + "/manifest.json"),
            ReadFileToString(options.output_dir + "/manifest.json"));
  options.seed = 12;
  options.output_dir = FreshDir("other_seed");
  RunGenerateObjects(options);
  EXPECT_NE(ReadFileToString(first + "/meshes/mug_000.ply"),
            ReadFileToString(options.output_dir + "/meshes/mug_000.ply"));
}

TEST(RunGenerateObjects, GrowingASetKeepsExistingSplits) {
  GenerateObjectsOptions options;
  options.categories = {"box"};
  options.objects_per_category = 3;
  options.output_dir = FreshDir("grow");
  RunGenerateObjects(options);
  const ObjectManifest before = ReadManifest(options.output_dir + "/manifest.json");
  options.objects_per_category = 10;
  RunGenerateObjects(options);
  const ObjectManifest after = ReadManifest(options.output_dir + "/manifest.json");
  ASSERT_EQ(after.objects.size(), 10u);
  for (const ObjectRecord& r : before.objects) EXPECT_EQ(after.Find(r.id)->split, r.split);
  int test = 0;
  for (const ObjectRecord& r : after.objects) test += r.split == "test";
  EXPECT_EQ(test, 2);
}

TEST(RunGenerateObjects, AnExplicitSplitPutsEveryObjectOfTheRunThere) {
  GenerateObjectsOptions options;
  options.categories = {"box"};
  options.objects_per_category = 4;
  options.output_dir = FreshDir("forced_split");
  options.defaults.split = "test";
  RunGenerateObjects(options);
  options.categories = {"cylinder"};
  options.defaults.split = "train";
  RunGenerateObjects(options);
  const ObjectManifest manifest = ReadManifest(options.output_dir + "/manifest.json");
  ASSERT_EQ(manifest.objects.size(), 8u);
  for (const ObjectRecord& r : manifest.objects) {
    EXPECT_EQ(r.split, r.category == "box" ? "test" : "train") << r.id;
  }
  options.defaults.split = "validation";
  EXPECT_THROW(RunGenerateObjects(options), std::invalid_argument);
}

TEST(RunGenerateObjects, RejectsUnknownCategory) {
  GenerateObjectsOptions options;
  options.categories = {"teapot"};
  EXPECT_THROW(RunGenerateObjects(options), std::invalid_argument);
}

}  // namespace
}  // namespace gf
