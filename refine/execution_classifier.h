// E: can the Panda execute the grasp? Analytic IK (refine/panda_arm.h) with q7 swept over a grid,
// every solution checked by forward kinematics, joint limits, a pre-grasp `pregrasp_distance`
// back along the approach that must be reachable in the same IK branch, a table the gripper must
// not enter, and the manipulability ω = √det(J Jᵀ) of the worse of the two arm configurations.
//
// logit = max over (q7, branch) of [C·(ω − ω_th) − K_v·(limit excess + w_r·reach excess)]
//         − K_t·(table penetration of the gripper at grasp or pre-grasp),
// where the max runs over the exact branches when the grasp has any (so a reachable grasp scores
// exactly σ(C(ω − ω_th))) and over the relaxed ones otherwise; a grasp that is unreachable or in
// the table then scores min(that, 0) − K_u, so p ≤ σ(−K_u) however small its violation.
// Given the object's observed cloud, a grasp whose open hand strikes it on the way in from the
// pre-grasp (the samplers' approach rule, refine/sampler_scene.h) is not reachable either: the
// flow's constraint then keeps refined grasps clear of the object on their approach.
// For reachable grasps the violation terms are 0 and p = σ(C(ω − ω_th)) as in the paper. For
// unreachable ones the relaxed IK (q4 clamped at full stretch, limits ignored) keeps the score
// decreasing with the distance to the reachable set, so the flow's gradient pulls them back.
// Before the flow, RunRefine maps each unexecutable grasp to the closest executable one with the
// same contacts (ClosestExecutable), as the paper maps them to the closest reachable grasp.
// Gradient: central differences of the winning (q7, branch) term — the smooth piece the max
// selects — which is the exact derivative wherever the maximiser is unique.
#pragma once

