#include "refine/flow.h"

#include "core/options.h"
#include "core/progress.h"
#include "core/rng.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace gf {
namespace {

// The noise generator of grasp i at step k.
Rng StepRng(uint64_t seed, const char* what, size_t grasp, int step) {
  return Rng(seed, HashString(what), (static_cast<uint64_t>(grasp) << 32) | uint32_t(step));
}

void Record(const FlowOptions& options, const std::vector<Vector6d>& g, FlowResult* result) {
  if (options.trajectories || options.trace) result->trajectory.push_back(g);
}

void RecordScores(const FlowOptions& options, const ScoreBatch& scores, FlowResult* result) {
  if (options.trace) result->trace.push_back(scores);
}

// FlowOptions::keep "best": each grasp's highest-scoring iterate so far by log P, with its logits,
// so that handing it back costs no evaluation.
class BestIterates {
 public:
  explicit BestIterates(const FlowOptions& options) : enabled_(options.keep == "best") {}

  void Offer(const std::vector<Vector6d>& grasps, const ScoreBatch& scores, int step) {
    if (!enabled_) return;
    if (grasps_.empty()) {  // the first offer is taken whatever its scores
      grasps_ = grasps;
      scores_.logits = scores.logits;
      log_p_.assign(grasps.size(), -std::numeric_limits<double>::infinity());
      step_.assign(grasps.size(), step);
    }
    for (size_t i = 0; i < grasps.size(); ++i) {
      const double log_p = Combine(scores, i).log_p;
      if (!(log_p > log_p_[i])) continue;  // the earlier of equals
      grasps_[i] = grasps[i];
      log_p_[i] = log_p;
      for (size_t c = 0; c < scores.logits.size(); ++c) scores_.logits[c][i] = scores.logits[c][i];
      step_[i] = step;
    }
  }

  // result->grasps and final_scores become the best iterates (the trajectory and trace stay the
  // chain's own).
  void Apply(FlowResult* result) const {
    if (!enabled_ || grasps_.empty()) return;
    result->grasps = grasps_;
    result->final_scores.logits = scores_.logits;
    result->kept_step = step_;
  }

