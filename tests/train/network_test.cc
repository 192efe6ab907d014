// The network, its batch-norm folding, the model file and the evaluator's gradient.
#include "core/errors.h"
#include "core/file_utils.h"
#include "core/gripper.h"
#include "train/fused_ops.h"
#include "train/model_file.h"
#include "train/pointnet2.h"
#include "train/stability_evaluator.h"

#include "synthetic_data.h"
#include <gtest/gtest.h>
#include <torch/torch.h>
#include <unistd.h>

namespace gf {
namespace {

struct Fixture {
  NetworkOptions options = testing::TinyNetwork();
  GripperModel gripper = LoadGripper(ResolveGripperPath("franka_panda"));
  std::vector<Eigen::Vector3f> cloud;
  std::vector<Eigen::Matrix4d> grasps;
  GraspEvaluatorNet net{nullptr};

  explicit Fixture(const std::string& input_frame = "object") {
    options.input_frame = input_frame;
    torch::manual_seed(3);
    net = GraspEvaluatorNet(options);
    Rng rng(11);
    cloud = testing::BoxCloud({0.03, 0.02, 0.04}, {0.01, -0.02, 0.03}, options.cloud_points, rng);
    for (int i = 0; i < 6; ++i) {
      const Eigen::Vector3d target =
          Eigen::Vector3d(0.01, -0.02, 0.03) + (i % 2 ? 0.1 : 0.01) * rng.UnitVector();
      grasps.push_back(testing::GraspAt(target, rng));
    }
    // Non-trivial batch-norm parameters and running statistics.
    torch::NoGradGuard no_grad;
    for (auto& item : net->named_parameters()) {
      if (item.key().find("_bn.weight") != std::string::npos) item.value().uniform_(0.5, 1.5);
      if (item.key().find("_bn.bias") != std::string::npos) item.value().uniform_(-0.2, 0.2);
      // A random net's logits hardly differ between grasps; spread them.
      if (item.key() == "logit.weight") item.value().mul_(50.0);
    }
    net->train();
    for (int k = 0; k < 3; ++k) Run(nullptr);
    net->eval();
  }

  // Network input exactly as the evaluator builds it for a cloud of cloud_points points.
  std::vector<float> Inputs(std::vector<float>* features) const {
    const int points = options.InputPoints();
    std::vector<float> xyz(grasps.size() * points * 3);
    features->resize(grasps.size() * points);
    for (size_t g = 0; g < grasps.size(); ++g)
      WriteNetworkInput(cloud,
                        grasps[g],
                        gripper.control_points,
                        options.GraspFrameInput(),
                        &xyz[g * points * 3],
                        &(*features)[g * points]);
    return xyz;
  }

  torch::Tensor Run(const std::vector<FoldedLinear>* folded) {
    std::vector<float> features;
    std::vector<float> xyz = Inputs(&features);
    const int b = static_cast<int>(grasps.size()), points = options.InputPoints();
    const Grouping g = ComputeGrouping(xyz.data(), b, points, options, 1);
    const auto x = torch::from_blob(xyz.data(), {b, points, 3}).clone();
    const auto f = torch::from_blob(features.data(), {b, points, 1}).clone();
    return net->Forward(x, f, g, false, folded).logit.detach().clone();
  }