#include "core/gripper.h"
#include "refine/classifier.h"
#include "refine/panda_arm.h"
#include "refine/sampler_scene.h"
#include "refine/scene.h"
#include "refine/table_classifier.h"

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace gf {

class OptionRegistry;
class ExplainCache;

struct ExecutionOptions {
  std::string scene = "panda_table";       // configs/scenes/<name>.json or a .json path
  double manipulability_gain = 100.0;      // C (paper: 100)
  double manipulability_threshold = 0.04;  // ω_th (paper: 0.04)
  int q7_samples = 24;                     // q7 grid over the joint's range
  double pregrasp_distance = 0.10;         // m back along the approach
  double limit_margin = 0.0;               // rad the joint limits are shrunk by
  // K_v and K_t: chosen on training objects (docs/refine.md, "Step sizes"); steeper values pull
  // unexecutable grasps off the object before S can hold them.
  double violation_gain = 2.0;  // K_v: logit per rad of joint-limit excess
  double reach_weight = 10.0;   // w_r: rad per m of reach excess
  double table_gain = 100.0;    // K_t: logit per m the gripper reaches into the table
  // K_u: an unexecutable grasp scores at most −K_u (p ≤ σ(−5) = 0.007), whatever its gentle slope.
  double unexecutable_offset = 5.0;
  // m of clearance the gripper's boxes keep above the table: 0, the samplers' table rule. A grasp
  // on a lying fork or spatula needs its fingertips within millimetres of the table; with 5 mm, E
  // rejected 103 of 200 Base grasps on training objects that the execution judge accepts, and its
  // pull lifted them off (docs/refine.md, "Composing S and E").
  double table_margin = 0.0;
  double gradient_step = 1e-4;  // central-difference step, m and rad
  // Before the flow, map every grasp E rejects to the closest executable one with the same finger
  // contacts (ClosestExecutable): the paper maps unreachable grasps to the closest reachable grasp.
  bool project = true;
  double project_step = 0.0872664626;  // rad (5°) between the turns tried about the closing axis
  // With the object's cloud: a grasp whose open hand strikes it on the approach is unreachable.
  bool clear_approach = true;
  int threads = 1;  // grasps evaluated in parallel
  void Check() const;
  void Register(OptionRegistry* registry);
};

struct ExecutionDetail {
  double logit = 0.0;
  bool reachable = false;       // exact IK within limits at grasp and pre-grasp, no table contact
  bool executable = false;      // reachable with ω ≥ ω_th
  double manipulability = 0.0;  // ω of the winning branch (min over grasp and pre-grasp)
  double q7 = 0.0;
  int branch = -1;
  Vector7d q_grasp = Vector7d::Zero();
  Vector7d q_pregrasp = Vector7d::Zero();
  double table_penetration = 0.0;  // m
  bool approach_blocked = false;   // the open hand strikes the cloud on the way in
};

class ExecutionClassifier : public GraspClassifier {
 public:
  // scene.T_world_obj must already hold the object's pose (PlaceOnTable). `cloud_obj`: the
  // object's observed points for the approach rule (none: no approach rule).
  ExecutionClassifier(const Scene& scene,
                      const GripperModel& gripper,
                      const ExecutionOptions& options,
                      const std::vector<Eigen::Vector3f>& cloud_obj = {});
  const std::string& name() const override { return name_; }
  void Evaluate(const std::vector<Vector6d>& grasps,
                std::vector<double>* logits,
                std::vector<Vector6d>* gradients) const override;
  // The set is the reachable grasps (exact IK within limits at grasp and pre-grasp, clear of the
  // table and, with the cloud, of the object on the approach), where the score is the paper's
  // smooth σ(C(ω − ω_th)).
  bool HasFeasibleSet() const override { return true; }
  void Feasible(const std::vector<Vector6d>& grasps, std::vector<char>* inside) const override;
  // The gradient of the table penetration (the approach rule and the joint limits have no slope
  // here): where the flow's steps leave the set — 83 % of the dropped steps on the study's
  // validation objects put a finger 0.7–5 mm into the table.
  void ExitGradients(const std::vector<Vector6d>& grasps,
                     std::vector<Vector6d>* gradients) const override;

  // The full search for one grasp (object-frame coordinates).
  ExecutionDetail Explain(const Vector6d& g) const;
  // Executable: the exact IK succeeds at grasp and pre-grasp, clear of the table, with ω ≥ ω_th.
  bool Executable(const Vector6d& g) const;
  // The executable grasp closest to g that keeps its finger contacts: g turned about its closing
  // axis through the TCP by the smallest angle on a grid of `project_step` (either way, up to
  // 180°), each angle also tried with the hand flipped about the approach axis (the Panda's two
  // fingers are alike, so the flip is the same grasp). Returns g when it is executable already and
  // nullopt when no angle works. A grasp from below an object on a table, or one whose palm would
  // hit the table, is so turned over the object instead of being dragged off it by the flow.
  std::optional<Vector6d> ClosestExecutable(const Vector6d& g) const;
  // The score of one (q7, branch) term.
  double BranchScore(const Vector6d& g, double q7, int branch, ExecutionDetail* detail) const;
  // Explain's search of every (q7, branch), uncached (Explain keeps the last few thousand grasps'
  // results: the flow asks for the same grasp's verdict and then its score, a step apart).
  ExecutionDetail Search(const Vector6d& g) const;
  // T_base_flange for a grasp (`back` m along −z of the grasp frame: the pre-grasp).
  Eigen::Matrix4d FlangePose(const Vector6d& g, double back) const;
  double TablePenetration(const Vector6d& g) const;
  const std::vector<double>& q7_grid() const { return q7_grid_; }

 private:
  std::string name_ = "E";
  Scene scene_;
  GripperModel gripper_;
  ExecutionOptions options_;
  Eigen::Matrix4d T_base_obj_;
  Eigen::Matrix4d T_grasp_armhand_;
  TableClearance table_;  // the open gripper in the table (shared with T)
  std::vector<double> q7_grid_;
  std::optional<SceneGraspFilter> approach_;  // the approach rule alone, with the cloud
  // BranchScore on the flange poses of the grasp and the pre-grasp.
  double ScoreBranch(const Eigen::Matrix4d& T_base_flange_grasp,
                     const Eigen::Matrix4d& T_base_flange_pregrasp,
                     double q7,
                     int branch,
                     ExecutionDetail* detail) const;
  // Explain's results by grasp (shared by copies: they are the same function).
  std::shared_ptr<ExplainCache> cache_;
};

}  // namespace gf
