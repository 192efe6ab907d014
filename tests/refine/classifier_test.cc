#include "refine/classifier.h"

#include "core/errors.h"
#include "core/rng.h"
#include "core/transform.h"
#include "refine/handover_classifier.h"

#include <gtest/gtest.h>

#include <cmath>

namespace gf {
namespace {

Vector6d RandomGrasp(Rng* rng) {
  Vector6d g;
  for (int k = 0; k < 3; ++k) g[k] = rng->Uniform(-0.2, 0.2);
  for (int k = 3; k < 6; ++k) g[k] = rng->Uniform(-3.0, 3.0);
  return g;
}

template <typename F>
Vector6d NumericGradient(const F& f, const Vector6d& g, double h = 1e-6) {
  Vector6d out;
  for (int k = 0; k < 6; ++k) {
    Vector6d p = g, m = g;
    p[k] += h;
    m[k] -= h;
    out[k] = (f(p) - f(m)) / (2 * h);
  }
  return out;
}

TEST(GraspCoordinates, RoundTripAndRpyDerivatives) {
  Rng rng(3);
  for (int i = 0; i < 20; ++i) {
    Vector6d g = RandomGrasp(&rng);
    g[4] = rng.Uniform(-1.4, 1.4);
    EXPECT_LT((GraspCoordinates(GraspPose(g)) - g).norm(), 1e-9);
    const std::array<Eigen::Matrix3d, 3> dR = RpyDerivatives(g.tail<3>());
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d p = g.tail<3>(), m = g.tail<3>();
      p[k] += 1e-6;
      m[k] -= 1e-6;
      EXPECT_LT(((RpyToRotation(p) - RpyToRotation(m)) / 2e-6 - dR[k]).norm(), 1e-7);
    }
  }
}

TEST(GraspCoordinates, ChainRuleFromMatrixGradient) {
  // f(T) = <A, T[0:3, :]> for a fixed A: its coordinate gradient must match differences.
  Rng rng(5);
  Matrix34d A;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) A(r, c) = rng.Uniform(-1, 1);
  const auto f = [&](const Vector6d& g) {
    return (A.array() * GraspPose(g).topRows<3>().array()).sum();
  };
  for (int i = 0; i < 10; ++i) {
    const Vector6d g = RandomGrasp(&rng);
    EXPECT_LT((ChainToCoordinates(A, g) - NumericGradient(f, g)).norm(), 1e-6);
  }
}

TEST(AnalyticClassifier, GradientMatchesFiniteDifferences) {
  LogisticField field;
  field.offset = 1.0;
  field.slope << 3, -2, 1, 0.5, 0, 0;
  field.sigma << 0.05, -1, 0.1, 0.3, -1, 1.0;
  const AnalyticClassifier classifier(field);
  Rng rng(9);
  for (int i = 0; i < 10; ++i) {
    const Vector6d g = RandomGrasp(&rng);
    std::vector<double> logits;
    std::vector<Vector6d> grads;
    classifier.Evaluate({g}, &logits, &grads);
    const auto f = [&](const Vector6d& x) {
      std::vector<double> l;
      classifier.Evaluate({x}, &l, nullptr);
      return l[0];
    };
    EXPECT_NEAR(logits[0], f(g), 1e-12);
    EXPECT_LT((grads[0] - NumericGradient(f, g)).norm(), 1e-5 * (1 + grads[0].norm()));
  }
}

TEST(Sigmoid, StableAtExtremes) {
  EXPECT_NEAR(LogSigmoid(-800), -800, 1e-9);
  EXPECT_NEAR(LogSigmoid(800), 0, 1e-12);
  EXPECT_NEAR(Sigmoid(0), 0.5, 1e-15);
  EXPECT_GT(Sigmoid(-700), 0.0);
}

// A hammer-like cloud: a handle along −x (label 1) and a head at +x (label 0).
struct PartCloud {
  std::vector<Eigen::Vector3f> points;
  std::vector<int32_t> labels;
  std::vector<std::string> names = {"head", "handle"};
};
PartCloud HammerCloud() {
  PartCloud cloud;
  for (int i = 0; i <= 40; ++i) {
    cloud.points.emplace_back(-0.20f + 0.005f * i, 0.0f, 0.0f);  // handle from -0.20 to 0.0
    cloud.labels.push_back(1);
  }
  for (int i = 0; i <= 10; ++i) {
    cloud.points.emplace_back(0.02f, -0.05f + 0.01f * i, 0.0f);  // head at x = 0.02
    cloud.labels.push_back(0);
  }
  return cloud;
}

