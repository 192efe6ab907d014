// --votes K: K jittered Bullet trials per simulated grasp, labelled by majority.
#include "datagen/label_votes.h"

#include "core/file_utils.h"
#include "core/grasp_file.h"
#include "core/manifest.h"
#include "core/options.h"
#include "datagen/candidates.h"
#include "datagen/datagen.h"
#include "datagen/grasp_labeler.h"
#include "datagen/test_objects.h"
#include "datasets/object_set.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

namespace gf {
namespace {
namespace fs = std::filesystem;

const std::string& ObjectSet() {
  static const std::string dir = [] {
    const std::string d = ::testing::TempDir() + "/label_votes_objects_" + std::to_string(getpid());
    fs::remove_all(d);
    GenerateObjectsOptions options;
    options.output_dir = d;
    options.categories = {"box", "mug"};
    options.objects_per_category = 1;
    options.seed = 3;
    RunGenerateObjects(options);
    return d;
  }();
  return dir;
}

// Candidates that reach physics are what votes change; sample enough of them.
std::vector<Eigen::Matrix4d> Poses(const ObjectLabeler& labeler, const GripperModel& gripper) {
  CandidateOptions candidates;
  candidates.antipodal_per_object = 400;
  candidates.random_per_object = 0;
  candidates.far_per_object = 2;
  const CandidateSampler sampler(labeler.query(), gripper, candidates, 5, labeler.record().id);
  std::vector<Eigen::Matrix4d> poses;
  for (int64_t i = 0; i < sampler.size(); ++i) poses.push_back(sampler.Get(i).T_obj_grasp);
  return poses;
}

ObjectRecord Record(const std::string& id) {
  for (const ObjectRecord& r : ReadManifest(ObjectSet() + "/manifest.json").objects) {
    if (r.id == id) return r;
  }
  throw std::runtime_error("no object " + id);
}

bool Simulated(uint8_t reason) {
  return reason != static_cast<uint8_t>(GraspReason::kCollision) &&
         reason != static_cast<uint8_t>(GraspReason::kEmpty);
}

TEST(VoteOptions, EvenOrNoVotesAreRefused) {
  VoteOptions options;
  options.Check();
  for (int votes : {0, 2, 4, -1}) {
    options.votes = votes;
    try {
      options.Check();
      ADD_FAILURE() << votes << " votes accepted";
    } catch (const OptionError& e) {
      EXPECT_NE(std::string(e.what()).find("'votes'"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("odd"), std::string::npos) << e.what();
    }
  }
  options.votes = 3;
  options.jitter_m = -1e-4;
  EXPECT_THROW(options.Check(), OptionError);
  // gf-datagen refuses them before it touches any file.
  DatagenOptions datagen;
  datagen.votes.votes = 2;
  EXPECT_THROW(datagen.Check(), OptionError);
  EXPECT_THROW(RunDatagen(datagen), OptionError);
}

TEST(VotePose, MovesTheTcpByTheJitterAndTurnsByTheAngle) {
  const GripperModel gripper = testing::Panda();
  const Eigen::Matrix4d T = testing::TopDownGrasp(gripper, Eigen::Vector3d(0.01, 0.02, 0.03));
  VoteOptions options;
  options.votes = 3;
  const Eigen::Vector3d tcp = T.topRightCorner<3, 1>() + gripper.tcp_depth * T.block<3, 1>(0, 2);
  for (int vote = 0; vote < 3; ++vote) {
    const Eigen::Matrix4d J = VotePose(T, options, 7, "mug_000", vote, gripper.tcp_depth);
    const Eigen::Vector3d moved =
        J.topRightCorner<3, 1>() + gripper.tcp_depth * J.block<3, 1>(0, 2);
    EXPECT_NEAR((moved - tcp).norm(), 1e-4, 1e-12);
    const Eigen::Matrix3d turn = J.topLeftCorner<3, 3>() * T.topLeftCorner<3, 3>().transpose();
    EXPECT_NEAR(Eigen::AngleAxisd(turn).angle(), 0.1 * M_PI / 180.0, 1e-9);
    // Keyed by (seed, object, pose, vote) only.
    EXPECT_EQ(J, VotePose(T, options, 7, "mug_000", vote, gripper.tcp_depth));
    EXPECT_NE(J, VotePose(T, options, 7, "mug_000", vote + 1, gripper.tcp_depth));
    EXPECT_NE(J, VotePose(T, options, 8, "mug_000", vote, gripper.tcp_depth));
    EXPECT_NE(J, VotePose(T, options, 7, "box_000", vote, gripper.tcp_depth));
  }
}

// votes = 1 is the single trial at the grasp itself, as before --votes.
TEST(ObjectLabeler, OneVoteIsOneTrialAtTheGrasp) {
  const GripperModel gripper = testing::Panda();
  ObjectLabelerOptions options;
  options.threads = 2;
  ObjectLabeler labeler(Record("mug_000"), ObjectSet(), gripper, options);
  const std::vector<Eigen::Matrix4d> poses = Poses(labeler, gripper);
  const GraspSet set = labeler.Label(poses, nullptr);
  // A single trial's fraction would be its label: none recorded, so the file keeps its bytes.
  EXPECT_TRUE(set.hold_fraction.empty());
  GraspSimulator sim(gripper, options.sim);
  const MeshQuery& query = labeler.query();
  sim.SetObject(DecomposeConvex(query.mesh(), options.decomposition),
                query.properties(),
                labeler.record().mass,
                labeler.record().friction);
  int simulated = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    if (!Simulated(set.reason[i])) continue;
    ++simulated;
    const GraspTrialResult trial = sim.Run(poses[i]);
    EXPECT_EQ(trial.held, set.object_in_gripper[i] == 1) << i;
    EXPECT_EQ(trial.shaking_linear, set.shaking_linear[i]) << i;
  }
  EXPECT_GT(simulated, 5);
  // No vote options in the recorded JSON: single-trial files keep their bytes.
  EXPECT_EQ(DatagenOptions().ToJson().find("vote"), std::string::npos);
  DatagenOptions three;
  three.votes.votes = 3;
  EXPECT_NE(three.ToJson().find("\"votes\": 3"), std::string::npos);
}

// Fractions in {0, 1/K, ..., 1}, the label their majority, each vote a trial at its own jittered
// pose. A 3 mm / 3° jitter on the box makes split votes common enough to test the majority (18 of
// its 32 simulated grasps).
TEST(ObjectLabeler, VotesStoreFractionsAndLabelByMajority) {
  const GripperModel gripper = testing::Panda();
  ObjectLabelerOptions options;
  options.threads = 2;
  options.votes.votes = 3;
  options.votes.jitter_m = 0.003;
  options.votes.jitter_deg = 3.0;
  options.vote_seed = 11;
  ObjectLabeler labeler(Record("box_000"), ObjectSet(), gripper, options);
  const std::vector<Eigen::Matrix4d> poses = Poses(labeler, gripper);
  const GraspSet set = labeler.Label(poses, nullptr);
  const std::vector<double>& fraction = set.hold_fraction;
  ASSERT_EQ(fraction.size(), poses.size());
  GraspSimulator sim(gripper, options.sim);
  const MeshQuery& query = labeler.query();
  sim.SetObject(DecomposeConvex(query.mesh(), options.decomposition),
                query.properties(),
                labeler.record().mass,
                labeler.record().friction);
  int split = 0, one_of_three = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    if (!Simulated(set.reason[i])) {
      EXPECT_EQ(fraction[i], 0.0) << i;
      EXPECT_EQ(set.object_in_gripper[i], 0) << i;
      continue;
    }
    int held = 0;
    for (int j = 0; j < 3; ++j) {
      held += sim.Run(VotePose(poses[i], options.votes, 11, "box_000", j, gripper.tcp_depth)).held;
    }
    EXPECT_EQ(fraction[i], held / 3.0) << i;
    EXPECT_EQ(set.object_in_gripper[i], held >= 2 ? 1 : 0) << i;
    EXPECT_EQ(set.reason[i] == static_cast<uint8_t>(GraspReason::kHeld), held >= 2) << i;
    split += held == 1 || held == 2;
    one_of_three += held == 1;
  }
  // Both kinds of split vote, so a label that is not the majority (any held, all held) fails.
  EXPECT_GT(one_of_three, 0) << "no 1-of-3 vote: the majority was not exercised";
  EXPECT_GT(split - one_of_three, 0) << "no 2-of-3 vote: the majority was not exercised";

