// The grasp VAE: its loss pieces, training on a synthetic problem, resume, the model file and the
// torch-free sampler.
#include "train/grasp_vae.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/gripper.h"
#include "core/rng.h"
#include "core/transform.h"
#include "train/grasp_vae_sampler.h"
#include "train/model_file.h"
#include "train/stability_evaluator.h"
#include "train/vae_trainer.h"

#include "common/temp_dir.h"
#include "cut_off_outputs.h"
#include "synthetic_data.h"
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <map>

namespace gf {
namespace {

const GripperModel& Panda() {
  static const GripperModel gripper = LoadGripper(ResolveGripperPath("franka_panda"));
  return gripper;
}

torch::Tensor Control() {
  const auto& c = Panda().control_points;
  torch::Tensor t = torch::empty({int64_t(c.size()), 3});
  for (size_t i = 0; i < c.size(); ++i)
    for (int k = 0; k < 3; ++k) t[i][k] = float(c[i][k]);
  return t;
}

VaeGrasp AsPrediction(const Eigen::Quaterniond& q, const Eigen::Vector3d& t) {
  VaeGrasp g;
  g.quaternion =
      torch::tensor({float(q.w()), float(q.x()), float(q.y()), float(q.z())}).view({1, 4});
  g.translation = torch::tensor({float(t.x()), float(t.y()), float(t.z())}).view({1, 3});
  return g;
}

torch::Tensor AsRotation(const Eigen::Matrix3d& R) {
  torch::Tensor r = torch::empty({1, 3, 3});
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[0][i][j] = float(R(i, j));
  return r;
}

TEST(GraspVae, QuaternionRotationMatchesEigen) {
  const Eigen::Quaterniond q = Eigen::Quaterniond(0.3, -0.5, 0.7, 0.2).normalized();
  const torch::Tensor R = RotationFromQuaternion(
      torch::tensor({float(q.w()), float(q.x()), float(q.y()), float(q.z())}).view({1, 4}));
  const Eigen::Matrix3d expected = q.toRotationMatrix();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(R[0][i][j].item<float>(), expected(i, j), 1e-6);
}

TEST(GraspVae, ControlPointErrorIsZeroForTheGraspAndItsFingerSwap) {
  const Eigen::Quaterniond q = Eigen::Quaterniond(0.9, 0.1, -0.3, 0.2).normalized();
  const Eigen::Vector3d t(0.01, -0.02, 0.05);
  const Eigen::Matrix3d R = q.toRotationMatrix();
  const torch::Tensor tt = torch::tensor({float(t.x()), float(t.y()), float(t.z())}).view({1, 3});
  const VaeGrasp same = AsPrediction(q, t);
  EXPECT_LT(ControlPointError(same, AsRotation(R), tt, Control()).item<float>(), 1e-5);
  // The target turned 180° about its approach axis is the same grasp of a two-finger gripper.
  const Eigen::Matrix3d swapped = R * Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitZ()).matrix();
  EXPECT_LT(ControlPointError(same, AsRotation(swapped), tt, Control()).item<float>(), 1e-5);
  // A 1 cm shift moves every control point by 1 cm.
  const VaeGrasp shifted = AsPrediction(q, t + Eigen::Vector3d(0.01, 0, 0));
  EXPECT_NEAR(ControlPointError(shifted, AsRotation(R), tt, Control()).item<float>(), 0.01, 1e-5);
}

TEST(GraspVae, KlIsZeroAtThePrior) {
  VaeCode code{torch::zeros({2, 2}), torch::zeros({2, 2})};
  EXPECT_NEAR(KlDivergence(code).abs().max().item<float>(), 0.0, 1e-7);
  code.mu = torch::ones({1, 2});
  code.log_var = torch::zeros({1, 2});
  EXPECT_NEAR(KlDivergence(code).item<float>(), 1.0, 1e-6);  // ½ Σ μ²
}

TEST(MatchGrasps, CountsNearGraspsWithTheFingerSwap) {
  const Eigen::Matrix4d a = MakeTransform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0.1));
  const Eigen::Matrix4d swapped = MakeTransform(
      Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitZ()).matrix(), Eigen::Vector3d(0.005, 0, 0.1));
  const Eigen::Matrix4d turned = MakeTransform(
      Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitX()).matrix(), Eigen::Vector3d(0, 0, 0.1));
  const Eigen::Matrix4d far =
      MakeTransform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.1, 0, 0));
  const SampleMatch m = MatchGrasps({swapped, turned}, {a, far}, 0.01, 0.2618);
  EXPECT_DOUBLE_EQ(m.precision, 0.5);  // the swap matches, the 34° turn does not
  EXPECT_DOUBLE_EQ(m.coverage, 0.5);   // a is covered, far is not
}

TrainOptions TinyVae(const std::string& output) {
  TrainOptions o;
  o.model = "vae";
  o.output_dir = output;
  o.network = testing::TinyNetwork();
  o.threads = 1;
  o.epochs = 12;
  o.batch_size = 4;  // clouds of vae.grasps_per_cloud grasps
  o.micro_batch = 4;
  o.lr = 3e-3;
  o.lr_decay = 1.0;
  o.vae.grasps_per_cloud = 8;
  o.augmentation.enabled = false;
  o.vae.eval_samples = 40;
  o.vae.match_translation = 0.03;
  o.vae.kl_anneal_epochs = 1.0;
  o.progress = false;
  return o;
}