TEST(HandoverClassifier, ScoreRisesWithDistanceFromThePart) {
  const PartCloud cloud = HammerCloud();
  const HandoverOptions options;
  EXPECT_EQ(options.PartFor("hammer"), "handle");
  EXPECT_EQ(options.PartFor("spatula"), "handle");
  EXPECT_EQ(options.PartFor("mug"), "");
  const HandoverClassifier h(cloud.points, cloud.labels, cloud.names, "handle", 0.1034, options);
  EXPECT_NEAR(h.part_centroid().x(), -0.10, 1e-6);
  EXPECT_EQ(h.part_points(), 41);
  // Top-down grasps (approach −z of the object: roll π) with the centre moving along +x.
  std::vector<Vector6d> grasps;
  for (int i = 0; i <= 12; ++i) {
    Vector6d g;
    g << -0.10 + 0.01 * i, 0.0, 0.1034, 3.14159265358979, 0.0, 0.0;
    grasps.push_back(g);
  }
  std::vector<double> logits;
  std::vector<Vector6d> grads;
  h.Evaluate(grasps, &logits, &grads);
  for (size_t i = 1; i < logits.size(); ++i) EXPECT_GT(logits[i], logits[i - 1]);
  EXPECT_LT(Sigmoid(logits[0]), 0.05);         // on the handle's centroid
  EXPECT_NEAR(Sigmoid(logits[4]), 0.5, 1e-6);  // 4 cm away: p_th
  EXPECT_GT(Sigmoid(logits[12]), 0.98);        // at the head
  const auto f = [&](const Vector6d& x) {
    std::vector<double> l;
    h.Evaluate({x}, &l, nullptr);
    return l[0];
  };
  Vector6d g = grasps[7];
  g.tail<3>() << 2.9, 0.2, -0.4;
  std::vector<double> l1;
  std::vector<Vector6d> g1;
  h.Evaluate({g}, &l1, &g1);
  EXPECT_LT((g1[0] - NumericGradient(f, g)).norm(), 1e-5 * g1[0].norm());
}

// The same cloud with the distance to the handle's nearest points: H stays low along the whole
// handle (the centroid reference calls its end, 10 cm from the centroid, away) and rises off it.
TEST(HandoverClassifier, NearestReferenceIsLowAlongTheWholePart) {
  const PartCloud cloud = HammerCloud();
  HandoverOptions options;
  options.reference = "nearest";
  const HandoverClassifier h(cloud.points, cloud.labels, cloud.names, "handle", 0.1034, options);
  HandoverOptions by_centroid;
  const HandoverClassifier c(
      cloud.points, cloud.labels, cloud.names, "handle", 0.1034, by_centroid);
  const auto grasp_at = [](double x) {  // top-down, centre at (x, 0, 0) on the handle's line
    Vector6d g;
    g << x, 0.0, 0.1034, 3.14159265358979, 0.0, 0.0;
    return g;
  };
  std::vector<double> near_logits, centroid_logits;
  h.Evaluate({grasp_at(-0.19), grasp_at(0.0), grasp_at(0.06)}, &near_logits, nullptr);
  c.Evaluate({grasp_at(-0.19), grasp_at(0.0), grasp_at(0.06)}, &centroid_logits, nullptr);
  EXPECT_GT(Sigmoid(centroid_logits[0]), 0.98);  // the handle's far end, by the centroid: away
  EXPECT_LT(Sigmoid(near_logits[0]), 0.02);      // ... by its nearest points: on it
  EXPECT_LT(Sigmoid(near_logits[1]), 0.02);      // the handle's end at the head
  EXPECT_GT(Sigmoid(near_logits[2]), 0.8);       // 6 cm beyond the handle
  // The soft minimum stays within τ·log(points) of the true nearest distance (6 cm).
  EXPECT_NEAR(near_logits[2] / options.gain + options.threshold, 0.06, 0.005 * std::log(41.0));
  const auto f = [&](const Vector6d& x) {
    std::vector<double> l;
    h.Evaluate({x}, &l, nullptr);
    return l[0];
  };
  Vector6d g = grasp_at(0.03);
  g.tail<3>() << 2.9, 0.2, -0.4;
  std::vector<double> l1;
  std::vector<Vector6d> g1;
  h.Evaluate({g}, &l1, &g1);
  EXPECT_LT((g1[0] - NumericGradient(f, g)).norm(), 1e-5 * g1[0].norm());
  // Beside the handle's middle the pull is away from the handle, across it (+y), not along it.
  std::vector<Vector6d> beside;
  h.Evaluate({grasp_at(-0.1) + (Vector6d() << 0, 0.01, 0, 0, 0, 0).finished()}, &l1, &beside);
  EXPECT_GT(beside[0](1), 0.9 * beside[0].head<3>().norm());
}

TEST(HandoverClassifier, UnknownOrEmptyPartIsAnInputError) {
  const PartCloud cloud = HammerCloud();
  EXPECT_THROW(HandoverClassifier(cloud.points, cloud.labels, cloud.names, "blade", 0.1, {}),
               InputError);
  std::vector<int32_t> none(cloud.points.size(), 0);
  EXPECT_THROW(HandoverClassifier(cloud.points, none, cloud.names, "handle", 0.1, {}), InputError);
}

}  // namespace
}  // namespace gf
