#include "refine/flow.h"

#include "core/options.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

namespace gf {
namespace {

double NormalCdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

// Kolmogorov–Smirnov distance of samples from N(mean, sd).
double KsDistance(std::vector<double> x, double mean, double sd) {
  std::sort(x.begin(), x.end());
  double d = 0.0;
  const double n = static_cast<double>(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    const double F = NormalCdf((x[i] - mean) / sd);
    d = std::max({d, std::abs(F - i / n), std::abs(F - (i + 1) / n)});
  }
  return d;
}

std::vector<Vector6d> Start(int n, const Vector6d& g) { return std::vector<Vector6d>(n, g); }

// With KL the flow is Langevin dynamics whose stationary density is ∝ exp(d/γ). A Gaussian logit
// l = −½ Σ ((g − μ)/σ)² then gives N(μ, σ²γ) per coordinate: compare the empirical distribution
// (one sample per independent chain) with it by Kolmogorov–Smirnov and by its moments.
TEST(GraspFlow, KlStationaryDistributionMatchesTheTargetDensity) {
  LogisticField field;
  field.mean << 0.10, -0.05, 0.20, 0.3, -0.2, 1.0;
  field.sigma << 1.0, 2.0, 1.0, 10.0, 10.0, 10.0;  // target sd = σ√γ: 1 cm, 2 cm, 1 cm, 0.1 rad
  const AnalyticClassifier classifier(field);
  FlowOptions options;
  options.keep = "last";  // the chain's own state
  options.gamma = 1e-4;
  options.eta_translation = 2e-2;  // effective Langevin step ηγ = 2e-6 m² (target variance 1e-4)
  options.eta_rotation = 2.0;      // ηγ = 2e-4 rad² (variance 1e-2)
  options.steps = 1500;
  options.seed = 11;
  const int n = 1500;
  Vector6d start;
  start << 0.0, 0.0, 0.0, 0.0, 0.0, 0.0;
  const FlowResult result = RunGraspFlow({&classifier}, Start(n, start), options);
  const double ks_critical = 1.95 / std::sqrt(double(n));  // α = 0.001
  for (int k = 0; k < 6; ++k) {
    std::vector<double> x;
    for (const Vector6d& g : result.grasps) x.push_back(g[k]);
    const double sd = field.sigma[k] * std::sqrt(options.gamma);
    const double mean = std::accumulate(x.begin(), x.end(), 0.0) / n;
    double var = 0.0;
    for (double v : x) var += (v - mean) * (v - mean);
    var /= n - 1;
    EXPECT_LT(KsDistance(x, field.mean[k], sd), ks_critical) << "coordinate " << k;
    EXPECT_NEAR(mean, field.mean[k], 4.0 * sd / std::sqrt(double(n))) << "coordinate " << k;
    EXPECT_NEAR(var / (sd * sd), 1.0, 0.12) << "coordinate " << k;
  }
}

// The same chain with the wrong temperature must fail the test: the check has teeth.
TEST(GraspFlow, StatisticalTestRejectsAWrongTemperature) {
  LogisticField field;
  field.sigma << 1.0, -1, -1, -1, -1, -1;
  const AnalyticClassifier classifier(field);
  FlowOptions options;
  options.keep = "last";  // the chain's own state
  options.gamma = 2e-4;   // twice the variance of the N(0, 1e-4) the test assumes
  options.eta_translation = 1e-2;
  options.eta_rotation = 0.0;
  options.steps = 1500;
  const int n = 1000;
  const FlowResult result = RunGraspFlow({&classifier}, Start(n, Vector6d::Zero()), options);
  std::vector<double> x;
  for (const Vector6d& g : result.grasps) x.push_back(g[0]);
  EXPECT_GT(KsDistance(x, 0.0, 0.01), 1.95 / std::sqrt(double(n)));
}

TEST(GraspFlow, MovesGraspsIntoTheHighProbabilityRegion) {
  // A logistic field rising along x: p = σ(200 (x − 0.03)), plus an independent one in yaw.
  LogisticField a, b;
  a.name = "A";
  a.slope[0] = 200.0;
  a.mean[0] = 0.03;
  b.name = "B";
  b.slope[5] = 10.0;
  b.mean[5] = 0.2;
  const AnalyticClassifier ca(a), cb(b);
  for (const char* divergence : {"KL", "logD", "JS"}) {
    FlowOptions options;
    options.divergence = divergence;
    options.steps = 50;
    // JS moves by σ(d)·∇d: slow while P is small, so it gets larger steps.
    const double scale = std::string(divergence) == "JS" ? 20.0 : 1.0;
    options.eta_translation = 1e-5 * scale;
    options.eta_rotation = 2e-3 * scale;
    // JS's velocity σ(d)∇d vanishes where the classifiers reject outright: start at P ≈ 0.01.
    Vector6d g0 = Vector6d::Zero();
    g0[0] = 0.015;
    g0[5] = 0.1;
    const std::vector<Vector6d> start = Start(20, g0);
    const ScoreBatch before = ScoreGrasps({&ca, &cb}, start, false);
    const FlowResult result = RunGraspFlow({&ca, &cb}, start, options);
    for (size_t i = 0; i < start.size(); ++i) {
      EXPECT_LT(Combine(before, i).log_p, std::log(0.02));
      EXPECT_GT(Combine(result.final_scores, i).log_p, std::log(0.5)) << divergence;
      EXPECT_GT(result.grasps[i][0], 0.03);
    }
    EXPECT_EQ(result.gradient_evaluations, 50);
  }
}

// Two bumps along x (σ = 1 cm, peak logit 4) at 0 and 2 cm: by symmetry their product peaks at
// x = 1 cm, y = 0, where both hold (logit 3.5). Grasps start where A holds and B does not; the flow
// must reach the product's mode and keep A satisfied all along (composition without loss).
TEST(GraspFlow, ComposedBumpsReachTheProductModeWithoutLeavingTheFirst) {
  LogisticField a, b;
  a.name = "A";
  a.offset = 4.0;
  a.sigma[0] = a.sigma[1] = 0.01;
  b = a;
  b.name = "B";
  b.mean[0] = 0.02;
  const AnalyticClassifier ca(a), cb(b);
  FlowOptions options;
  options.steps = 300;
  options.gamma = 1e-7;
  options.trace = true;
  std::vector<Vector6d> start;
  for (int i = 0; i < 16; ++i) {
    Vector6d g = Vector6d::Zero();
    g[0] = -0.01;
    g[1] = 0.004 * (i % 4 - 1.5) / 1.5;  // y in ±4 mm
    start.push_back(g);
  }
  const ScoreBatch before = ScoreGrasps({&ca, &cb}, start, false);
  const FlowResult result = RunGraspFlow({&ca, &cb}, start, options);
  ASSERT_EQ(result.trace.size(), 301u);
  for (size_t i = 0; i < start.size(); ++i) {
    EXPECT_GT(before.logits[0][i], 3.0);
    EXPECT_LT(before.logits[1][i], 0.0);
    EXPECT_NEAR(result.grasps[i][0], 0.01, 1e-3) << i;
    EXPECT_NEAR(result.grasps[i][1], 0.0, 1e-3) << i;
    EXPECT_GT(result.final_scores.logits[1][i], 3.0);
    for (const ScoreBatch& step : result.trace) EXPECT_GT(step.logits[0][i], 3.0) << i;
  }
}

// A classifier with a feasible set whose edge is a cliff, like E: inside (x < 1 cm) its logit rises
// with x (E's manipulability wants more), outside it is −5 less the distance (E's slope back).
class CliffClassifier : public GraspClassifier {
 public:
  const std::string& name() const override { return name_; }
  void Evaluate(const std::vector<Vector6d>& grasps,
                std::vector<double>* logits,
                std::vector<Vector6d>* gradients) const override {
    logits->resize(grasps.size());
    if (gradients != nullptr) gradients->assign(grasps.size(), Vector6d::Zero());
    for (size_t i = 0; i < grasps.size(); ++i) {
      const double x = grasps[i][0];
      const bool inside = x < kEdge;
      (*logits)[i] = inside ? 200.0 * x : -5.0 - 100.0 * (x - kEdge);
      if (gradients != nullptr) (*gradients)[i][0] = inside ? 200.0 : -100.0;
    }
  }
  bool HasFeasibleSet() const override { return true; }
  void Feasible(const std::vector<Vector6d>& grasps, std::vector<char>* inside) const override {
    inside->resize(grasps.size());
    for (size_t i = 0; i < grasps.size(); ++i) (*inside)[i] = grasps[i][0] < kEdge;
  }
  void ExitGradients(const std::vector<Vector6d>& grasps,
                     std::vector<Vector6d>* gradients) const override {
    gradients->assign(grasps.size(), Vector6d::Unit(0));  // outward is +x
  }
  static constexpr double kEdge = 0.01;