  std::string TempPath(const std::string& name) const {
    return ::testing::TempDir() + "/gf_train_net_" + std::to_string(getpid()) + "/" + name;
  }
};

// The hand-written kernels against libtorch's own batch_norm + relu and max, forward and backward.
TEST(FusedOps, BatchNormReluAndGroupMaxMatchLibtorch) {
  torch::manual_seed(1);
  for (int64_t rows : {7, 3000}) {
    const int64_t channels = 13;
    const torch::Tensor x0 = torch::randn({rows, channels}) * 3 + 1;
    const torch::Tensor gamma0 = torch::rand({channels}) + 0.5, beta0 = torch::randn({channels});
    const torch::Tensor gy = torch::randn({rows, channels});
    torch::Tensor mean_a = torch::zeros({channels}), var_a = torch::ones({channels});
    torch::Tensor mean_b = mean_a.clone(), var_b = var_a.clone();
    auto x = x0.clone().set_requires_grad(true), g = gamma0.clone().set_requires_grad(true),
         b = beta0.clone().set_requires_grad(true);
    const torch::Tensor ya = BatchNormReluTraining(x, g, b, mean_a, var_a, 0.1, 1e-5);
    ya.backward(gy);
    auto x2 = x0.clone().set_requires_grad(true), g2 = gamma0.clone().set_requires_grad(true),
         b2 = beta0.clone().set_requires_grad(true);
    const torch::Tensor yb =
        torch::relu(torch::batch_norm(x2, g2, b2, mean_b, var_b, true, 0.1, 1e-5, false));
    yb.backward(gy);
    EXPECT_LT((ya - yb).abs().max().item<double>(), 1e-4) << rows;
    EXPECT_LT((x.grad() - x2.grad()).abs().max().item<double>(), 1e-4) << rows;
    EXPECT_LT((g.grad() - g2.grad()).abs().max().item<double>(), 1e-3 * rows / 100.0 + 1e-4);
    EXPECT_LT((b.grad() - b2.grad()).abs().max().item<double>(), 1e-3 * rows / 100.0 + 1e-4);
    EXPECT_LT((mean_a - mean_b).abs().max().item<double>(), 1e-5);
    EXPECT_LT((var_a - var_b).abs().max().item<double>(), 1e-4);
  }
  const torch::Tensor v0 = torch::randn({5 * 4, 6});
  auto v = v0.clone().set_requires_grad(true), w = v0.clone().set_requires_grad(true);
  const torch::Tensor gm = GroupMax(v, 4);
  const torch::Tensor ref = std::get<0>(w.view({5, 4, 6}).max(1));
  EXPECT_TRUE(torch::equal(gm, ref));
  const torch::Tensor gg = torch::randn({5, 6});
  gm.backward(gg);
  ref.backward(gg);
  EXPECT_TRUE(torch::allclose(v.grad(), w.grad()));
}

TEST(GraspEvaluatorNet, FoldedBatchNormMatchesEvalMode) {
  Fixture fx;
  torch::NoGradGuard no_grad;
  const torch::Tensor plain = fx.Run(nullptr);
  const std::vector<FoldedLinear> folded = fx.net->FoldedLayers();
  const torch::Tensor fused = fx.Run(&folded);
  EXPECT_LT((plain - fused).abs().max().item<double>(), 1e-4);
  EXPECT_GT(plain.std().item<double>(), 1e-3);  // the grasps get different outputs
}

TEST(StabilityEvaluator, SaveLoadRoundTripGivesTheSameOutputs) {
  Fixture fx;
  torch::NoGradGuard no_grad;
  const torch::Tensor expected = torch::sigmoid(fx.Run(nullptr));
  const std::string path = fx.TempPath("model.pt");
  WriteModelFile(path, fx.net, "{\"note\": \"test\"}", fx.gripper.name, fx.gripper.control_points);
  const auto evaluator = StabilityEvaluator::Load(path);
  EXPECT_EQ(evaluator->gripper_name(), "franka_panda");
  EXPECT_EQ(evaluator->cloud_points(), fx.options.cloud_points);
  EXPECT_EQ(evaluator->config_json(), "{\"note\": \"test\"}");
  const std::vector<double> p = evaluator->Evaluate(fx.cloud, fx.grasps);
  ASSERT_EQ(p.size(), fx.grasps.size());
  for (size_t i = 0; i < p.size(); ++i) EXPECT_NEAR(p[i], expected[i].item<double>(), 1e-5) << i;
  // The logits are the network's own, p their sigmoid.
  const torch::Tensor expected_logits = fx.Run(nullptr);
  const std::vector<double> l = evaluator->EvaluateLogits(fx.cloud, fx.grasps);
  for (size_t i = 0; i < l.size(); ++i) {
    EXPECT_NEAR(l[i], expected_logits[i].item<double>(), 1e-4) << i;
    EXPECT_DOUBLE_EQ(p[i], 1.0 / (1.0 + std::exp(-l[i]))) << i;
  }
  // Micro-batch size never changes a result; the folder form of the path loads too.
  const auto again = StabilityEvaluator::Load(path.substr(0, path.rfind('/')));
  again->set_micro_batch(1);
  const std::vector<double> q = again->Evaluate(fx.cloud, fx.grasps);
  for (size_t i = 0; i < p.size(); ++i) EXPECT_NEAR(p[i], q[i], 1e-6);
  // A larger cloud is resampled deterministically.
  std::vector<Eigen::Vector3f> big = fx.cloud;
  big.insert(big.end(), fx.cloud.begin(), fx.cloud.end());
  EXPECT_EQ(evaluator->Evaluate(big, fx.grasps), evaluator->Evaluate(big, fx.grasps));
}

// d logit / d T by autograd in float64, grouping fixed, against central finite differences.
TEST(GraspEvaluatorNet, LogitGradientMatchesFiniteDifferences) {
  Fixture fx;
  fx.net->to(torch::kFloat64);
  const std::vector<FoldedLinear> folded = fx.net->FoldedLayers();
  const int n = fx.options.cloud_points, points = fx.options.InputPoints();
  const int b = static_cast<int>(fx.grasps.size());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : fx.cloud) mean += p.cast<double>();
  mean /= n;
  torch::Tensor object = torch::empty({1, n, 3}, torch::kFloat64);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) object[0][i][k] = fx.cloud[i][k] - mean[k];
  torch::Tensor T34 = torch::empty({b, 3, 4}, torch::kFloat64);
  for (int g = 0; g < b; ++g)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) T34[g][r][c] = fx.grasps[g](r, c) - (c == 3 ? mean[r] : 0.0);
  torch::Tensor control = torch::ones({6, 4}, torch::kFloat64);
  for (int i = 0; i < 6; ++i)
    for (int k = 0; k < 3; ++k) control[i][k] = fx.gripper.control_points[i][k];
  torch::Tensor features = torch::zeros({b, points, 1}, torch::kFloat64);
  features.narrow(1, 0, n).fill_(1.0);
  auto build = [&](const torch::Tensor& T) {
    return torch::cat({object.expand({b, n, 3}), torch::matmul(control, T.transpose(1, 2))}, 1);
  };
  const torch::Tensor values = build(T34).to(torch::kFloat32).contiguous();
  const Grouping grouping = ComputeGrouping(values.data_ptr<float>(), b, points, fx.options, 1);
  auto logits = [&](const torch::Tensor& T) {
    return fx.net->Forward(build(T), features, grouping, false, &folded).logit;
  };
  torch::Tensor T = T34.clone().set_requires_grad(true);
  logits(T).sum().backward();
  const torch::Tensor analytic = T.grad().clone();
  const double h = 1e-6;
  double max_error = 0.0, max_gradient = 0.0;
  torch::NoGradGuard no_grad;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) {
      torch::Tensor plus = T34.clone(), minus = T34.clone();
      plus.select(1, r).select(1, c).add_(h);
      minus.select(1, r).select(1, c).sub_(h);
      const torch::Tensor numeric = (logits(plus) - logits(minus)) / (2 * h);
      const torch::Tensor a = analytic.select(1, r).select(1, c);
      max_error = std::max(max_error, (numeric - a).abs().max().item<double>());
      max_gradient = std::max(max_gradient, a.abs().max().item<double>());
    }
  }
  EXPECT_GT(max_gradient, 1e-2);  // the logit does depend on the grasp
  EXPECT_LT(max_error, 1e-5 * (1.0 + max_gradient));

  // The public evaluator (float32) returns the same gradient.
  fx.net->to(torch::kFloat32);
  const std::string path = fx.TempPath("grad_model.pt");
  WriteModelFile(path, fx.net, "{}", fx.gripper.name, fx.gripper.control_points);
  std::vector<Eigen::Matrix<double, 3, 4>> dT;
  StabilityEvaluator::Load(path)->Evaluate(fx.cloud, fx.grasps, &dT);
  ASSERT_EQ(dT.size(), fx.grasps.size());
  for (int g = 0; g < b; ++g)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c)
        EXPECT_NEAR(dT[g](r, c), analytic[g][r][c].item<double>(), 2e-3 * (1.0 + max_gradient))
            << g << " " << r << " " << c;
}