 private:
  bool enabled_;
  std::vector<Vector6d> grasps_;
  ScoreBatch scores_;
  std::vector<double> log_p_;
  std::vector<int> step_;
};

void Finish(const std::vector<const GraspClassifier*>& classifiers,
            const FlowOptions& options,
            std::chrono::steady_clock::time_point start,
            int last_step,
            BestIterates* best,
            FlowResult* result) {
  result->final_scores = ScoreGrasps(classifiers, result->grasps, false);
  ++result->forward_evaluations;
  RecordScores(options, result->final_scores, result);
  best->Offer(result->grasps, result->final_scores, last_step);
  best->Apply(result);
  result->seconds = SecondsSince(start);
}

// The grasps inside every classifier's feasible set (all of them when no classifier has one);
// `each`, when given, receives each constraint's own verdicts.
std::vector<char> InsideAll(const std::vector<const GraspClassifier*>& constraints,
                            const std::vector<Vector6d>& grasps,
                            std::vector<std::vector<char>>* each = nullptr) {
  std::vector<char> inside(grasps.size(), 1), own;
  if (each != nullptr) each->resize(constraints.size());
  for (size_t c = 0; c < constraints.size(); ++c) {
    std::vector<char>& one = each != nullptr ? (*each)[c] : own;
    constraints[c]->Feasible(grasps, &one);
    for (size_t i = 0; i < grasps.size(); ++i) inside[i] = inside[i] && one[i];
  }
  return inside;
}

// The step with its first-order outward part removed: the part along the set's exit gradient n
// at the point the step leaves it for, measured in the metric of the step sizes (a step is η∘v,
// so the outward direction is η∘n). A step that does not go outward is kept.
Vector6d SlideAlongEdge(const Vector6d& step, const Vector6d& exit_gradient, const Vector6d& eta) {
  const double along = step.dot(exit_gradient);
  const Vector6d normal = eta.cwiseProduct(exit_gradient);
  const double norm = exit_gradient.dot(normal);
  if (!(along > 0.0) || !(norm > 0.0)) return step;
  return step - (along / norm) * normal;
}

// Boundary kSlide for the grasps in `retry` (inside the sets, their proposals outside): each
// step with its outward part removed for every set its proposal leaves (`feasible`: the
// proposals' verdicts per constraint). Moves the grasps whose slid step stays inside; returns the
// others.
std::vector<size_t> SlideAtEdge(const std::vector<const GraspClassifier*>& constraints,
                                const FlowOptions& options,
                                const std::vector<std::vector<char>>& feasible,
                                const std::vector<Vector6d>& proposals,
                                const std::vector<size_t>& retry,
                                std::vector<Vector6d>* grasps,
                                FlowResult* result) {
  Vector6d eta;
  eta << Eigen::Vector3d::Constant(options.eta_translation),
      Eigen::Vector3d::Constant(options.eta_rotation);
  std::vector<Vector6d> steps;
  for (size_t i : retry) steps.push_back(proposals[i] - (*grasps)[i]);
  for (size_t c = 0; c < constraints.size(); ++c) {
    std::vector<size_t> left;  // positions in `retry` whose proposal leaves set c
    std::vector<Vector6d> at;
    for (size_t k = 0; k < retry.size(); ++k) {
      if (feasible[c][retry[k]]) continue;
      left.push_back(k);
      at.push_back(proposals[retry[k]]);
    }
    if (left.empty()) continue;
    std::vector<Vector6d> gradients;
    constraints[c]->ExitGradients(at, &gradients);
    for (size_t j = 0; j < left.size(); ++j) {
      steps[left[j]] = SlideAlongEdge(steps[left[j]], gradients[j], eta);
    }
  }
  std::vector<Vector6d> slid;
  for (size_t k = 0; k < retry.size(); ++k) slid.push_back((*grasps)[retry[k]] + steps[k]);
  const std::vector<char> slid_lands = InsideAll(constraints, slid);
  std::vector<size_t> still;
  for (size_t k = 0; k < retry.size(); ++k) {
    if (slid_lands[k]) {
      (*grasps)[retry[k]] = slid[k];
      ++result->slid_steps;
    } else {
      still.push_back(retry[k]);
    }
  }
  return still;
}

// Applies the proposed steps (from grasps to proposals) under the constraints: a grasp inside
// the sets takes its step if it stays inside, else (boundary kSlide) the step slid along the
// edge of each set it would leave if that stays inside, else half of the step if that does, else
// stays; a grasp outside takes its step and is inside from then on if it lands there.
void StepWithin(const std::vector<const GraspClassifier*>& constraints,
                const FlowOptions& options,
                Boundary boundary,
                const std::vector<Vector6d>& proposals,
                std::vector<Vector6d>* grasps,
                std::vector<char>* inside,
                FlowResult* result) {
  std::vector<std::vector<char>> feasible;
  const std::vector<char> lands = InsideAll(constraints, proposals, &feasible);
  std::vector<size_t> retry;
  for (size_t i = 0; i < proposals.size(); ++i) {
    if ((*inside)[i] && !lands[i]) {
      retry.push_back(i);
      continue;
    }
    (*grasps)[i] = proposals[i];
    (*inside)[i] = lands[i];
  }
  if (boundary == Boundary::kSlide && !retry.empty()) {
    retry = SlideAtEdge(constraints, options, feasible, proposals, retry, grasps, result);
  }
  std::vector<Vector6d> halves;
  for (size_t i : retry) halves.push_back(0.5 * ((*grasps)[i] + proposals[i]));
  const std::vector<char> half_lands = InsideAll(constraints, halves);
  for (size_t k = 0; k < retry.size(); ++k) {
    if (half_lands[k]) {
      (*grasps)[retry[k]] = halves[k];
      ++result->halved_steps;
    } else {
      ++result->dropped_steps;
    }
  }
}

}  // namespace

Divergence ParseDivergence(const std::string& text) {
  std::string lower;
  for (char c : text) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (lower == "kl") return Divergence::kKL;
  if (lower == "logd") return Divergence::kLogD;
  if (lower == "js") return Divergence::kJS;
  throw std::invalid_argument("unknown f-divergence '" + text + "' (expected KL, logD or JS)");
}

