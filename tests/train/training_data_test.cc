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

#include <filesystem>
#include <set>

namespace gf {
namespace {
namespace fs = std::filesystem;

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

// A mined file with parent_index makes local sets: parent and children share the parent's index;
// the held-out plan leaves the mined grasps out, the local-set plan takes whole mixed sets.
TEST(LoadTrainingData, MinedParentsMakeLocalSets) {
  const std::string root = WriteDataset("local");
  GraspSet mined;
  for (const std::string id : {"box0", "box2"}) {
    const GraspSet parents = ReadGraspFile(root + "/grasps/" + id + ".h5");
    mined = GraspSet();
    // Parent 0 (positive) gets a positive and a negative child, parent 1 (negative) two negatives.
    for (const auto& [parent, label] :
         std::vector<std::pair<int, int>>{{0, 1}, {0, 0}, {1, 0}, {1, 0}}) {
      mined.T_obj_grasp.push_back(parents.T_obj_grasp[parent]);
      mined.object_in_gripper.push_back(label);
      mined.parent_index.push_back(parent);
      mined.source.push_back(static_cast<uint8_t>(GraspSource::kPerturbed));
    }
    WriteGraspFile(root + (id == "box0" ? "/mined/" : "/mined_heldout/") + id + ".h5", mined);
  }
  DataOptions options = Options(root);
  options.mined_dir = root + "/mined";
  options.heldout_mined_dir = root + "/mined_heldout";
  const TrainingData data = LoadTrainingData(options, nullptr);
  for (const TrainingObject& o : data.objects) {
    if (o.id != "box0" && o.id != "box2") {
      EXPECT_TRUE(o.local_set.empty()) << o.id;
      continue;
    }
    ASSERT_EQ(o.label.size(), 14u) << o.id;
    ASSERT_EQ(o.local_set.size(), 14u);
    EXPECT_EQ(o.local_set[0], 0);
    EXPECT_EQ(o.local_set[1], 1);
    EXPECT_EQ(o.local_set[2], -1);
    EXPECT_EQ(o.local_set[10], 0);
    EXPECT_EQ(o.local_set[13], 1);
    EXPECT_TRUE(o.IsMined(11));
    EXPECT_FALSE(o.IsMined(0));
  }
  // Held-out (test): box2's mined grasps are not in the balanced plan.
  for (const SampleRef& r : PlanEvaluation(data, "test", 0, 1))
    EXPECT_FALSE(data.objects[r.object].IsMined(r.grasp));
  EXPECT_EQ(PlanEvaluation(data, "test", 0, 1).size(), 20u);
  // Local sets of the test objects: box2's parent 0 (positive, with a positive and a negative
  // child) has both labels; parent 1 (a negative with two negative children) has not.
  const LocalSetPlan local = PlanLocalSets(data, "test", 0, 1);
  ASSERT_EQ(local.set_count, 1);
  ASSERT_EQ(local.refs.size(), 3u);
  for (const SampleRef& r : local.refs) {
    EXPECT_EQ(data.objects[r.object].id, "box2");
    EXPECT_EQ(data.objects[r.object].local_set[r.grasp], 0);
  }
  // A parent index outside the grasp file is named.
  mined.parent_index[0] = 99;
  WriteGraspFile(root + "/mined/box0.h5", mined);
  try {
    LoadTrainingData(options, nullptr);
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("parent_index"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("mined/box0.h5"), std::string::npos) << e.what();
  }
}

// On-policy files (gf-evaluate --training_output): parents are the file's own grasps; read for
// train objects only; their negatives form the on-policy pool of an epoch.
TEST(LoadTrainingData, OnPolicyGraspsMakeTheirOwnLocalSets) {
  const std::string root = WriteDataset("onpolicy");
  GraspSet on_policy;
  const GraspSet grasps = ReadGraspFile(root + "/grasps/box0.h5");
  // A Base grasp (stable) and two refinements of it (one lost), then a lone unstable Base grasp.
  for (const auto& [parent, label] :
       std::vector<std::pair<int, int>>{{0, 1}, {0, 1}, {0, 0}, {3, 0}}) {
    on_policy.T_obj_grasp.push_back(grasps.T_obj_grasp[0]);
    on_policy.object_in_gripper.push_back(label);
    on_policy.parent_index.push_back(parent);
    on_policy.source.push_back(static_cast<uint8_t>(GraspSource::kOnPolicy));
  }
  WriteGraspFile(root + "/onpolicy/box0.h5", on_policy);
  WriteGraspFile(root + "/onpolicy/box2.h5", on_policy);  // a test object: never read
  DataOptions options = Options(root);
  options.onpolicy_dir = root + "/onpolicy";
  const TrainingData data = LoadTrainingData(options, nullptr);
  for (const TrainingObject& o : data.objects) {
    if (o.id != "box0") {
      EXPECT_EQ(o.label.size(), 10u) << o.id;
      continue;
    }
    ASSERT_EQ(o.label.size(), 14u);
    ASSERT_EQ(o.local_set.size(), 14u);
    ASSERT_EQ(o.on_policy.size(), 14u);
    EXPECT_EQ(o.local_set[9], -1);
    EXPECT_EQ(o.local_set[10], 10);
    EXPECT_EQ(o.local_set[12], 10);
    EXPECT_EQ(o.local_set[13], 13);
    EXPECT_EQ(o.on_policy[9], 0);
    EXPECT_EQ(o.on_policy[12], 1);
    EXPECT_EQ(o.hard[12], 1);  // the flow's own failures are hard negatives
  }
  // With an on-policy share, single negatives come from box0's two on-policy negatives.
  EpochMix mix;
  mix.onpolicy_share = 0.5;
  int from_onpolicy = 0, negatives = 0;
  for (const SampleRef& r : PlanEpoch(data, mix, 0, 3, 0)) {
    const TrainingObject& o = data.objects[r.object];
    if (o.label[r.grasp]) continue;
    ++negatives;
    from_onpolicy += !o.on_policy.empty() && o.on_policy[r.grasp];
  }
  EXPECT_EQ(from_onpolicy, std::lround(0.5 * negatives));
  // A folder holding no train object's file is an error, not a run without on-policy data.
  options.onpolicy_dir = root + "/grasps_missing";
  EXPECT_THROW(LoadTrainingData(options, nullptr), InputError);
  fs::remove(root + "/onpolicy/box0.h5");
  options.onpolicy_dir = root + "/onpolicy";  // only the test object's file is left
  EXPECT_THROW(LoadTrainingData(options, nullptr), InputError);
}

// Ranking pairs: a positive then a negative of the same local set, adjacent, sharing their cloud;
// the plan keeps its size and balance.
TEST(PlanEpoch, RankingPairsComeFromOneLocalSet) {
  TrainingData data = testing::SyntheticData(3, 0, 20, 32);
  testing::AddLocalSets(&data, 6, 3);
  const std::vector<SampleRef> single = PlanEpoch(data, {0.3}, 0, 5, 0);
  const std::vector<SampleRef> paired = PlanEpoch(data, {0.3, 0.5}, 0, 5, 0);
  ASSERT_EQ(paired.size(), single.size());
  int pairs = 0, positives = 0, single_negatives = 0, single_hard = 0;
  for (size_t i = 0; i < paired.size(); ++i) {
    const TrainingObject& o = data.objects[paired[i].object];
    positives += o.label[paired[i].grasp];
    const bool second = i > 0 && paired[i - 1].pair_next;
    if (!paired[i].pair_next && !second && !o.label[paired[i].grasp]) {
      ++single_negatives;
      single_hard += o.hard[paired[i].grasp];
    }
    if (!paired[i].pair_next) continue;
    ASSERT_LT(i + 1, paired.size());
    const SampleRef& next = paired[i + 1];
    EXPECT_EQ(next.object, paired[i].object);
    EXPECT_EQ(o.local_set[next.grasp], o.local_set[paired[i].grasp]);
    EXPECT_EQ(o.label[paired[i].grasp], 1);
    EXPECT_EQ(o.label[next.grasp], 0);
    EXPECT_EQ(next.pair_next, 0);
    ++pairs;
  }
  EXPECT_EQ(2 * positives, static_cast<int>(paired.size()));
  EXPECT_NEAR(2.0 * pairs / paired.size(), 0.5, 0.01);
  // The single negatives left keep the hard share.
  EXPECT_NEAR(single_negatives, pairs, 1);
  EXPECT_EQ(single_hard, std::lround(0.3 * single_negatives));
  for (const SampleRef& r : single) EXPECT_EQ(r.pair_next, 0);
  // The two grasps of a pair see the same cloud: identical object points.
  SampleOptions sample_options;
  sample_options.cloud_points = 16;
  sample_options.augmentation.enabled = true;
  sample_options.control_points = std::vector<Eigen::Vector3d>(2, Eigen::Vector3d(0, 0, 0.1));
  size_t first = 0;
  while (!paired[first].pair_next) ++first;
  SampleBatch batch;
  BuildSamples(data, paired.data() + first, 3, sample_options, 1, 2, first, 1, &batch);
  const std::vector<float> a(batch.xyz.begin(), batch.xyz.begin() + 16 * 3);
  const std::vector<float> b(batch.xyz.begin() + 18 * 3, batch.xyz.begin() + 34 * 3);
  EXPECT_EQ(a, b);
}

TEST(PlanEpoch, BalancedWithTheHardShareAndKeyedByEpoch) {
  const TrainingData data = testing::SyntheticData(4, 1, 50, 32);
  const std::vector<SampleRef> plan = PlanEpoch(data, {0.5}, 0, 9, 0);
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
  EXPECT_TRUE(same(plan, PlanEpoch(data, {0.5}, 0, 9, 0)));
  EXPECT_FALSE(same(plan, PlanEpoch(data, {0.5}, 0, 9, 1)));
  EXPECT_EQ(PlanEpoch(data, {0.5}, 100, 9, 0).size(), 100u);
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
