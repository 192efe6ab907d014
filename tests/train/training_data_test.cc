// Loading objects, grasps and observations from files; epoch plans.
#include "train/training_data.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/grasp_file.h"
#include "core/manifest.h"
#include "core/observation_file.h"
#include "core/rng.h"

#include "synthetic_data.h"
#include <gtest/gtest.h>
#include <unistd.h>

#include <set>

namespace gf {
namespace {

// A manifest with 2 categories × 3 objects (one test object each), grasp and observation files.
std::string WriteDataset(const std::string& name) {
  const std::string root =
      ::testing::TempDir() + "/gf_train_data_" + std::to_string(getpid()) + "_" + name;
  ObjectManifest manifest;
  for (const std::string category : {"box", "mug"}) {
    for (int i = 0; i < 3; ++i) {
      ObjectRecord r;
      r.id = category + std::to_string(i);
      r.category = category;
      r.mesh = "meshes/" + r.id + ".ply";
      r.split = i == 2 ? "test" : "train";
      manifest.Upsert(r);
      const TrainingObject o = testing::SyntheticObject(r.id, r.split, 5, 40, 1);
      GraspSet grasps;
      grasps.T_obj_grasp = o.T_obj_grasp;
      for (size_t g = 0; g < o.label.size(); ++g) {
        grasps.object_in_gripper.push_back(o.label[g]);
        // Negatives alternate between a lost trial (hard) and a collision (easy).
        grasps.reason.push_back(static_cast<uint8_t>(
            o.label[g] ? GraspReason::kHeld
                       : (g % 4 == 1 ? GraspReason::kLostWhileShaking : GraspReason::kCollision)));
      }
      WriteGraspFile(root + "/grasps/" + r.id + ".h5", grasps);
      ObservationSet obs;
      obs.object_id = r.id;
      for (const auto& cloud : o.clouds) {
        ObservedCloud c;
        c.points_obj = cloud;
        c.part_labels.assign(cloud.size(), -1);
        c.T_obj_camera = {Eigen::Matrix4d::Identity()};
        obs.clouds.push_back(c);
      }
      WriteObservationFile(root + "/observations/" + r.id + ".h5", obs);
    }
  }
  CreateDirectories(root + "/objects");
  WriteManifest(root + "/objects/manifest.json", manifest);
  return root;
}

DataOptions Options(const std::string& root) {
  DataOptions o;
  o.objects_dir = root + "/objects";
  o.grasps_dir = root + "/grasps";
  o.observations_dir = root + "/observations";
  return o;
}

TEST(LoadTrainingData, SplitsByObjectAndMarksHardNegatives) {
  const std::string root = WriteDataset("split");
  std::vector<std::string> skipped;
  const TrainingData data = LoadTrainingData(Options(root), &skipped);
  EXPECT_TRUE(skipped.empty());
  EXPECT_EQ(data.ObjectCount("train"), 4);
  EXPECT_EQ(data.ObjectCount("test"), 2);
  EXPECT_EQ(data.Count("train", 1), 20);
  EXPECT_EQ(data.Count("train", 0), 20);
  for (const TrainingObject& o : data.objects) {
    EXPECT_EQ(o.clouds.size(), 3u);
    for (size_t g = 0; g < o.label.size(); ++g) EXPECT_EQ(o.hard[g], !o.label[g] && g % 4 == 1);
  }
  // Validation: one train object per category held out, test objects not even read.
  DataOptions validation = Options(root);
  validation.eval_split = "validation";
  const TrainingData v = LoadTrainingData(validation, nullptr);
  EXPECT_EQ(v.ObjectCount("train"), 2);
  EXPECT_EQ(v.ObjectCount("validation"), 2);
  EXPECT_EQ(v.ObjectCount("test"), 0);
  std::set<std::string> categories;
  for (const TrainingObject& o : v.objects)
    if (o.role == "validation") categories.insert(o.category);
  EXPECT_EQ(categories.size(), 2u);
}

TEST(LoadTrainingData, MissingAndBrokenFiles) {
  const std::string root = WriteDataset("broken");
  std::remove((root + "/observations/box0.h5").c_str());
  std::vector<std::string> skipped;
  const TrainingData data = LoadTrainingData(Options(root), &skipped);
  ASSERT_EQ(skipped.size(), 1u);
  EXPECT_NE(skipped[0].find("box0"), std::string::npos);
  EXPECT_EQ(data.objects.size(), 5u);
  WriteFileAtomically(root + "/grasps/box1.h5", "not hdf5");
  try {
    LoadTrainingData(Options(root), nullptr);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("box1.h5"), std::string::npos) << e.what();
  }
  DataOptions no_manifest = Options(root);
  no_manifest.objects_dir = root + "/nothing";
  EXPECT_THROW(LoadTrainingData(no_manifest, nullptr), InputError);
}

// ACRONYM's files carry transforms and object_in_gripper only (no reason/source): all negatives
// count as easy, and mined files add grasps to train objects only.
TEST(LoadTrainingData, AcronymStyleFilesAndMinedGrasps) {
  const std::string root = WriteDataset("acronym");
  const TrainingObject o = testing::SyntheticObject("box0", "train", 5, 40, 1);
  GraspSet acronym;
  acronym.T_obj_grasp = o.T_obj_grasp;
  for (uint8_t label : o.label) acronym.object_in_gripper.push_back(label);
  WriteGraspFile(root + "/grasps/box0.h5", acronym);
  GraspSet mined = acronym;
  mined.source.assign(mined.size(), static_cast<uint8_t>(GraspSource::kPerturbed));
  WriteGraspFile(root + "/mined/box0.h5", mined);
  WriteGraspFile(root + "/mined/box2.h5", mined);  // a test object: never used
  DataOptions options = Options(root);
  options.mined_dir = root + "/mined";
  const TrainingData data = LoadTrainingData(options, nullptr);
  for (const TrainingObject& object : data.objects) {
    if (object.id == "box0") {
      ASSERT_EQ(object.label.size(), 20u);
      for (size_t g = 0; g < 10; ++g) EXPECT_EQ(object.hard[g], 0);                  // ACRONYM part
      for (size_t g = 10; g < 20; ++g) EXPECT_EQ(object.hard[g], !object.label[g]);  // mined
    }
    if (object.id == "box2") {
      EXPECT_EQ(object.label.size(), 10u);
    }
  }
}

TEST(PlanEpoch, BalancedWithTheHardShareAndKeyedByEpoch) {
  const TrainingData data = testing::SyntheticData(4, 1, 50, 32);
  const std::vector<SampleRef> plan = PlanEpoch(data, 0.5, 0, 9, 0);
  ASSERT_EQ(plan.size(), 400u);
  int positives = 0, hard = 0;
  for (const SampleRef& r : plan) {
    const TrainingObject& o = data.objects[r.object];
    EXPECT_EQ(o.role, "train");
    positives += o.label[r.grasp];
    hard += o.hard[r.grasp];
  }
  EXPECT_EQ(positives, 200);
  EXPECT_EQ(hard, 100);
  auto same = [](const std::vector<SampleRef>& a, const std::vector<SampleRef>& b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](auto x, auto y) {
             return x.object == y.object && x.grasp == y.grasp;
           });
  };
  EXPECT_TRUE(same(plan, PlanEpoch(data, 0.5, 0, 9, 0)));
  EXPECT_FALSE(same(plan, PlanEpoch(data, 0.5, 0, 9, 1)));
  EXPECT_EQ(PlanEpoch(data, 0.5, 100, 9, 0).size(), 100u);
}