Boundary ParseBoundary(const std::string& text) {
  if (text == "halve") return Boundary::kHalve;
  if (text == "slide") return Boundary::kSlide;
  throw std::invalid_argument("unknown boundary '" + text + "' (expected halve or slide)");
}

void FlowOptions::Check() const {
  CheckOption(method == "graspflow" || method == "graspnet" || method == "mh",
              "method",
              "graspflow, graspnet or mh");
  try {
    ParseDivergence(divergence);
  } catch (const std::invalid_argument&) {
    CheckOption(false, "divergence", "KL, logD or JS");
  }
  CheckOption(steps >= 0 && steps <= 100000, "steps", "an integer in [0, 100000]");
  CheckOption(eta_translation >= 0.0 && std::isfinite(eta_translation),
              "eta_translation",
              "a step size >= 0");
  CheckOption(
      eta_rotation >= 0.0 && std::isfinite(eta_rotation), "eta_rotation", "a step size >= 0");
  CheckOption(gamma >= 0.0 && std::isfinite(gamma), "gamma", "a noise temperature >= 0");
  CheckOption(graspnet_max_step > 0.0, "graspnet_max_step", "a positive distance (m)");
  CheckOption(mh_translation > 0.0, "mh_translation", "a positive distance (m)");
  CheckOption(mh_rotation > 0.0, "mh_rotation", "a positive angle (rad)");
  CheckOption(inside_gradient_scale >= 0.0 && inside_gradient_scale <= 1.0,
              "inside_gradient_scale",
              "a share in [0, 1]");
  try {
    ParseBoundary(boundary);
  } catch (const std::invalid_argument&) {
    CheckOption(false, "boundary", "halve or slide");
  }
  CheckOption(mh_steps >= 0, "mh_steps", "an integer >= 0 (0: equal compute with the flow)");
  CheckOption(keep == "last" || keep == "best", "keep", "last or best");
}

void FlowOptions::Register(OptionRegistry* r) {
  r->Add("method", &method, "graspflow | graspnet (gradient ascent) | mh (Metropolis-Hastings)");
  r->Add("divergence", &divergence, "f-divergence of the flow: KL | logD | JS");
  r->Add("steps", &steps, "flow / gradient-ascent steps (T)");
  r->Add("eta_translation", &eta_translation, "flow step size for the translation (m-based)");
  r->Add("eta_rotation", &eta_rotation, "flow step size for the Euler angles (rad-based)");
  r->Add("gamma", &gamma, "flow noise temperature: noise sqrt(2 gamma eta) xi");
  r->Add("graspnet_max_step", &graspnet_max_step, "GraspNet ascent: translation cap per step, m");
  r->Add("mh_translation", &mh_translation, "MH proposal half-width, m");
  r->Add("mh_rotation", &mh_rotation, "MH proposal half-width, rad");
  r->Add("mh_steps", &mh_steps, "MH iterations; 0: equal compute with the flow (measured)");
  r->Add("seed", &seed, "seed of the flow noise, MH proposals and samplers");
  r->Add("constrain",
         &constrain,
         "GraspFlow: keep grasps inside each classifier's feasible set once there (E's reachable "
         "grasps, T's clear of the table; steps leaving it halved, then dropped)");
  r->Add("inside_gradient_scale",
         &inside_gradient_scale,
         "GraspFlow with constrain: share of a set classifier's gradient (E's, T's) followed "
         "inside its set (0: it bounds and ranks, S steers; 1: the plain product gradient)");
  r->Add("boundary",
         &boundary,
         "GraspFlow with constrain: a step leaving a feasible set is halved (halve) or first "
         "slid along the set's edge (slide); else dropped");
  r->Add("keep",
         &keep,
         "which iterate each grasp returns: last (the chain's final state) or best (the step the "
         "classifiers together score highest, the start included)");
  r->Add("trajectories", &trajectories, "record every step (written as <out>_trajectory.csv)");
  r->Add("trace",
         &trace,
         "record every step's classifier logits, weights and gradient norms (<out>_trace.csv)");
}

