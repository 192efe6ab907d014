#include "core/manifest.h"

#include "core/json_utils.h"

#include "common/mutations.h"
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace gf {
namespace {

ObjectRecord Record(const std::string& id, const std::string& category) {
  ObjectRecord r;
  r.id = id;
  r.category = category;
  r.source = "procedural:" + category;
  r.mesh = "meshes/" + id + ".ply";
  r.parts = {"body"};
  r.volume = 1e-4;
  r.extent = Eigen::Vector3d(0.1, 0.05, 0.02);
  r.watertight = true;
  r.split = "train";
  return r;
}

TEST(Manifest, WriteReadRoundTripSortedById) {
  const std::string dir = ::testing::TempDir() + "/manifest_test";
  std::filesystem::create_directories(dir);
  ObjectManifest manifest;
  manifest.Upsert(Record("mug_001", "mug"));
  manifest.Upsert(Record("box_000", "box"));
  manifest.Upsert(Record("mug_000", "mug"));
  ObjectRecord replaced = Record("box_000", "box");
  replaced.mass = 0.5;
  manifest.Upsert(replaced);
  ASSERT_EQ(manifest.objects.size(), 3u);
  EXPECT_EQ(manifest.objects[0].id, "box_000");
  EXPECT_DOUBLE_EQ(manifest.objects[0].mass, 0.5);
  EXPECT_EQ(manifest.objects[2].id, "mug_001");
  const std::string path = dir + "/manifest.json";
  WriteManifest(path, manifest);
  const ObjectManifest back = ReadManifest(path);
  ASSERT_EQ(back.objects.size(), 3u);
  EXPECT_EQ(back.objects[1].id, "mug_000");
  EXPECT_EQ(back.objects[1].extent, manifest.objects[1].extent);
  EXPECT_EQ(back.objects[1].parts, manifest.objects[1].parts);
  EXPECT_TRUE(back.objects[1].watertight);
}

TEST(Manifest, BadFieldsAreNamed) {
  const std::string dir = ::testing::TempDir() + "/manifest_bad";
  std::filesystem::create_directories(dir);
  ObjectManifest manifest;
  manifest.Upsert(Record("mug_000", "mug"));
  const std::string path = dir + "/manifest.json";
  WriteManifest(path, manifest);
  nlohmann::json json = ReadJsonFile(path);
  json["objects"][0]["mass"] = -1;
  std::ofstream(path) << json.dump();
  try {
    ReadManifest(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("objects[0].mass"), std::string::npos) << e.what();
  }
  json["objects"][0]["mass"] = 0.2;
  json["objects"][0]["split"] = "validation";
  std::ofstream(path) << json.dump();
  EXPECT_THROW(ReadManifest(path), InputError);
  json["objects"][0]["split"] = "test";
  json["objects"].push_back(json["objects"][0]);
  std::ofstream(path) << json.dump();
  EXPECT_THROW(ReadManifest(path), InputError);  // duplicate id
}

TEST(Manifest, PartDensitiesRoundTripAndAreCheckedAgainstTheParts) {
  const std::string dir = ::testing::TempDir() + "/manifest_densities";
  std::filesystem::create_directories(dir);
  ObjectManifest manifest;
  ObjectRecord hammer = Record("hammer_000", "hammer");
  hammer.parts = {"head", "handle"};
  hammer.part_densities = {7850.0, 700.0};
  manifest.Upsert(hammer);
  manifest.Upsert(Record("mug_000", "mug"));
  const std::string path = dir + "/manifest.json";
  WriteManifest(path, manifest);
  EXPECT_EQ(ReadManifest(path).objects[0].part_densities, hammer.part_densities);
  EXPECT_TRUE(ReadManifest(path).objects[1].part_densities.empty());
  nlohmann::json json = ReadJsonFile(path);
  // Uniform objects carry no key, so their records read as before.
  EXPECT_FALSE(json["objects"][1].contains("part_densities"));
  for (const nlohmann::json& bad : {nlohmann::json::array({7850.0}),
                                    nlohmann::json::array({7850.0, 0.0}),
                                    nlohmann::json::array({7850.0, "wood"})}) {
    json["objects"][0]["part_densities"] = bad;
    std::ofstream(path) << json.dump();
    try {
      ReadManifest(path);
      FAIL() << bad.dump();
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("objects[0].part_densities"), std::string::npos)
          << e.what();
    }
  }
}

TEST(Manifest, SanitizeIds) {
  EXPECT_EQ(SanitizeObjectId("My Mug (2).OBJ"), "my_mug_2_obj");
  EXPECT_TRUE(IsValidObjectId(SanitizeObjectId("Äpfel & Birnen")));
  EXPECT_FALSE(IsValidObjectId("Bad Id"));
}

TEST(Manifest, SplitsAreDeterministicPerCategoryAndOrderFree) {
  ObjectManifest a, b;
  std::vector<ObjectRecord> records;
  for (const std::string category : {"mug", "box", "fork"}) {
    for (int i = 0; i < 5; ++i)
      records.push_back(Record(category + "_00" + std::to_string(i), category));
  }
  for (auto& r : records) r.split = "";
  for (const auto& r : records) a.Upsert(r);
  for (auto it = records.rbegin(); it != records.rend(); ++it) b.Upsert(*it);
  AssignSplits(0.2, 3, &a);
  AssignSplits(0.2, 3, &b);
  int test_per_category[3] = {0, 0, 0};
  for (size_t i = 0; i < a.objects.size(); ++i) {
    EXPECT_EQ(a.objects[i].split, b.objects[i].split);
    const std::string& c = a.objects[i].category;
    test_per_category[c == "mug" ? 0 : c == "box" ? 1 : 2] += a.objects[i].split == "test";
  }
  for (int n : test_per_category) EXPECT_EQ(n, 1);
  // Adding objects later keeps every existing assignment.
  const ObjectManifest before = a;
  for (int i = 5; i < 10; ++i) {
    ObjectRecord r = Record("mug_00" + std::to_string(i), "mug");
    r.split = "";
    a.Upsert(r);
  }
  AssignSplits(0.2, 3, &a);
  int mug_test = 0;
  for (const auto& r : a.objects) {
    const ObjectRecord* old = before.Find(r.id);
    if (old != nullptr) {
      EXPECT_EQ(old->split, r.split);
    }
    mug_test += r.category == "mug" && r.split == "test";
  }
  EXPECT_EQ(mug_test, 2);
}

// Mutated manifests (issue 19): a manifest or an error naming the file, never a crash.
TEST(Manifest, MutatedFilesEndInAManifestOrAClearError) {
  const std::string dir = ::testing::TempDir() + "/manifest_mutations";
  std::filesystem::create_directories(dir);
  ObjectManifest manifest;
  manifest.Upsert(Record("mug_000", "mug"));
  manifest.Upsert(Record("box_000", "box"));
  WriteManifest(dir + "/seed.json", manifest);
  const testing::MutationTally tally = testing::RunMutations(
      dir + "/seed.json", dir + "/manifest.json", 300, [](const std::string& p) {
        ReadManifest(p);
      });
  EXPECT_GT(tally.refused, 100);
}

}  // namespace
}  // namespace gf
