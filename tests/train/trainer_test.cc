// Training on a separable synthetic problem, exact resume, and option / data errors.
#include "train/trainer.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/gripper.h"
#include "train/stability_evaluator.h"

#include "cut_off_outputs.h"
#include "synthetic_data.h"
#include <gtest/gtest.h>
#include <unistd.h>

#include <map>

namespace gf {
namespace {

std::string TempDir(const std::string& name) {
  return ::testing::TempDir() + "/gf_train_" + std::to_string(getpid()) + "_" + name;
}

TrainOptions TinyOptions(const std::string& output) {
  TrainOptions o;
  o.output_dir = output;
  o.network = testing::TinyNetwork();
  o.threads = 1;
  o.epochs = 3;
  o.batch_size = 16;
  o.micro_batch = 8;
  o.lr = 3e-3;
  o.progress = false;
  return o;
}

const GripperModel& Panda() {
  static const GripperModel gripper = LoadGripper(ResolveGripperPath("franka_panda"));
  return gripper;
}

TEST(Train, LearnsASeparableProblem) {
  const TrainingData data = testing::SyntheticData(6, 2, 40, 64);
  TrainOptions options = TinyOptions(TempDir("learn"));
  const TrainSummary summary = Train(data, options, Panda());
  ASSERT_EQ(summary.history.size(), 3u);
  EXPECT_EQ(summary.train_objects, 6);
  EXPECT_EQ(summary.heldout_objects, 2);
  EXPECT_EQ(summary.heldout_grasps, 160);
  EXPECT_EQ(summary.history[0].samples, 480);  // 240 positives + as many negatives
  const EpochMetrics& last = summary.history.back();
  EXPECT_GE(last.heldout.balanced_accuracy, 0.9);
  EXPECT_GE(last.heldout.roc_auc, 0.95);
  EXPECT_LT(last.bce, summary.history[0].bce);
  for (const char* file : {"model.pt",
                           "metrics.csv",
                           "curve.png",
                           "train_options.json",
                           "checkpoints/epoch_001.pt",
                           "checkpoints/epoch_003.pt"}) {
    EXPECT_TRUE(FileExists(options.output_dir + "/" + file)) << file;
  }
  // metrics.csv: a header and one row per epoch.
  const std::string csv = ReadFileToString(options.output_dir + "/metrics.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4);
  // The saved model separates the held-out grasps as well.
  const auto evaluator = StabilityEvaluator::Load(options.output_dir + "/model.pt");
  const TrainingObject& test = data.objects.back();
  const std::vector<double> p = evaluator->Evaluate(test.clouds[0], test.T_obj_grasp);
  int correct = 0;
  for (size_t i = 0; i < p.size(); ++i) correct += (p[i] >= 0.5) == (test.label[i] == 1);
  EXPECT_GE(correct, static_cast<int>(0.85 * p.size()));
}

// Local sets: ranking pairs train, and the held-out local-set metrics are reported.
TEST(Train, RankingPairsAndLocalSetMetrics) {
  TrainingData data = testing::SyntheticData(6, 2, 20, 64);
  testing::AddLocalSets(&data, 4, 1);
  TrainOptions options = TinyOptions(TempDir("rank"));
  options.rank_weight = 1.0;
  options.pair_share = 0.4;
  const TrainSummary summary = Train(data, options, Panda());
  const EpochMetrics& last = summary.history.back();
  EXPECT_GT(last.pairs, 0);
  EXPECT_GT(last.rank, 0.0);
  EXPECT_GT(summary.history[0].rank, last.rank);
  EXPECT_GT(last.heldout_local_sets, 10);
  EXPECT_GT(last.heldout_hard_negatives, 10);
  // The children of a positive moved by up to 4 cm, positive below 2 cm: a pad-centre distance
  // the network sees, so both local metrics beat chance.
  EXPECT_GT(last.heldout_local_auc, 0.6);
  EXPECT_GT(last.heldout_hard_tnr_at_tpr, 0.3);
  const std::string csv = ReadFileToString(options.output_dir + "/metrics.csv");
  EXPECT_NE(csv.find("hard_tnr_at_tpr80,hard_negatives,local_auc,local_sets,rank,pairs"),
            std::string::npos);
}

TEST(Train, ResumedRunEqualsUninterruptedRun) {
  const TrainingData data = testing::SyntheticData(3, 1, 24, 64);
  TrainOptions straight = TinyOptions(TempDir("straight"));
  straight.epochs = 2;
  const TrainSummary a = Train(data, straight, Panda());

  TrainOptions first = TinyOptions(TempDir("resumed"));
  first.epochs = 1;
  Train(data, first, Panda());
  TrainOptions second = first;
  second.epochs = 2;
  second.resume = true;
  const TrainSummary b = Train(data, second, Panda());
  EXPECT_EQ(b.resumed_from_epoch, 1);
  ASSERT_EQ(a.history.size(), 2u);
  ASSERT_EQ(b.history.size(), 2u);
  for (size_t e = 0; e < 2; ++e) {
    EXPECT_NEAR(a.history[e].loss, b.history[e].loss, 1e-6) << e;
    EXPECT_NEAR(a.history[e].heldout.roc_auc, b.history[e].heldout.roc_auc, 1e-9) << e;
    EXPECT_NEAR(
        a.history[e].heldout.balanced_accuracy, b.history[e].heldout.balanced_accuracy, 1e-9);
  }
  const TrainingObject& test = data.objects.back();
  const std::vector<double> pa =
      StabilityEvaluator::Load(straight.output_dir)->Evaluate(test.clouds[0], test.T_obj_grasp);
  const std::vector<double> pb =
      StabilityEvaluator::Load(second.output_dir)->Evaluate(test.clouds[0], test.T_obj_grasp);
  ASSERT_EQ(pa.size(), pb.size());
  for (size_t i = 0; i < pa.size(); ++i) EXPECT_NEAR(pa[i], pb[i], 1e-5) << i;

  // Killed after its last checkpoint but before the files derived from it: a resume with no
  // epoch left to train rewrites them as they were.
  const std::map<std::string, std::string> written = testing::CutOffRunOutputs(second.output_dir);
  const TrainSummary c = Train(data, second, Panda());
  EXPECT_EQ(c.resumed_from_epoch, 2);
  for (const auto& [file, bytes] : written)
    EXPECT_EQ(ReadFileToString(second.output_dir + "/" + file), bytes) << file;

  // Resuming with options that change the computation is refused.
  TrainOptions changed = second;
  changed.lr = 1e-2;
  changed.epochs = 3;
  EXPECT_THROW(Train(data, changed, Panda()), OptionError);
}

TEST(TrainOptions, RejectsBadValues) {
  TrainOptions o = TinyOptions("out");
  EXPECT_NO_THROW(o.Check());
  o.micro_batch = 64;  // larger than the batch
  EXPECT_THROW(o.Check(), OptionError);
  o = TinyOptions("out");
  o.network.sa1_mlp = "64,x";
  EXPECT_THROW(o.Check(), OptionError);
  o = TinyOptions("out");
  o.network.sa2_centroids = o.network.sa1_centroids + 1;
  EXPECT_THROW(o.Check(), OptionError);
  o = TinyOptions("out");
  o.data.eval_split = "train";
  EXPECT_THROW(o.Check(), OptionError);
  o = TinyOptions("out");
  o.bce_weight = 0;
  EXPECT_THROW(o.Check(), OptionError);
}

TEST(Train, RejectsDataWithoutBothLabels) {
  TrainingData data = testing::SyntheticData(2, 1, 8, 64);
  for (TrainingObject& o : data.objects) std::fill(o.label.begin(), o.label.end(), 0);
  EXPECT_THROW(Train(data, TinyOptions(TempDir("nolabels")), Panda()), InputError);
}

}  // namespace
}  // namespace gf