ScoreBatch ScoreGrasps(const std::vector<const GraspClassifier*>& classifiers,
                       const std::vector<Vector6d>& grasps,
                       bool with_gradients) {
  ScoreBatch batch;
  batch.logits.resize(classifiers.size());
  if (with_gradients) batch.gradients.resize(classifiers.size());
  for (size_t c = 0; c < classifiers.size(); ++c) {
    classifiers[c]->Evaluate(
        grasps, &batch.logits[c], with_gradients ? &batch.gradients[c] : nullptr);
  }
  return batch;
}

Combined Combine(const ScoreBatch& scores, size_t grasp) {
  Combined out;
  double tail_sum = 0.0;  // Σ σ(−lᵢ): 1 − P to first order when P is within rounding of 1
  for (const std::vector<double>& logits : scores.logits) {
    out.log_p += LogSigmoid(logits[grasp]);
    tail_sum += Sigmoid(-logits[grasp]);
  }
  double one_minus_p = -std::expm1(out.log_p);
  if (one_minus_p < 1e-12) one_minus_p = std::max(tail_sum, 1e-300);
  out.d = out.log_p - std::log(one_minus_p);
  if (!scores.gradients.empty()) {
    out.weights.resize(scores.logits.size());
    for (size_t c = 0; c < scores.logits.size(); ++c) {
      out.weights[c] = std::min(1.0, Sigmoid(-scores.logits[c][grasp]) / one_minus_p);
      out.grad_d += out.weights[c] * scores.gradients[c][grasp];
    }
  }
  return out;
}

FlowResult RunGraspFlow(const std::vector<const GraspClassifier*>& classifiers,
                        const std::vector<Vector6d>& initial,
                        const FlowOptions& options) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  const Divergence divergence = ParseDivergence(options.divergence);
  const Boundary boundary = ParseBoundary(options.boundary);
  FlowResult result;
  result.grasps = initial;
  Record(options, result.grasps, &result);
  const double noise_t = std::sqrt(2.0 * options.gamma * options.eta_translation);
  const double noise_r = std::sqrt(2.0 * options.gamma * options.eta_rotation);
  std::vector<const GraspClassifier*> constraints;
  std::vector<size_t> constraint_index;  // their positions among the classifiers
  if (options.constrain) {
    for (size_t c = 0; c < classifiers.size(); ++c) {
      if (!classifiers[c]->HasFeasibleSet()) continue;
      constraints.push_back(classifiers[c]);
      constraint_index.push_back(c);
    }
  }
  std::vector<char> inside;
  if (!constraints.empty()) inside = InsideAll(constraints, result.grasps);
  BestIterates best(options);
  for (int step = 0; step < options.steps; ++step) {
    const ScoreBatch scores = ScoreGrasps(classifiers, result.grasps, true);
    ++result.gradient_evaluations;
    RecordScores(options, scores, &result);
    best.Offer(result.grasps, scores, step);
    std::vector<Vector6d> proposals = result.grasps;
    for (size_t i = 0; i < result.grasps.size(); ++i) {
      const Combined c = Combine(scores, i);
      double s = 1.0;
      if (divergence == Divergence::kLogD) s = Sigmoid(-c.d);
      if (divergence == Divergence::kJS) s = Sigmoid(c.d);
      Vector6d grad_d = c.grad_d;
      if (!constraints.empty() && inside[i]) {
        for (size_t k : constraint_index) {
          grad_d -= (1.0 - options.inside_gradient_scale) * c.weights[k] * scores.gradients[k][i];
        }
      }
      const Vector6d v = s * grad_d;
      Rng rng = StepRng(options.seed, "graspflow-noise", i, step);
      Vector6d& g = proposals[i];
      for (int k = 0; k < 3; ++k) g[k] += options.eta_translation * v[k] + noise_t * rng.Normal();
      for (int k = 3; k < 6; ++k) g[k] += options.eta_rotation * v[k] + noise_r * rng.Normal();
    }
    if (constraints.empty()) {
      result.grasps = std::move(proposals);
    } else {
      StepWithin(constraints, options, boundary, proposals, &result.grasps, &inside, &result);
    }
    Record(options, result.grasps, &result);
  }
  Finish(classifiers, options, start, options.steps, &best, &result);
  return result;
}

