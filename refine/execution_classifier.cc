#include "refine/execution_classifier.h"

#include "core/options.h"
#include "core/parallel.h"
#include "core/rng.h"
#include "core/transform.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <string_view>

namespace gf {
namespace {

// (f(g + h·e_k) − f(g − h·e_k)) / 2h per coordinate k; 0 where either side is not finite.
template <typename Score>
Vector6d CentralDifference(const Vector6d& g, double h, const Score& f) {
  Vector6d gradient;
  for (int k = 0; k < 6; ++k) {
    Vector6d plus = g, minus = g;
    plus[k] += h;
    minus[k] -= h;
    const double fp = f(plus), fm = f(minus);
    gradient[k] = std::isfinite(fp) && std::isfinite(fm) ? (fp - fm) / (2.0 * h) : 0.0;
  }
  return gradient;
}

}  // namespace

// Explain's results of the last grasps asked for, by their coordinates' exact bits: a grasp the
// flow steps to is first tested (Feasible) and then scored with its gradient (Evaluate) at the
// next step, and the search is ~95 % of E's time. Direct-mapped, so its memory is fixed; a
// result is the same whether it is found here or searched again.
class ExplainCache {
 public:
  bool Find(const Vector6d& g, ExecutionDetail* detail) const {
    const size_t slot = Slot(g);
    std::lock_guard<std::mutex> lock(mutex_);
    if (!slots_[slot].valid || !SameBits(slots_[slot].key, g)) return false;
    *detail = slots_[slot].detail;
    return true;
  }
  void Store(const Vector6d& g, const ExecutionDetail& detail) {
    const size_t slot = Slot(g);
    std::lock_guard<std::mutex> lock(mutex_);
    slots_[slot] = {true, g, detail};
  }

