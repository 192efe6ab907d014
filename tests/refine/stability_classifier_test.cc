// The S adapter over the train stage's evaluator (built only with the train stage).
#include "refine/stability_classifier.h"

#include "core/errors.h"
#include "core/gripper.h"
#include "core/options.h"
#include "core/rng.h"
#include "core/transform.h"
#include "refine/closing_contact.h"
#include "train/compute_threads.h"
#include "train/model_file.h"
#include "train/synthetic_data.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace gf {
namespace {

class StabilityClassifierTest : public ::testing::Test {
 protected:
  void SetUp() override {
    gripper_ = LoadGripper(ResolveGripperPath("franka_panda"));
    path_ = (std::filesystem::temp_directory_path() /
             ("gf_refine_s_" + std::to_string(::getpid()) + ".pt"))
                .string();
    torch::manual_seed(3);
    GraspEvaluatorNet net(testing::TinyNetwork());
    WriteModelFile(path_, net, "{}", gripper_.name, gripper_.control_points);
    Rng rng(2);
    for (int i = 0; i < 200; ++i) {
      cloud_.push_back(Eigen::Vector3f(float(rng.Uniform(-0.03, 0.03)),
                                       float(rng.Uniform(-0.02, 0.02)),
                                       float(rng.Uniform(0.0, 0.06))));
    }
  }
  void TearDown() override { std::filesystem::remove(path_); }
  GripperModel gripper_;
  std::string path_;
  std::vector<Eigen::Vector3f> cloud_;
};

std::vector<Vector6d> SomeGrasps() {
  std::vector<Vector6d> grasps;
  Rng rng(5);
  for (int i = 0; i < 4; ++i) {
    Vector6d g;
    g << rng.Uniform(-0.02, 0.02), rng.Uniform(-0.02, 0.02), rng.Uniform(0.1, 0.15),
        3.1 + rng.Uniform(-0.3, 0.3), rng.Uniform(-0.3, 0.3), rng.Uniform(-3, 3);
    grasps.push_back(g);
  }
  return grasps;
}

TEST_F(StabilityClassifierTest, AutogradGradientInGraspCoordinatesMatchesFiniteDifferences) {
  ASSERT_TRUE(StabilityClassifierAvailable());
  StabilityOptions options;
  options.gradient = "autograd";
  options.score = "point";
  const StabilityClassifier s(path_, gripper_, cloud_, options);
  EXPECT_EQ(s.name(), "S");
  const std::vector<Vector6d> grasps = SomeGrasps();
  std::vector<double> logits;
  std::vector<Vector6d> gradients;
  s.Evaluate(grasps, &logits, &gradients);
  for (size_t i = 0; i < grasps.size(); ++i) {
    ASSERT_TRUE(std::isfinite(logits[i]));
    Vector6d numeric;
    for (int k = 0; k < 6; ++k) {
      std::vector<Vector6d> pm = {grasps[i], grasps[i]};
      pm[0][k] += 1e-4;
      pm[1][k] -= 1e-4;
      std::vector<double> l;
      s.Evaluate(pm, &l, nullptr);
      numeric[k] = (l[0] - l[1]) / 2e-4;
    }
    // float32 network: agreement to a few per cent of the gradient's size.
    EXPECT_LT((gradients[i] - numeric).norm(), 0.05 * numeric.norm() + 1e-3) << i;
  }
}

TEST_F(StabilityClassifierTest, SmoothedGradientIsTheCentralDifferenceAtTheSmoothingScale) {
  StabilityOptions options;  // the default: smoothed, h = 5 mm and 0.05 rad
  ASSERT_EQ(options.gradient, "smoothed");
  options.score = "point";
  const StabilityClassifier s(path_, gripper_, cloud_, options);
  const std::vector<Vector6d> grasps = SomeGrasps();
  std::vector<double> logits, plain;
  std::vector<Vector6d> gradients;
  s.Evaluate(grasps, &logits, &gradients);
  s.Evaluate(grasps, &plain, nullptr);
  for (size_t i = 0; i < grasps.size(); ++i) {
    EXPECT_NEAR(logits[i], plain[i], 1e-9) << "the logit must not depend on the gradient mode";
    for (int k = 0; k < 6; ++k) {
      const double h = k < 3 ? options.smoothing_translation : options.smoothing_rotation;
      std::vector<Vector6d> pm = {grasps[i], grasps[i]};
      pm[0][k] += h;
      pm[1][k] -= h;
      std::vector<double> l;
      s.Evaluate(pm, &l, nullptr);
      // float32 network: the batch layout changes the logits by ~1e-7.
      const double numeric = (l[0] - l[1]) / (2 * h);
      EXPECT_NEAR(gradients[i][k], numeric, 1e-6 / h + 1e-3 * std::abs(numeric)) << i << " " << k;
    }
  }
}

// The default box score is the mean of the point logits of the grasp and its 12 neighbours at ±h,
// with or without the gradient, which stays the central difference of the point logits.
TEST_F(StabilityClassifierTest, BoxScoreIsTheMeanLogitOfTheGraspAndItsNeighbours) {
  StabilityOptions options;
  ASSERT_EQ(options.score, "box");
  const StabilityClassifier box(path_, gripper_, cloud_, options);
  options.score = "point";
  const StabilityClassifier point(path_, gripper_, cloud_, options);
  const std::vector<Vector6d> grasps = SomeGrasps();
  std::vector<double> with_gradient, without, point_logits;
  std::vector<Vector6d> box_gradients, point_gradients;
  box.Evaluate(grasps, &with_gradient, &box_gradients);
  box.Evaluate(grasps, &without, nullptr);
  point.Evaluate(grasps, &point_logits, &point_gradients);
  double largest_shift = 0.0, largest_error = 0.0;
  for (size_t i = 0; i < grasps.size(); ++i) {
    EXPECT_EQ(with_gradient[i], without[i]) << i;
    EXPECT_EQ(box_gradients[i], point_gradients[i]) << i;
    std::vector<Vector6d> neighbourhood = {grasps[i]};
    for (int k = 0; k < 6; ++k) {
      for (const double sign : {1.0, -1.0}) {
        Vector6d moved = grasps[i];
        moved[k] += sign * options.SmoothingStep(k);
        neighbourhood.push_back(moved);
      }
    }
    std::vector<double> l;
    point.Evaluate(neighbourhood, &l, nullptr);
    double mean = 0.0;
    for (double v : l) mean += v / 13.0;
    largest_error = std::max(largest_error, std::abs(without[i] - mean));
    largest_shift = std::max(largest_shift, std::abs(without[i] - point_logits[i]));
  }
  // float32: the batch layout moves a logit by ~1e-7. The test network is smooth at the box's
  // scale, so its box and point scores differ only by the curvature term (4.6e-6 here).
  EXPECT_LT(largest_error, 5e-7);
  EXPECT_GT(largest_shift, 1e-6);
}

// The micro-batches spread over workers: the same logits and gradients, bit for bit, for any count
// (libtorch single-threaded, as RunRefine runs it).
TEST_F(StabilityClassifierTest, SameResultForAnyThreadCount) {
  SetComputeThreads(1);
  std::vector<Vector6d> grasps;
  for (int k = 0; k < 10; ++k) {
    for (const Vector6d& g : SomeGrasps()) grasps.push_back(g + Vector6d::Constant(0.001 * k));
  }
  std::vector<std::vector<double>> logits(3);
  std::vector<std::vector<Vector6d>> gradients(3);
  for (int threads = 1; threads <= 3; ++threads) {
    StabilityOptions options;
    options.threads = threads;
    const StabilityClassifier s(path_, gripper_, cloud_, options);
    s.Evaluate(grasps, &logits[threads - 1], &gradients[threads - 1]);
  }
  for (int k = 1; k < 3; ++k) {
    EXPECT_EQ(logits[k], logits[0]) << k + 1 << " threads";
    ASSERT_EQ(gradients[k].size(), gradients[0].size());
    for (size_t i = 0; i < grasps.size(); ++i) EXPECT_EQ(gradients[k][i], gradients[0][i]) << i;
  }
}

TEST_F(StabilityClassifierTest, BadSmoothingOptionsAreRefused) {
  StabilityOptions options;
  options.gradient = "numeric";
  EXPECT_THROW(options.Check(), OptionError);
  options = StabilityOptions();
  options.smoothing_translation = 0.0;
  EXPECT_THROW(options.Check(), OptionError);
  options = StabilityOptions();
  options.score = "mean";
  EXPECT_THROW(options.Check(), OptionError);
  options.score = "box";
  options.gradient = "autograd";  // the box is the smoothed gradient's
  EXPECT_THROW(options.Check(), OptionError);
  options.score = "point";
  EXPECT_NO_THROW(options.Check());
}

// The contact gate: on the object S is the network; above it (nothing between the fingers) it is
// min(l, 0) − K_u − K_c·gap with the gap's gradient.
TEST_F(StabilityClassifierTest, ContactGateScoresGraspsThatCloseOnAir) {
  StabilityOptions options;
  options.score = "point";
  options.gradient = "autograd";
  options.contact_points = 0;
  const StabilityClassifier network(path_, gripper_, cloud_, options);
  options.contact_points = 3;
  const StabilityClassifier gated(path_, gripper_, cloud_, options);
  EXPECT_FALSE(gated.HasFeasibleSet());  // a score, not a constraint of the flow
  // Top-down: the TCP in the cloud's middle (z 0–6 cm), then the fingertips 3 cm above its top.
  const double tip_below_tcp = gripper_.fingertip_depth - gripper_.tcp_depth;
  Vector6d on, above;
  on << 0.0, 0.0, 0.03 + gripper_.tcp_depth, kPi, 0.0, 0.0;
  above << 0.0, 0.0, 0.06 + tip_below_tcp + 0.03 + gripper_.tcp_depth, kPi, 0.0, 0.0;
  std::vector<double> l_network, l_gated;
  std::vector<Vector6d> d_network, d_gated;
  network.Evaluate({on, above}, &l_network, &d_network);
  gated.Evaluate({on, above}, &l_gated, &d_gated);
  EXPECT_EQ(l_gated[0], l_network[0]);
  EXPECT_EQ(d_gated[0], d_network[0]);
  const ClosingContact contact(cloud_, gripper_.closing_volume, 3);
  Vector6d d_gap;
  const double gap = contact.Gap(above, &d_gap);
  // To the third-highest of the random points under the pads, a little below the top (6 cm).
  EXPECT_GT(gap, 0.03);
  EXPECT_LT(gap, 0.035);
  EXPECT_DOUBLE_EQ(l_gated[1], std::min(l_network[1], 0.0) - 5.0 - 100.0 * gap);
  const Vector6d expected = (l_network[1] < 0.0 ? d_network[1] : Vector6d::Zero()) - 100.0 * d_gap;
  EXPECT_TRUE(d_gated[1].isApprox(expected, 1e-12)) << d_gated[1].transpose();
  EXPECT_LT(d_gated[1][2], -50.0);  // down, towards the object
}

TEST_F(StabilityClassifierTest, ModelForAnotherGripperIsRejected) {
  try {
    StabilityClassifier s(path_, LoadGripper(ResolveGripperPath("robotiq_2f85")), cloud_);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("trained for gripper 'franka_panda'"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(StabilityClassifier("/nonexistent/model.pt", gripper_, cloud_), InputError);
}

}  // namespace
}  // namespace gf