TEST(BuildSamples, CentredInputsAndDeterministic) {
  const TrainingData data = testing::SyntheticData(1, 0, 4, 100);
  SampleOptions options;
  options.cloud_points = 64;
  options.augmentation.enabled = true;
  options.control_points = std::vector<Eigen::Vector3d>(6, Eigen::Vector3d(0, 0, 0.1034));
  const std::vector<SampleRef> refs = {{0, 0}, {0, 1}, {0, 2}};
  SampleBatch a, b;
  BuildSamples(data, refs.data(), 3, options, 1, 2, 0, 1, &a);
  BuildSamples(data, refs.data(), 3, options, 1, 2, 0, 2, &b);
  EXPECT_EQ(a.xyz, b.xyz);
  EXPECT_EQ(a.points, 70);
  for (int s = 0; s < 3; ++s) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int p = 0; p < 64; ++p)
      for (int k = 0; k < 3; ++k) mean[k] += a.xyz[(s * 70 + p) * 3 + k] / 64.0;
    EXPECT_LT(mean.norm(), 1e-5);
    EXPECT_EQ(a.features[s * 70], 1.0f);
    EXPECT_EQ(a.features[s * 70 + 69], 0.0f);
    // Control point at the pad centre = the (centred) grasp's pad centre: for positives, near the
    // object's centre; the translation target is the grasp origin in the same frame.
    Eigen::Matrix3f R;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R(r, c) = a.rotation[s * 9 + 3 * r + c];
    const Eigen::Vector3f t(
        a.translation[s * 3], a.translation[s * 3 + 1], a.translation[s * 3 + 2]);
    const Eigen::Vector3f pad = R * Eigen::Vector3f(0, 0, 0.1034f) + t;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(pad[k], a.xyz[(s * 70 + 69) * 3 + k], 1e-5);
    EXPECT_NEAR((R.transpose() * R - Eigen::Matrix3f::Identity()).norm(), 0.0, 1e-5);
  }
  // Another stream gives other samples (augmentation, subset).
  BuildSamples(data, refs.data(), 3, options, 1, 3, 0, 1, &b);
  EXPECT_NE(a.xyz, b.xyz);
}

}  // namespace
}  // namespace gf