 private:
  static constexpr size_t kSlots = 4096;
  struct Entry {
    bool valid = false;
    Vector6d key = Vector6d::Zero();
    ExecutionDetail detail;
  };
  static bool SameBits(const Vector6d& a, const Vector6d& b) {
    return std::memcmp(a.data(), b.data(), sizeof(double) * 6) == 0;
  }
  static size_t Slot(const Vector6d& g) {
    // FNV-1a over the coordinates' bytes.
    const uint64_t hash =
        HashString(std::string_view(reinterpret_cast<const char*>(g.data()), sizeof(double) * 6));
    return static_cast<size_t>(hash % kSlots);
  }
  mutable std::mutex mutex_;
  std::vector<Entry> slots_ = std::vector<Entry>(kSlots);
};

void ExecutionOptions::Check() const {
  CheckOption(!scene.empty(), "scene", "a scene name or .json path");
  CheckOption(manipulability_gain > 0.0, "manipulability_gain", "a positive number");
  CheckOption(manipulability_threshold >= 0.0, "manipulability_threshold", "a number >= 0");
  CheckOption(q7_samples >= 1 && q7_samples <= 1000, "q7_samples", "an integer in [1, 1000]");
  CheckOption(pregrasp_distance >= 0.0 && pregrasp_distance < 0.5,
              "pregrasp_distance",
              "a distance in [0, 0.5) m");
  CheckOption(
      limit_margin >= 0.0 && limit_margin < 0.5, "limit_margin", "a margin in [0, 0.5) rad");
  CheckOption(violation_gain > 0.0, "violation_gain", "a positive number");
  CheckOption(reach_weight > 0.0, "reach_weight", "a positive number");
  CheckOption(table_gain >= 0.0, "table_gain", "a number >= 0");
  CheckOption(table_margin >= 0.0, "table_margin", "a number >= 0");
  CheckOption(unexecutable_offset >= 0.0, "e_unexecutable_offset", "a number >= 0");
  CheckOption(gradient_step > 0.0 && gradient_step < 0.01, "gradient_step", "a step in (0, 0.01)");
  CheckOption(threads >= 0, "threads", "an integer >= 0 (0: all cores)");
  CheckOption(
      project_step > 0.0 && project_step <= kPi / 2, "e_project_step", "an angle in (0, pi/2] rad");
}

void ExecutionOptions::Register(OptionRegistry* r) {
  r->Add("scene",
         &scene,
         "scene config (robot base, table, object pose): name or .json; or a raw scan .pcd/.ply "
         "(with --camera_pose)");
  r->Add("e_gain", &manipulability_gain, "E: C in p = sigmoid(C (w - w_th))");
  r->Add("e_threshold", &manipulability_threshold, "E: manipulability threshold w_th");
  r->Add("e_q7_samples", &q7_samples, "E: q7 grid size for the IK sweep");
  r->Add(
      "pregrasp_distance", &pregrasp_distance, "E: pre-grasp distance back along the approach, m");
  r->Add("e_limit_margin", &limit_margin, "E: joint limits shrunk by this, rad");
  r->Add("e_violation_gain", &violation_gain, "E: logit per rad of joint-limit excess");
  r->Add("e_reach_weight", &reach_weight, "E: rad of penalty per m beyond the arm's reach");
  r->Add("e_table_gain", &table_gain, "E: logit per m of gripper below the table");
  r->Add("e_table_margin", &table_margin, "E: clearance above the table, m");
  r->Add("e_unexecutable_offset",
         &unexecutable_offset,
         "E: an unexecutable grasp's logit is at most minus this");
  r->Add("e_gradient_step", &gradient_step, "E: central-difference step, m and rad");
  r->Add("e_project",
         &project,
         "E: before the flow, turn each unexecutable grasp about its closing axis to the closest "
         "executable one");
  r->Add("e_project_step", &project_step, "E: angle step of that search, rad");
  r->Add(
      "e_clear_approach",
      &clear_approach,
      "E: a grasp whose open hand strikes the object's cloud on its way in from the pre-grasp is "
      "not executable");
}

ExecutionClassifier::ExecutionClassifier(const Scene& scene,
                                         const GripperModel& gripper,
                                         const ExecutionOptions& options,
                                         const std::vector<Eigen::Vector3f>& cloud_obj)
    : scene_(scene),
      gripper_(gripper),
      options_(options),
      table_(scene, gripper, options.pregrasp_distance, options.table_margin),
      cache_(std::make_shared<ExplainCache>()) {
  options_.Check();
  if (options_.clear_approach && !cloud_obj.empty()) {
    SceneRuleOptions approach_only;
    approach_only.table = false;  // E's own table term covers it
    approach_only.observed_side = false;
    approach_only.pregrasp_distance = options_.pregrasp_distance;
    approach_.emplace(SamplerScene{}, gripper_, approach_only, cloud_obj);
  }
  T_base_obj_ = InvertRigid(scene_.T_world_base) * scene_.T_world_obj;
  T_grasp_armhand_ = InvertRigid(gripper_.T_armhand_grasp);
  const double lo = PandaArm::LowerLimits()[6] + options_.limit_margin;
  const double hi = PandaArm::UpperLimits()[6] - options_.limit_margin;
  const int n = options_.q7_samples;
  for (int i = 0; i < n; ++i) {
    q7_grid_.push_back(n == 1 ? 0.5 * (lo + hi) : lo + (hi - lo) * (i + 0.5) / n);
  }
}

Eigen::Matrix4d ExecutionClassifier::FlangePose(const Vector6d& g, double back) const {
  Eigen::Matrix4d T_obj_grasp = GraspPose(g);
  T_obj_grasp.topRightCorner<3, 1>() -= back * T_obj_grasp.block<3, 1>(0, 2);
  return FlangeFromHand(T_base_obj_ * T_obj_grasp * T_grasp_armhand_);
}

double ExecutionClassifier::TablePenetration(const Vector6d& g) const {
  return table_.Penetration(g);
}

double ExecutionClassifier::BranchScore(const Vector6d& g,
                                        double q7,
                                        int branch,
                                        ExecutionDetail* detail) const {
  return ScoreBranch(
      FlangePose(g, 0.0), FlangePose(g, options_.pregrasp_distance), q7, branch, detail);
}

double ExecutionClassifier::ScoreBranch(const Eigen::Matrix4d& T_base_flange_grasp,
                                        const Eigen::Matrix4d& T_base_flange_pregrasp,
                                        double q7,
                                        int branch,
                                        ExecutionDetail* detail) const {
  PandaIkOptions relaxed;
  relaxed.relaxed = true;
  relaxed.fk_tolerance = 1e-6;
  relaxed.manipulability = true;
  PandaIkSolution at_grasp, at_pregrasp;
  if (!PandaInverseBranch(T_base_flange_grasp, q7, branch, relaxed, 0.0, &at_grasp) ||
      !PandaInverseBranch(T_base_flange_pregrasp, q7, branch, relaxed, 0.0, &at_pregrasp)) {
    return -std::numeric_limits<double>::infinity();
  }
  const double violation =
      JointLimitViolation(at_grasp.q, options_.limit_margin) +
      JointLimitViolation(at_pregrasp.q, options_.limit_margin) +
      options_.reach_weight * (at_grasp.reach_excess + at_pregrasp.reach_excess);
  const double omega = std::min(at_grasp.manipulability, at_pregrasp.manipulability);
  const double score = options_.manipulability_gain * (omega - options_.manipulability_threshold) -
                       options_.violation_gain * violation;
  if (detail != nullptr) {
    detail->reachable = violation == 0.0;
    detail->manipulability = omega;
    detail->q7 = q7;
    detail->branch = branch;
    detail->q_grasp = at_grasp.q;
    detail->q_pregrasp = at_pregrasp.q;
  }
  return score;
}

ExecutionDetail ExecutionClassifier::Explain(const Vector6d& g) const {
  ExecutionDetail detail;
  if (cache_->Find(g, &detail)) return detail;
  detail = Search(g);
  cache_->Store(g, detail);
  return detail;
}

ExecutionDetail ExecutionClassifier::Search(const Vector6d& g) const {
  // The best exact (q7, branch) when there is one — the paper's σ(C(ω − ω_th)) — otherwise the
  // best relaxed one (its violation makes the score fall with the distance to the reachable set).
  ExecutionDetail best, best_exact;
  double best_score = -std::numeric_limits<double>::infinity();
  double best_exact_score = best_score;
  const Eigen::Matrix4d T_base_flange_grasp = FlangePose(g, 0.0);
  const Eigen::Matrix4d T_base_flange_pregrasp = FlangePose(g, options_.pregrasp_distance);
  for (double q7 : q7_grid_) {
    for (int branch = 0; branch < 8; ++branch) {
      ExecutionDetail detail;
      const double score =
          ScoreBranch(T_base_flange_grasp, T_base_flange_pregrasp, q7, branch, &detail);
      if (score > best_score) {
        best_score = score;
        best = detail;
      }
      if (detail.reachable && score > best_exact_score) {
        best_exact_score = score;
        best_exact = detail;
      }
    }
  }
  if (std::isfinite(best_exact_score)) {
    best = best_exact;
    best_score = best_exact_score;
  }
  best.table_penetration = TablePenetration(g);
  if (best.table_penetration > 0.0) best.reachable = false;
  if (best.reachable && approach_ && approach_->Check(GraspPose(g)) == GraspRule::kApproach) {
    best.approach_blocked = true;
    best.reachable = false;
  }
  const double fallback = -options_.manipulability_gain * options_.manipulability_threshold -
                          options_.violation_gain * 10.0;
  best.logit = (std::isfinite(best_score) ? best_score : fallback) -
               options_.table_gain * best.table_penetration;
  // Not executable is not executable: the gentle gains shape the slope that leads back to the
  // executable set, and the offset keeps p small everywhere outside it.
  if (!best.reachable) best.logit = std::min(best.logit, 0.0) - options_.unexecutable_offset;
  best.executable = best.reachable && best.manipulability >= options_.manipulability_threshold;
  return best;
}

bool ExecutionClassifier::Executable(const Vector6d& g) const { return Explain(g).executable; }

void ExecutionClassifier::Feasible(const std::vector<Vector6d>& grasps,
                                   std::vector<char>* inside) const {
  inside->assign(grasps.size(), 0);
  ParallelFor(grasps.size(), ResolveThreadCount(options_.threads), [&](size_t i, int) {
    (*inside)[i] = Explain(grasps[i]).reachable ? 1 : 0;
  });
}

void ExecutionClassifier::ExitGradients(const std::vector<Vector6d>& grasps,
                                        std::vector<Vector6d>* gradients) const {
  // The way out of E's set along the table: TableClearance's exact gradient, as T's.
  gradients->resize(grasps.size());
  for (size_t i = 0; i < grasps.size(); ++i) table_.Penetration(grasps[i], &(*gradients)[i]);
}

std::optional<Vector6d> ExecutionClassifier::ClosestExecutable(const Vector6d& g) const {
  if (Executable(g)) return g;
  const Eigen::Matrix4d T_obj_grasp = GraspPose(g);
  // The turn is about the grasp frame's x axis (closing) through the TCP, so the pads stay on
  // the same contact line.
  const Eigen::Matrix4d T_grasp_tcp =
      MakeTransform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, gripper_.tcp_depth));
  const Eigen::Matrix4d T_tcp_grasp = InvertRigid(T_grasp_tcp);
  const Eigen::Matrix4d flip_z =
      MakeTransform(AxisAngleRotation(Eigen::Vector3d::UnitZ(), kPi), Eigen::Vector3d::Zero());
  const int turns = static_cast<int>(std::floor(kPi / options_.project_step + 1e-9));
  for (int k = 0; k <= turns; ++k) {
    for (const double sign : {1.0, -1.0}) {
      if (k == 0 && sign < 0) continue;
      const double angle = sign * k * options_.project_step;
      const Eigen::Matrix4d turn = MakeTransform(AxisAngleRotation(Eigen::Vector3d::UnitX(), angle),
                                                 Eigen::Vector3d::Zero());
      const Eigen::Matrix4d T_obj_turned = T_obj_grasp * T_grasp_tcp * turn * T_tcp_grasp;
      for (const bool flip : {false, true}) {
        if (k == 0 && !flip) continue;  // g itself
        const Vector6d candidate = GraspCoordinates(flip ? T_obj_turned * flip_z : T_obj_turned);
        if (Executable(candidate)) return candidate;
      }
    }
  }
  return std::nullopt;
}

void ExecutionClassifier::Evaluate(const std::vector<Vector6d>& grasps,
                                   std::vector<double>* logits,
                                   std::vector<Vector6d>* gradients) const {
  logits->assign(grasps.size(), 0.0);
  if (gradients != nullptr) gradients->assign(grasps.size(), Vector6d::Zero());
  ParallelFor(grasps.size(), ResolveThreadCount(options_.threads), [&](size_t i, int) {
    const ExecutionDetail detail = Explain(grasps[i]);
    (*logits)[i] = detail.logit;
    if (gradients == nullptr || detail.branch < 0) return;
    // Along the branch and q7 that won at g, so that the differences do not jump between them.
    (*gradients)[i] = CentralDifference(grasps[i], options_.gradient_step, [&](const Vector6d& g) {
      return BranchScore(g, detail.q7, detail.branch, nullptr) -
             options_.table_gain * TablePenetration(g);
    });
  });
}

}  // namespace gf