  // The fractions survive a grasp file, and a fraction that contradicts its label is refused.
  const std::string path = ::testing::TempDir() + "/votes_fraction.h5";
  WriteGraspFile(path, set);
  EXPECT_EQ(ReadGraspFile(path).hold_fraction, set.hold_fraction);
  GraspSet contradicting = set;
  size_t held_one = 0;
  while (held_one < fraction.size() && fraction[held_one] != 1.0 / 3.0) ++held_one;
  ASSERT_LT(held_one, fraction.size());
  contradicting.object_in_gripper[held_one] = 1;
  EXPECT_THROW(contradicting.Check(), std::invalid_argument);
  contradicting = set;
  contradicting.hold_fraction[held_one] = 1.5;
  EXPECT_THROW(contradicting.Check(), std::invalid_argument);
}

DatagenOptions VotedRun(const std::string& output, int threads, int chunk_size) {
  DatagenOptions options;
  options.objects_dir = ObjectSet();
  options.output_dir = output;
  fs::remove_all(output);
  options.seed = 9;
  options.candidates.antipodal_per_object = 60;
  options.candidates.random_per_object = 20;
  options.candidates.far_per_object = 4;
  options.chunk_size = chunk_size;
  options.threads = threads;
  options.progress = false;
  options.votes.votes = 3;
  return options;
}

TEST(RunDatagen, ThreeVotesGiveIdenticalFilesForAnyThreadCount) {
  const DatagenOptions one = VotedRun(::testing::TempDir() + "/votes_t1", 1, 25);
  RunDatagen(one);
  const DatagenOptions two = VotedRun(::testing::TempDir() + "/votes_t2", 2, 25);
  RunDatagen(two);
  const DatagenOptions chunks = VotedRun(::testing::TempDir() + "/votes_t2c", 2, 7);
  RunDatagen(chunks);
  for (const std::string id : {"box_000", "mug_000"}) {
    EXPECT_TRUE(ReadFileToString(one.output_dir + "/" + id + ".h5") ==
                ReadFileToString(two.output_dir + "/" + id + ".h5"))
        << id;
    const GraspSet whole = ReadGraspFile(one.output_dir + "/" + id + ".h5");
    const GraspSet chunked = ReadGraspFile(chunks.output_dir + "/" + id + ".h5");
    EXPECT_EQ(whole.object_in_gripper, chunked.object_in_gripper) << id;
    // Every grasp's fraction is in the file, through chunks and the merge.
    EXPECT_EQ(whole.hold_fraction.size(), whole.size()) << id;
    EXPECT_EQ(whole.hold_fraction, chunked.hold_fraction) << id;
  }
}

}  // namespace
}  // namespace gf