// Finite differences through the public Evaluate (its grouping is recomputed per call).
// The evaluator's gradient dT (d logit / d T_F_grasp) against central differences of its logit,
// for the first two grasps: along the translation gradient, and for a rotation about the grasp's
// own z (predicted Σ dL/dR ∘ (R·[e_z]×)). Tolerance 5 % + 0.01.
void ExpectGradientPredictsLogitChange(const StabilityEvaluator& evaluator,
                                       const Fixture& fx,
                                       const std::vector<Eigen::Matrix<double, 3, 4>>& dT) {
  auto logit = [&](const Eigen::Matrix4d& T) { return evaluator.EvaluateLogits(fx.cloud, {T})[0]; };
  for (size_t g = 0; g < 2; ++g) {
    const double h = 1e-4;
    const Eigen::Vector3d dir = dT[g].col(3).normalized();
    Eigen::Matrix4d plus = fx.grasps[g], minus = fx.grasps[g];
    plus.topRightCorner<3, 1>() += h * dir;
    minus.topRightCorner<3, 1>() -= h * dir;
    EXPECT_NEAR((logit(plus) - logit(minus)) / (2 * h),
                dT[g].col(3).norm(),
                0.05 * dT[g].col(3).norm() + 1e-2)
        << "translation, grasp " << g;
    Eigen::Matrix3d K;
    K << 0, -1, 0, 1, 0, 0, 0, 0, 0;
    const Eigen::Matrix3d R = fx.grasps[g].topLeftCorner<3, 3>();
    const double predicted = (dT[g].leftCols<3>().array() * (R * K).array()).sum();
    const double a = 1e-3;
    plus = fx.grasps[g];
    minus = fx.grasps[g];
    plus.topLeftCorner<3, 3>() =
        R * Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    minus.topLeftCorner<3, 3>() =
        R * Eigen::AngleAxisd(-a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    EXPECT_NEAR(
        (logit(plus) - logit(minus)) / (2 * a), predicted, 0.05 * std::abs(predicted) + 1e-2)
        << "rotation, grasp " << g;
  }
}

TEST(StabilityEvaluator, GradientPredictsLogitChange) {
  Fixture fx;
  const std::string path = fx.TempPath("fd_model.pt");
  WriteModelFile(path, fx.net, "{}", fx.gripper.name, fx.gripper.control_points);
  const auto evaluator = StabilityEvaluator::Load(path);
  std::vector<Eigen::Matrix<double, 3, 4>> dT;
  evaluator->Evaluate(fx.cloud, fx.grasps, &dT);
  ExpectGradientPredictsLogitChange(*evaluator, fx, dT);
}

// The grasp-frame input: the evaluator builds what training builds, its gradient (rotation and
// translation) predicts the logit's change, and a rigid motion of cloud and grasps changes nothing.
TEST(StabilityEvaluator, GraspFrameInputMatchesTrainingAndIsRigidInvariant) {
  Fixture fx("grasp");
  const torch::Tensor expected = fx.Run(nullptr);
  EXPECT_GT(expected.std().item<double>(), 1e-3);
  const std::string path = fx.TempPath("grasp_frame_model.pt");
  WriteModelFile(path, fx.net, "{}", fx.gripper.name, fx.gripper.control_points);
  const auto evaluator = StabilityEvaluator::Load(path);
  std::vector<Eigen::Matrix<double, 3, 4>> dT;
  const std::vector<double> l = evaluator->EvaluateLogits(fx.cloud, fx.grasps, &dT);
  for (size_t i = 0; i < l.size(); ++i) EXPECT_NEAR(l[i], expected[i].item<double>(), 1e-4) << i;

  // A rigid motion of everything: the same input up to float rounding.
  const Eigen::Matrix3d R_w =
      Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  const Eigen::Vector3d t_w(0.4, -0.2, 0.7);
  std::vector<Eigen::Vector3f> cloud_W;
  for (const Eigen::Vector3f& p : fx.cloud)
    cloud_W.push_back((R_w * p.cast<double>() + t_w).cast<float>());
  std::vector<Eigen::Matrix4d> grasps_W;
  Eigen::Matrix4d T_W_F = Eigen::Matrix4d::Identity();
  T_W_F.topLeftCorner<3, 3>() = R_w;
  T_W_F.topRightCorner<3, 1>() = t_w;
  for (const Eigen::Matrix4d& T : fx.grasps) grasps_W.push_back(T_W_F * T);
  const std::vector<double> moved = evaluator->EvaluateLogits(cloud_W, grasps_W);
  for (size_t i = 0; i < l.size(); ++i)
    EXPECT_NEAR(moved[i], l[i], 2e-3 * (1 + std::abs(l[i]))) << i;

  ExpectGradientPredictsLogitChange(*evaluator, fx, dT);
}

TEST(StabilityEvaluator, BadInputs) {
  EXPECT_THROW(StabilityEvaluator::Load("/nonexistent/model.pt"), InputError);
  const std::string junk =
      ::testing::TempDir() + "/gf_train_junk_" + std::to_string(getpid()) + ".pt";
  WriteFileAtomically(junk, "not a model");
  try {
    StabilityEvaluator::Load(junk);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(junk), std::string::npos) << e.what();
  }
  Fixture fx;
  const std::string path = fx.TempPath("bad_model.pt");
  WriteModelFile(path, fx.net, "{}", fx.gripper.name, fx.gripper.control_points);
  const auto evaluator = StabilityEvaluator::Load(path);
  EXPECT_THROW(evaluator->Evaluate({}, fx.grasps), std::invalid_argument);
  std::vector<Eigen::Matrix4d> nan_grasp = {fx.grasps[0]};
  nan_grasp[0](0, 3) = std::nan("");
  EXPECT_THROW(evaluator->Evaluate(fx.cloud, nan_grasp), std::invalid_argument);
  EXPECT_TRUE(evaluator->Evaluate(fx.cloud, {}).empty());
}

}  // namespace
}  // namespace gf