FlowResult RunGraspNetAscent(const std::vector<const GraspClassifier*>& classifiers,
                             const std::vector<Vector6d>& initial,
                             const FlowOptions& options) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  FlowResult result;
  result.grasps = initial;
  Record(options, result.grasps, &result);
  BestIterates best(options);
  for (int step = 0; step < options.steps; ++step) {
    const ScoreBatch scores = ScoreGrasps(classifiers, result.grasps, true);
    ++result.gradient_evaluations;
    RecordScores(options, scores, &result);
    best.Offer(result.grasps, scores, step);
    for (size_t i = 0; i < result.grasps.size(); ++i) {
      const Vector6d grad = Combine(scores, i).grad_d;
      const double norm_t = grad.head<3>().norm();
      const double alpha = norm_t > 0.0 ? std::min(options.graspnet_max_step / norm_t, 1.0) : 1.0;
      result.grasps[i] += alpha * grad;
    }
    Record(options, result.grasps, &result);
  }
  Finish(classifiers, options, start, options.steps, &best, &result);
  return result;
}

FlowResult RunMetropolis(const std::vector<const GraspClassifier*>& classifiers,
                         const std::vector<Vector6d>& initial,
                         const FlowOptions& options) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  FlowResult result;
  result.grasps = initial;
  Record(options, result.grasps, &result);
  const size_t n = initial.size();
  ScoreBatch current = ScoreGrasps(classifiers, result.grasps, false);
  ++result.forward_evaluations;
  std::vector<double> log_p(n);
  for (size_t i = 0; i < n; ++i) log_p[i] = Combine(current, i).log_p;
  BestIterates best(options);
  best.Offer(result.grasps, current, 0);
  int64_t accepted = 0;
  const int iterations = options.mh_steps;
  for (int step = 0; step < iterations; ++step) {
    std::vector<Vector6d> proposal = result.grasps;
    std::vector<double> log_u(n);
    for (size_t i = 0; i < n; ++i) {
      Rng rng = StepRng(options.seed, "metropolis", i, step);
      for (int k = 0; k < 3; ++k) proposal[i][k] += rng.Uniform(-1.0, 1.0) * options.mh_translation;
      for (int k = 3; k < 6; ++k) proposal[i][k] += rng.Uniform(-1.0, 1.0) * options.mh_rotation;
      log_u[i] = std::log(std::max(rng.Uniform(), 1e-300));
    }
    const ScoreBatch scores = ScoreGrasps(classifiers, proposal, false);
    ++result.forward_evaluations;
    for (size_t i = 0; i < n; ++i) {
      // The Metropolis rule, accept with probability min(1, P'/P), in log space so that products of
      // tiny probabilities neither underflow nor need a floor (a floor on P biases the chain).
      const double proposed = Combine(scores, i).log_p;
      if (log_u[i] <= proposed - log_p[i]) {
        result.grasps[i] = proposal[i];
        log_p[i] = proposed;
        for (size_t c = 0; c < scores.logits.size(); ++c)
          current.logits[c][i] = scores.logits[c][i];
        ++accepted;
      }
    }
    best.Offer(result.grasps, current, step + 1);
    Record(options, result.grasps, &result);
  }
  result.acceptance = iterations > 0 && n > 0 ? double(accepted) / (double(iterations) * n) : 0.0;
  Finish(classifiers, options, start, iterations, &best, &result);
  return result;
}

FlowResult RunRefinement(const std::vector<const GraspClassifier*>& classifiers,
                         const std::vector<Vector6d>& initial,
                         const FlowOptions& options) {
  if (options.method == "graspnet") return RunGraspNetAscent(classifiers, initial, options);
  if (options.method == "mh") return RunMetropolis(classifiers, initial, options);
  return RunGraspFlow(classifiers, initial, options);
}

}  // namespace gf
