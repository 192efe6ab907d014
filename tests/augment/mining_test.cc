#include "augment/mining.h"

#include "core/file_utils.h"
#include "core/grasp_file.h"
#include "core/rng.h"
#include "core/transform.h"
#include "datagen/grasp_labeler.h"
#include "datasets/object_set.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

namespace gf {
namespace {
namespace fs = std::filesystem;

// A box and a cylinder with labelled grasps (by `votes` trials each), made once per test process.
std::string MakeLabelled(int votes) {
  const std::string d = ::testing::TempDir() + "/mining_test_" + std::to_string(getpid()) +
                        "_votes" + std::to_string(votes);
  fs::remove_all(d);
  GenerateObjectsOptions objects;
  objects.output_dir = d + "/objects";
  objects.categories = {"box", "cylinder"};
  objects.objects_per_category = 1;
  objects.seed = 5;
  RunGenerateObjects(objects);
  DatagenOptions datagen;
  datagen.objects_dir = d + "/objects";
  datagen.output_dir = d + "/grasps";
  datagen.seed = 2;
  datagen.candidates.antipodal_per_object = 120;
  datagen.candidates.random_per_object = 20;
  datagen.candidates.far_per_object = 2;
  datagen.progress = false;
  datagen.votes.votes = votes;
  RunDatagen(datagen);
  return d;
}

const std::string& Labelled() {
  static const std::string dir = MakeLabelled(1);
  return dir;
}

MiningOptions SmallMining(const std::string& out, int threads = 0) {
  MiningOptions options;
  options.objects_dir = Labelled() + "/objects";
  options.grasps_dir = Labelled() + "/grasps";
  options.output_dir = Labelled() + "/" + out;
  fs::remove_all(options.output_dir);
  options.max_parents = 6;
  options.positive_per_grasp = 4;
  options.negative_per_grasp = 3;
  options.chunk_size = 10;
  options.threads = threads;
  options.progress = false;
  return options;
}

const std::vector<std::string> kIds = {"box_000", "cylinder_000"};

TEST(Perturbation, StaysInRangeAndActsInTheGraspFrame) {
  PerturbationRange range{{0.01, 0.02, 0.03}, {0.1, 0.2, 0.3}};
  Rng rng(1);
  for (int i = 0; i < 200; ++i) {
    const std::array<double, 6> p = DrawPerturbation(range, rng);
    for (int k = 0; k < 3; ++k) {
      EXPECT_LE(std::abs(p[k]), range.translation[k]);
      EXPECT_LE(std::abs(p[3 + k]), range.rpy[k]);
    }
  }
  // A pure approach offset moves the grasp along its own z axis, wherever it points.
  const Eigen::Matrix4d T_obj_parent =
      MakeTransform(RpyToRotation(Eigen::Vector3d(0.3, -1.0, 2.0)), Eigen::Vector3d(0.1, 0, 0));
  const Eigen::Matrix4d moved = ApplyPerturbation(T_obj_parent, {0, 0, 0.02, 0, 0, 0});
  const Eigen::Vector3d step = moved.topRightCorner<3, 1>() - T_obj_parent.topRightCorner<3, 1>();
  EXPECT_TRUE(step.isApprox(0.02 * T_obj_parent.block<3, 1>(0, 2)));
}

TEST(RunMining, MinesWithProvenanceAndRaisesThePositiveShare) {
  const MiningOptions options = SmallMining("mined");
  const MiningSummary summary = RunMining(options);
  ASSERT_EQ(summary.objects.written, 2)
      << (summary.objects.failed.empty() ? "" : summary.objects.failed[0].second);
  EXPECT_GT(summary.mined_positives, 0);
  EXPECT_GT(summary.positive_fraction_after(), summary.positive_fraction_before());
  for (const std::string& id : kIds) {
    const GraspSet parent = ReadGraspFile(options.grasps_dir + "/" + id + ".h5");
    const GraspSet mined = ReadGraspFile(options.output_dir + "/" + id + ".h5");
    int positives = 0;
    for (int label : parent.object_in_gripper) positives += label;
    const size_t parents = std::min(positives, options.max_parents);
    ASSERT_EQ(mined.size(), parents * 7) << id;
    int positive_mining = 0;
    for (size_t i = 0; i < mined.size(); ++i) {
      const int64_t p = mined.parent_index[i];
      ASSERT_EQ(parent.object_in_gripper.at(p), 1);  // only positives are perturbed
      EXPECT_EQ(mined.source[i], static_cast<uint8_t>(GraspSource::kPerturbed));
      EXPECT_TRUE(mined.T_obj_grasp[i].isApprox(
          ApplyPerturbation(parent.T_obj_grasp[p], mined.perturbation[i]), 1e-12));
      const PerturbationRange& range =
          mined.mining[i] == 0 ? options.PositiveRange() : options.NegativeRange();
      for (int k = 0; k < 3; ++k)
        EXPECT_LE(std::abs(mined.perturbation[i][k]), range.translation[k]);
      positive_mining += mined.mining[i] == 0;
    }
    EXPECT_EQ(positive_mining, static_cast<int>(parents) * 4);
  }
}

TEST(RunMining, MinedPositivesResimulatePositive) {
  const MiningOptions options = SmallMining("resim");
  RunMining(options);
  const ObjectManifest manifest = ReadManifest(options.objects_dir + "/manifest.json");
  const GripperModel panda = LoadGripper(ResolveGripperPath("franka_panda"));
  int checked = 0;
  for (const std::string& id : kIds) {
    const GraspSet mined = ReadGraspFile(options.output_dir + "/" + id + ".h5");
    std::vector<Eigen::Matrix4d> positives;
    for (size_t i = 0; i < mined.size(); ++i) {
      if (mined.object_in_gripper[i] == 1) positives.push_back(mined.T_obj_grasp[i]);
    }
    // A fresh labeler with datagen's default simulation (the one the parents were labelled in).
    ObjectLabeler labeler(*manifest.Find(id), options.objects_dir, panda, ObjectLabelerOptions{});
    const GraspSet again = labeler.Label(positives, nullptr);
    for (size_t i = 0; i < again.size(); ++i) EXPECT_EQ(again.object_in_gripper[i], 1) << id << i;
    checked += static_cast<int>(again.size());
  }
  EXPECT_GT(checked, 5);
}

// Parents labelled by 3 votes (gf-datagen --votes 3): their perturbations are labelled by the same
// 3 votes, so a labeler with the parents' options gives every mined grasp its stored label.
TEST(RunMining, VotesOfTheParentsLabelTheMinedGrasps) {
  const std::string voted = MakeLabelled(3);
  MiningOptions options = SmallMining("unused");
  options.objects_dir = voted + "/objects";
  options.grasps_dir = voted + "/grasps";
  options.output_dir = voted + "/mined";
  RunMining(options);
  const ObjectManifest manifest = ReadManifest(options.objects_dir + "/manifest.json");
  const GripperModel panda = LoadGripper(ResolveGripperPath("franka_panda"));
  ObjectLabelerOptions parents;
  parents.votes.votes = 3;
  parents.vote_seed = 2;  // the datagen seed
  int simulated = 0;
  for (const std::string& id : kIds) {
    const GraspSet mined = ReadGraspFile(options.output_dir + "/" + id + ".h5");
    ObjectLabeler labeler(*manifest.Find(id), options.objects_dir, panda, parents);
    const GraspSet again = labeler.Label(mined.T_obj_grasp, nullptr);
    ASSERT_EQ(again.size(), mined.size());
    // The votes' fractions come along into the mined file.
    EXPECT_EQ(mined.hold_fraction, again.hold_fraction) << id;
    ASSERT_EQ(mined.hold_fraction.size(), mined.size()) << id;
    for (size_t i = 0; i < mined.size(); ++i) {
      EXPECT_EQ(again.object_in_gripper[i], mined.object_in_gripper[i]) << id << " " << i;
      simulated += again.reason[i] != static_cast<uint8_t>(GraspReason::kCollision);
    }
  }
  EXPECT_GT(simulated, 20);
}

TEST(RunMining, SameSeedSameBytesForAnyThreadCountAndRerunKeepsFiles) {
  RunMining(SmallMining("one", 1));
  RunMining(SmallMining("two", 2));
  for (const std::string& id : kIds) {
    EXPECT_EQ(ReadFileToString(Labelled() + "/one/" + id + ".h5"),
              ReadFileToString(Labelled() + "/two/" + id + ".h5"))
        << id;
  }
  MiningOptions rerun = SmallMining("one", 1);
  rerun.output_dir = Labelled() + "/two";  // SmallMining cleared "one"; mine into "two" again
  const MiningSummary summary = RunMining(rerun);
  EXPECT_EQ(summary.objects.already_done, 2);
  EXPECT_EQ(summary.objects.written, 0);
}

TEST(RunMining, ReportsAMissingGraspFileAndMinesTheRest) {
  MiningOptions options = SmallMining("missing");
  const std::string grasps = Labelled() + "/grasps_partial";
  fs::remove_all(grasps);
  fs::create_directories(grasps);
  fs::copy_file(Labelled() + "/grasps/box_000.h5", grasps + "/box_000.h5");
  options.grasps_dir = grasps;
  const MiningSummary summary = RunMining(options);
  EXPECT_EQ(summary.objects.written, 1);
  ASSERT_EQ(summary.objects.failed.size(), 1u);
  EXPECT_EQ(summary.objects.failed[0].first, "cylinder_000");
  EXPECT_NE(summary.objects.failed[0].second.find("cylinder_000.h5"), std::string::npos);
  EXPECT_FALSE(fs::exists(options.output_dir + "/cylinder_000.h5"));
}

TEST(MiningOptions, RejectsBadRangesAndOutputOverInput) {
  MiningOptions options;
  options.positive_translation = -0.01;
  EXPECT_THROW(options.Check(), OptionError);
  options = MiningOptions();
  options.output_dir = options.grasps_dir;
  EXPECT_THROW(options.Check(), OptionError);
  options = MiningOptions();
  options.positive_per_grasp = options.negative_per_grasp = 0;
  EXPECT_THROW(options.Check(), OptionError);
}

}  // namespace
}  // namespace gf