 private:
  std::string name_ = "C";
};

// Whether grasp i, once inside the cliff classifier's set, ever stepped out of it.
bool LeftTheSet(const std::vector<std::vector<Vector6d>>& trajectory, size_t i) {
  bool was_inside = false;
  for (const std::vector<Vector6d>& step : trajectory) {
    const bool inside = step[i][0] < CliffClassifier::kEdge;
    if (was_inside && !inside) return true;
    was_inside = was_inside || inside;
  }
  return false;
}

// The gradient of the cliff classifier pushes grasps over its edge, where their product collapses;
// with `constrain` a grasp inside never leaves, so the flow (following the whole gradient inside,
// inside_gradient_scale 1) ends just inside the edge, and grasps that start outside are pulled in
// and then stay.
TEST(GraspFlow, ConstrainKeepsGraspsInsideAFeasibleSet) {
  LogisticField wide;  // a gentle bump that holds over the whole range
  wide.offset = 3.0;
  wide.sigma[0] = 0.05;
  const AnalyticClassifier a(wide);
  const CliffClassifier cliff;
  std::vector<Vector6d> start(12, Vector6d::Zero());
  for (size_t i = 0; i < start.size(); ++i) start[i][0] = i < 8 ? -0.01 + 0.002 * i : 0.02;
  FlowOptions options;
  options.keep = "last";  // the chain's own state
  options.steps = 200;
  options.eta_translation = 2e-6;  // 0.4 mm a step inside, 0.2 mm back from outside
  options.gamma = 1e-6;
  options.trace = true;
  options.inside_gradient_scale = 1.0;
  const FlowResult kept = RunGraspFlow({&a, &cliff}, start, options);
  EXPECT_GT(kept.halved_steps + kept.dropped_steps, 0);
  for (size_t i = 0; i < start.size(); ++i) {
    EXPECT_LT(kept.grasps[i][0], CliffClassifier::kEdge) << i;
    EXPECT_GT(kept.grasps[i][0], CliffClassifier::kEdge - 0.002) << i;
    EXPECT_FALSE(LeftTheSet(kept.trajectory, i)) << "grasp " << i;
  }
  // Without the constraint the same flow ends with grasps over the edge.
  options.constrain = false;
  const FlowResult free = RunGraspFlow({&a, &cliff}, start, options);
  int outside = 0;
  for (const Vector6d& g : free.grasps) outside += g[0] >= CliffClassifier::kEdge;
  EXPECT_GT(outside, 0);
  EXPECT_EQ(free.halved_steps + free.dropped_steps, 0);
}

// With inside_gradient_scale 0 the cliff classifier only bounds the flow inside its set: grasps
// there follow the bump alone towards its mode at x = 0, grasps outside are pulled in by the
// cliff's slope, and none leaves the set.
TEST(GraspFlow, InsideItsSetAConstraintBoundsButDoesNotSteer) {
  LogisticField bump;
  bump.offset = 3.0;
  bump.sigma[0] = 0.01;
  const AnalyticClassifier a(bump);
  const CliffClassifier cliff;
  std::vector<Vector6d> start(6, Vector6d::Zero());
  for (size_t i = 0; i < start.size(); ++i) start[i][0] = i < 4 ? -0.008 + 0.004 * i : 0.02;
  FlowOptions options;
  options.keep = "last";  // the chain's own state
  options.steps = 400;
  // The cliff's p = 0.5 at x = 0 makes 1 − P large, so the bump's weight there is ~0.09: larger
  // steps.
  options.eta_translation = 1e-4;
  options.gamma = 1e-7;
  options.trajectories = true;
  options.inside_gradient_scale = 0.0;
  const FlowResult result = RunGraspFlow({&a, &cliff}, start, options);
  for (size_t i = 0; i < start.size(); ++i) {
    EXPECT_NEAR(result.grasps[i][0], 0.0, 1e-3) << i;  // the bump's mode, not the cliff's edge
    EXPECT_FALSE(LeftTheSet(result.trajectory, i)) << "grasp " << i;
  }
}

// A bump whose mode (x 3 cm, y 2 cm) lies outside the cliff's set (x < 1 cm): the constrained
// optimum is on the edge at y = 2 cm. With boundary "halve" a grasp that reaches the edge stops,
// since every step it takes points partly outward; with "slide" the outward part is removed and it
// moves along the edge to the constrained optimum, never leaving the set.
TEST(GraspFlow, SlideMovesAlongTheEdgeOfAFeasibleSet) {
  LogisticField bump;
  bump.offset = 3.0;
  bump.mean[0] = 0.03;
  bump.mean[1] = 0.02;
  bump.sigma[0] = 0.01;
  bump.sigma[1] = 0.01;
  const AnalyticClassifier a(bump);
  const CliffClassifier cliff;
  std::vector<Vector6d> start(4, Vector6d::Zero());
  for (size_t i = 0; i < start.size(); ++i) {
    start[i][0] = 0.009 - 0.001 * i;
    start[i][1] = -0.01;
  }
  FlowOptions options;
  options.keep = "last";  // the chain's own state
  options.steps = 400;
  options.eta_translation = 2e-6;  // ~0.6 mm a step at the start
  options.gamma = 1e-7;
  options.trajectories = true;
  options.inside_gradient_scale = 0.0;
  options.boundary = "halve";
  const FlowResult halved = RunGraspFlow({&a, &cliff}, start, options);
  options.boundary = "slide";
  const FlowResult slid = RunGraspFlow({&a, &cliff}, start, options);
  EXPECT_GT(slid.slid_steps, 0);
  EXPECT_EQ(halved.slid_steps, 0);
  for (size_t i = 0; i < start.size(); ++i) {
    EXPECT_LT(halved.grasps[i][1], 0.0) << i;  // stuck near where it met the edge
    EXPECT_NEAR(slid.grasps[i][1], 0.02, 1e-3) << i;
    EXPECT_LT(slid.grasps[i][0], CliffClassifier::kEdge) << i;
    EXPECT_GT(slid.grasps[i][0], CliffClassifier::kEdge - 1e-3) << i;
    EXPECT_FALSE(LeftTheSet(slid.trajectory, i)) << "grasp " << i;
  }
}

TEST(GraspFlow, SameSeedSameResultAndTrajectories) {
  LogisticField field;
  field.slope << 10, 0, 0, 0, 0, 1;
  const AnalyticClassifier c(field);
  FlowOptions options;
  options.gamma = 1.0;
  options.steps = 5;
  options.trajectories = true;
  const FlowResult a = RunGraspFlow({&c}, Start(4, Vector6d::Zero()), options);
  const FlowResult b = RunGraspFlow({&c}, Start(4, Vector6d::Zero()), options);
  ASSERT_EQ(a.trajectory.size(), 6u);
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ(a.grasps[i], b.grasps[i]);
  EXPECT_NE(a.grasps[0], a.grasps[1]);  // independent noise per grasp
  options.seed = 1;
  const FlowResult c2 = RunGraspFlow({&c}, Start(4, Vector6d::Zero()), options);
  EXPECT_NE(a.grasps[0], c2.grasps[0]);
}

// keep "best": each grasp comes back as its highest-scoring iterate, with that iterate's scores,
// and the chain's own path is unchanged. A hot chain started at a bump's peak wanders down it, so
// "last" returns lower scores than the start and "best" never does.
TEST(GraspFlow, KeepBestReturnsEachGraspsHighestScoringIterate) {
  LogisticField field;
  field.offset = 4.0;
  field.mean << 0.05, 0.0, 0.0, 0.0, 0.0, 0.5;
  field.sigma << 0.01, 0.01, 0.01, -1, -1, 0.1;
  const AnalyticClassifier c(field);
  const std::vector<Vector6d> start = Start(40, field.mean);
  const double log_p_start = Combine(ScoreGrasps({&c}, start, false), 0).log_p;
  for (const char* method : {"graspflow", "graspnet", "mh"}) {
    FlowOptions options;
    options.method = method;
    options.steps = 20;
    options.mh_steps = 20;
    options.gamma = 0.05;  // the flow's noise dwarfs its pull
    options.eta_translation = 1e-4;
    options.eta_rotation = 1e-3;
    options.mh_translation = 0.01;
    options.mh_rotation = 0.1;
    options.graspnet_max_step = 0.02;
    options.trajectories = true;
    options.seed = 5;
    options.keep = "last";
    const FlowResult last = RunRefinement({&c}, start, options);
    options.keep = "best";
    const FlowResult best = RunRefinement({&c}, start, options);
    ASSERT_EQ(best.trajectory.size(), last.trajectory.size()) << method;
    EXPECT_EQ(best.trajectory.back(), last.trajectory.back()) << method;  // the same path
    ASSERT_EQ(best.kept_step.size(), start.size());
    const ScoreBatch rescored = ScoreGrasps({&c}, best.grasps, false);
    int fell = 0;
    for (size_t i = 0; i < start.size(); ++i) {
      fell += Combine(last.final_scores, i).log_p < log_p_start - 1e-9;
      const double kept = Combine(best.final_scores, i).log_p;
      EXPECT_NEAR(kept, Combine(rescored, i).log_p, 1e-12) << method << " " << i;
      EXPECT_GE(kept, log_p_start) << method << " " << i;
      const int step = best.kept_step[i];
      ASSERT_GE(step, 0);
      ASSERT_LT(step, static_cast<int>(best.trajectory.size()));
      EXPECT_EQ(best.grasps[i], best.trajectory[step][i]) << method << " " << i;
      for (const std::vector<Vector6d>& at : best.trajectory) {
        EXPECT_GE(kept, Combine(ScoreGrasps({&c}, {at[i]}, false), 0).log_p - 1e-12);
      }
    }
    if (std::string(method) != "graspnet") {
      EXPECT_GT(fell, 10) << method;
    }
  }
  FlowOptions bad;
  bad.keep = "first";
  EXPECT_THROW(bad.Check(), OptionError);
}

TEST(Combine, ProductOfClassifiersAndBoundedWeights) {
  ScoreBatch s;
  s.logits = {{2.0}, {-1.0}};
  Vector6d g1 = Vector6d::Unit(0), g2 = Vector6d::Unit(1);
  s.gradients = {{g1}, {g2}};
  const Combined c = Combine(s, 0);
  const double p = 1 / (1 + std::exp(-2.0)) / (1 + std::exp(1.0));
  EXPECT_NEAR(c.log_p, std::log(p), 1e-12);
  EXPECT_NEAR(c.d, std::log(p / (1 - p)), 1e-12);
  // ∇d = ∇log P / (1 − P), with ∇log P = Σ σ(−lᵢ) ∇lᵢ.
  EXPECT_NEAR(c.grad_d[0], (1 / (1 + std::exp(2.0))) / (1 - p), 1e-12);
  EXPECT_NEAR(c.grad_d[1], (1 / (1 + std::exp(-1.0))) / (1 - p), 1e-12);
  // A single classifier: d is its logit, even when saturated.
  ScoreBatch one;
  one.logits = {{60.0}};
  one.gradients = {{g1}};
  EXPECT_NEAR(Combine(one, 0).d, 60.0, 1e-6);
  EXPECT_NEAR(Combine(one, 0).grad_d[0], 1.0, 1e-6);
}

// Metropolis–Hastings with its symmetric proposal samples the density ∝ P(g). With a logit far
// below 0, σ(l) = e^l to 1e-5, so l = −12 − ½ Σ ((g − μ)/σ)² makes P ∝ N(μ, σ²): the chains'
// last states (one sample per independent chain) must follow it. A floor on P in the acceptance
// ratio (the rule before) left chains whose P is under the floor nearly frozen at their start.
TEST(Baselines, MetropolisSamplesAKnownDensity) {
  LogisticField field;
  field.offset = -12.0;
  field.mean << 0.10, -0.05, 0.20, 0.3, -0.2, 1.0;
  field.sigma << 0.02, 0.01, 0.02, 0.02, 0.03, 0.02;
  const AnalyticClassifier c(field);
  FlowOptions options;
  options.keep = "last";  // the chain's own state
  options.mh_steps = 400;
  options.seed = 11;
  const int n = 2000;
  const FlowResult mh = RunMetropolis({&c}, Start(n, field.mean), options);
  for (int k = 0; k < 6; ++k) {
    std::vector<double> x;
    for (const Vector6d& g : mh.grasps) x.push_back(g[k]);
    EXPECT_LT(KsDistance(x, field.mean[k], field.sigma[k]), 0.05) << "coordinate " << k;
  }
  EXPECT_GT(mh.acceptance, 0.2);
}

TEST(Baselines, GradientAscentAndMetropolisImproveTheAnalyticScore) {
  LogisticField field;
  field.offset = 2.0;
  field.mean << 0.05, 0.0, 0.0, 0.0, 0.0, 0.5;
  field.sigma << 0.02, 0.02, 0.02, -1, -1, 1.0;
  const AnalyticClassifier c(field);
  std::vector<Vector6d> start;
  for (int i = 0; i < 30; ++i) {
    Vector6d g = Vector6d::Zero();
    g[0] = -0.02;
    g[1] = -0.06 + 0.004 * i;
    start.push_back(g);
  }
  const ScoreBatch before = ScoreGrasps({&c}, start, false);
  FlowOptions options;
  options.steps = 20;
  const FlowResult ascent = RunGraspNetAscent({&c}, start, options);
  options.mh_steps = 135;
  options.seed = 4;
  const FlowResult mh = RunMetropolis({&c}, start, options);
  double mean_before = 0, mean_ascent = 0, mean_mh = 0;
  for (size_t i = 0; i < start.size(); ++i) {
    mean_before += Combine(before, i).log_p / start.size();
    mean_ascent += Combine(ascent.final_scores, i).log_p / start.size();
    mean_mh += Combine(mh.final_scores, i).log_p / start.size();
  }
  EXPECT_GT(mean_ascent, std::log(0.8));
  EXPECT_GT(mean_mh, mean_before + 1.0);
  EXPECT_GT(mh.acceptance, 0.01);
  EXPECT_LT(mh.acceptance, 1.0);
  EXPECT_EQ(mh.forward_evaluations, 137);
  // The ascent never moves a translation by more than 1 cm per step.
  options.steps = 1;
  options.trajectories = true;
  LogisticField steep;
  steep.slope[0] = 1e4;
  const AnalyticClassifier cs(steep);
  const FlowResult one = RunGraspNetAscent({&cs}, {Vector6d::Zero()}, options);
  EXPECT_NEAR(one.grasps[0][0], 0.01, 1e-12);
}

}  // namespace
}  // namespace gf
