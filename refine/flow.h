// GraspFlow (Eq. 7 of the paper) and its baselines on a set of classifiers.
//
// Classifiers are combined by their product: P(g) = ∏ᵢ σ(lᵢ(g)), the discriminator logit is
// d = log P − log(1 − P) (= l for a single classifier), and r = (1 − P)/P = e^(−d). The flow
// g ← g − η ∇g f′(r(g)) + √(2γη) ξ becomes g ← g + η s(d) ∇d + √(2γη) ξ with s = 1 (KL),
// s = σ(−d) (logD: the velocity is ∇ log P, the sum of the classifiers' log-sigmoid gradients) and
// s = σ(d) (JS). ∇d = Σᵢ wᵢ ∇lᵢ with wᵢ = σ(−lᵢ)/(1 − P) ∈ [0, 1]. Translation and rotation have
// their own η; ξ ~ N(0, I) is keyed by (seed, grasp, step), so results do not depend on threads.
// A classifier may have a feasible set whose edge is a cliff of its score (E's reachable grasps);
// with `constrain` a grasp inside it stays inside: a step that leaves it is slid along the edge
// (`boundary` "slide") or halved, else dropped (Langevin dynamics with a rejecting boundary; the
// density is the product restricted to the set),
// and inside the set that classifier's share of ∇d is scaled by `inside_gradient_scale`.
// With KL the chain's stationary density is ∝ exp(d(g)/γ) in the coordinates g = (t, rpy).
//
// Baselines: GraspNet's gradient ascent on d with step multiplier min(max_step/‖∇_t d‖, 1) (the
// translation moves at most 1 cm a step), and Metropolis–Hastings with uniform ±2 cm / ±0.02 rad
// proposals accepted with probability min(1, P′/max(P, 1e-4)).
#pragma once

#include "refine/classifier.h"

#include <cstdint>
#include <string>
#include <vector>

namespace gf {

class OptionRegistry;

enum class Divergence { kKL, kLogD, kJS };
// "KL", "logD", "JS" (case-insensitive); throws std::invalid_argument otherwise.
Divergence ParseDivergence(const std::string& text);

// What a step that would leave a feasible set becomes (FlowOptions::boundary).
enum class Boundary { kHalve, kSlide };
// "halve", "slide"; throws std::invalid_argument otherwise.
Boundary ParseBoundary(const std::string& text);

struct FlowOptions {
  std::string method = "graspflow";  // graspflow | graspnet | mh
  std::string divergence = "KL";
  int steps = 50;  // flow and GraspNet steps (the paper's T)
  // Step sizes for this project's units (m, rad), chosen for the grasp-frame classifier on
  // validation objects (docs/refine.md, *Step sizes*; 5× those of the object-frame one).
  double eta_translation = 5e-5;
  double eta_rotation = 5e-4;
  double gamma = 1e-4;              // noise temperature γ
  double graspnet_max_step = 0.01;  // m, GraspNet's cap on the translation step
  double mh_translation = 0.02;     // m, half-width of the uniform proposal per axis
  double mh_rotation = 0.02;        // rad, per Euler angle
  int mh_steps = 135;               // MH iterations (the paper: 135 against 50 flow steps)
  uint64_t seed = 0;
  // GraspFlow keeps a grasp inside the feasible set of each classifier that has one (E: the
  // reachable grasps) once it is there: a step that would leave it is halved, and dropped when the
  // half step leaves it too. Grasps outside still follow the gradient of the infeasible score.
  bool constrain = true;
  // With `constrain`, the share of such a classifier's gradient the flow follows while the grasp is
  // inside the set(s): 1 is the plain product gradient; at 1, E's manipulability pull turned grasps
  // by 2–5° where S could not tell and cost 3.5 points of stability on training objects, at 0.25
  // and 0 none (docs/refine.md, "Composing S and E"). The reference code likewise gives each
  // classifier its own step size.
  double inside_gradient_scale = 0.25;
  // With `constrain`, what a step that would leave a feasible set becomes: "halve" (half the step
  // if that stays inside, else none) or "slide" (first the step with its outward part removed —
  // the part along the violated classifier's ExitGradients at the landing point, in the metric of
  // the step sizes — then half of the step, else none): a grasp at the table's edge then keeps
  // moving along it instead of stopping.
  std::string boundary = "halve";
  // Which iterate each grasp returns: "last" (the paper's: the chain's state after `steps`) or
  // "best" (the one of steps 0..T the classifiers together score highest, the start included, the
  // earlier of equals). The flow's own path does not change; only what it hands back. On the
  // study's validation objects, S's score fell over the 30 steps for 95 of 200 robot grasps, and
  // those grasps lost stability (docs/refine.md, *The best iterate*).
  std::string keep = "best";
  bool trajectories = false;  // record g after every step
  // Record every step's classifier logits and gradients (and g), for the diagnosis of how the
  // classifiers pull (gf-refine: <out>_trace.csv; gf-evaluate --trace: trace.md).
  bool trace = false;
  void Check() const;
  void Register(OptionRegistry* registry);
};

// The classifiers' logits for a batch: logits[c][i] of classifier c, grasp i.
struct ScoreBatch {
  std::vector<std::vector<double>> logits;
  std::vector<std::vector<Vector6d>> gradients;  // empty unless asked for
};
ScoreBatch ScoreGrasps(const std::vector<const GraspClassifier*>& classifiers,
                       const std::vector<Vector6d>& grasps,
                       bool with_gradients);

// For one grasp: log P, d and (optionally) ∇d from the classifiers' logits and gradients.
struct Combined {
  double log_p = 0.0;
  double d = 0.0;
  Vector6d grad_d = Vector6d::Zero();
  std::vector<double> weights;  // wᵢ of ∇d = Σ wᵢ∇lᵢ, one per classifier (with gradients only)
};
Combined Combine(const ScoreBatch& scores, size_t grasp);

struct FlowResult {
  std::vector<Vector6d> grasps;
  std::vector<std::vector<Vector6d>> trajectory;  // [step][grasp], steps + 1 entries when recorded
  ScoreBatch final_scores;                        // without gradients
  // With options.trace: the scores with gradients that GraspFlow or GraspNet stepped on at each
  // step, then final_scores — steps + 1 entries, aligned with `trajectory` (MH: final_scores only).
  std::vector<ScoreBatch> trace;
  int64_t gradient_evaluations = 0;  // batch evaluations with gradients
  int64_t forward_evaluations = 0;   // batch evaluations without gradients
  double acceptance = 0.0;           // MH acceptance rate
  int64_t halved_steps = 0;          // constrain: steps halved at a feasible set's edge
  int64_t dropped_steps = 0;         // constrain: steps dropped there
  int64_t slid_steps = 0;            // constrain, boundary "slide": steps slid along the edge
  // keep "best": the step each returned grasp was taken from (0: the start; `steps`: the last).
  std::vector<int> kept_step;
  double seconds = 0.0;
};

FlowResult RunGraspFlow(const std::vector<const GraspClassifier*>& classifiers,
                        const std::vector<Vector6d>& initial,
                        const FlowOptions& options);
FlowResult RunGraspNetAscent(const std::vector<const GraspClassifier*>& classifiers,
                             const std::vector<Vector6d>& initial,
                             const FlowOptions& options);
FlowResult RunMetropolis(const std::vector<const GraspClassifier*>& classifiers,
                         const std::vector<Vector6d>& initial,
                         const FlowOptions& options);
// Dispatches on options.method.
FlowResult RunRefinement(const std::vector<const GraspClassifier*>& classifiers,
                         const std::vector<Vector6d>& initial,
                         const FlowOptions& options);

}  // namespace gf