TEST(TrainVae, LearnsTopDownGraspsAndWritesItsFiles) {
  TrainingData data = testing::TopDownData(6, 40, 64);
  data.objects.push_back(testing::TopDownData(1, 40, 64).objects.back());  // a second test box
  data.objects.back().id = "test1";
  const TrainOptions options = TinyVae(FreshTempDir("vae_learn"));
  const VaeTrainSummary summary = TrainVae(data, options, Panda());
  ASSERT_EQ(summary.history.size(), 12u);
  EXPECT_EQ(summary.train_positives, 240);
  EXPECT_EQ(summary.history[0].samples, 240);  // positives only
  // Top-down grasps at the box centre with a random yaw: all but the yaw can be learnt.
  EXPECT_LT(summary.history.back().reconstruction, 0.7 * summary.history[0].reconstruction)
      << summary.history[0].reconstruction << " -> " << summary.history.back().reconstruction;
  EXPECT_GT(summary.history.back().heldout_grasps, 0);
  EXPECT_GT(summary.history.back().kl, 0.0);
  for (const char* file :
       {"model.pt", "metrics.csv", "curve.png", "train_options.json", "checkpoints/epoch_012.pt"}) {
    EXPECT_TRUE(FileExists(options.output_dir + "/" + file)) << file;
  }

  // The sampler decodes grasps whose pad centres lie near the held-out box's centre.
  const auto sampler = GraspVaeSampler::Load(options.output_dir);
  EXPECT_EQ(sampler->latent(), 2);
  EXPECT_EQ(sampler->gripper_name(), "franka_panda");
  const TrainingObject& test = data.objects.back();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : test.clouds[0]) centre += p.cast<double>();
  centre /= test.clouds[0].size();
  std::vector<float> codes;
  Rng rng(5);
  for (int i = 0; i < 60; ++i) codes.push_back(float(rng.Normal()));
  const std::vector<Eigen::Matrix4d> grasps = sampler->Decode(test.clouds[0], codes);
  ASSERT_EQ(grasps.size(), 30u);
  double mean_distance = 0, mean_down = 0;
  for (const Eigen::Matrix4d& T : grasps) {
    mean_down += -T(2, 2) / 30;  // the approach axis · (0, 0, −1)
    const double det = T.topLeftCorner<3, 3>().determinant();
    EXPECT_NEAR(det, 1.0, 1e-4);
    mean_distance += ((T * Eigen::Vector4d(0, 0, 0.1034, 1)).head<3>() - centre).norm() / 30;
  }
  EXPECT_LT(mean_distance, 0.03);
  EXPECT_GT(mean_down, 0.8);
  // Deterministic.
  EXPECT_TRUE(sampler->Decode(test.clouds[0], codes)[7].isApprox(grasps[7], 1e-12));
}

TEST(TrainVae, ResumedRunEqualsUninterruptedRun) {
  const TrainingData data = testing::SyntheticData(3, 1, 24, 64);
  TrainOptions straight = TinyVae(FreshTempDir("vae_straight"));
  straight.epochs = 2;
  const VaeTrainSummary a = TrainVae(data, straight, Panda());
  TrainOptions first = TinyVae(FreshTempDir("vae_resumed"));
  first.epochs = 1;
  TrainVae(data, first, Panda());
  TrainOptions second = first;
  second.epochs = 2;
  second.resume = true;
  const VaeTrainSummary b = TrainVae(data, second, Panda());
  EXPECT_EQ(b.resumed_from_epoch, 1);
  ASSERT_EQ(b.history.size(), 2u);
  EXPECT_NEAR(b.history[1].reconstruction, a.history[1].reconstruction, 1e-5);
  EXPECT_NEAR(b.history[1].heldout_reconstruction, a.history[1].heldout_reconstruction, 1e-5);
  // Killed after its last checkpoint but before the files derived from it: a resume with no
  // epoch left rewrites them as they were.
  const std::map<std::string, std::string> written = testing::CutOffRunOutputs(second.output_dir);
  EXPECT_EQ(TrainVae(data, second, Panda()).resumed_from_epoch, 2);
  for (const auto& [file, bytes] : written)
    EXPECT_EQ(ReadFileToString(second.output_dir + "/" + file), bytes) << file;
  // Changed latent size: refused.
  TrainOptions changed = second;
  changed.vae.latent = 3;
  changed.epochs = 3;
  EXPECT_THROW(TrainVae(data, changed, Panda()), OptionError);
}

TEST(GraspVaeSampler, NamesTheWrongModelKindAndGripper) {
  const std::string dir = FreshTempDir("vae_kinds");
  torch::manual_seed(1);
  GraspVaeNet vae(testing::TinyNetwork(),
                  2,
                  ControlPointCentroid(Panda().control_points),
                  static_cast<int>(Panda().control_points.size()));
  WriteVaeModelFile(dir + "/vae.pt", vae, "{}", Panda().name, Panda().control_points);
  GraspEvaluatorNet net(testing::TinyNetwork());
  WriteModelFile(dir + "/s.pt", net, "{}", Panda().name, Panda().control_points);
  try {
    StabilityEvaluator::Load(dir + "/vae.pt");
    FAIL() << "a VAE loaded as a stability model";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("grasp VAE"), std::string::npos) << e.what();
  }
  try {
    GraspVaeSampler::Load(dir + "/s.pt");
    FAIL() << "a stability model loaded as a VAE";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("stability model"), std::string::npos) << e.what();
  }
  const auto sampler = GraspVaeSampler::Load(dir + "/vae.pt");
  EXPECT_NO_THROW(sampler->CheckGripper(Panda()));
  GripperModel other = Panda();
  other.control_points[2].x() += 0.01;
  EXPECT_THROW(sampler->CheckGripper(other), InputError);
  other = Panda();
  other.name = "robotiq";
  EXPECT_THROW(sampler->CheckGripper(other), InputError);
  EXPECT_THROW(sampler->Decode({}, {0.f, 0.f}), std::invalid_argument);
}

}  // namespace
}  // namespace gf
