// RunEvaluate (gf-evaluate): the paper's two protocols, in this project's simulator, on held-out
// objects (docs/evaluate.md).
//
// - sim (the paper's Fig. 3): the object on the table in its own frame at a random position and
//   yaw; its first rendered cloud is the observation. Each base sampler of `samplers` draws
//   `grasps` grasps (Base, ranked by S), and every method of `methods` refines those same grasps.
// - robot (Fig. 4 and Table I): `placements` placements per object at random table poses in stable
//   resting poses (evaluate/placements.h), each with the cloud its cameras see; per placement the
//   sampler draws `robot_samples`, the best `robot_top` by S are Base, and `robot_methods` refine
//   them with `robot_steps` steps (`robot_selection` own: each method refines its own best
//   `robot_top` of those samples). Success is stable and executable; grasps are tried in rank
//   order until the first success.
// Every grasp is judged by the ground truth (evaluate/grasp_judge.h: a vote of Bullet trials, the
// KDL/FCL execution judge and the mesh's part labels), written to <output>/outcomes.csv, and the
// report (evaluate/report.h) is computed from those rows only.
//
// Files: <output>/scenes/<id>_<protocol>_p<k>.json, <output>/observations/<id>_robot_p<k>.h5,
// <output>/refined/<protocol>/<sampler>/p<k>/<method>/<id>.h5.
#pragma once

#include "core/batch_report.h"
#include "datagen/grasp_labeler.h"
#include "evaluate/flow_trace.h"
#include "evaluate/grasp_judge.h"
#include "evaluate/placements.h"
#include "refine/refine.h"

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace gf {

class OptionRegistry;

struct EvaluateOptions {
  std::string objects_dir = "objects";
  std::string observations_dir = "observations";
  std::string model = "models/robust";  // the robust stability classifier
  std::string standard_model;           // for S-standard ("" : S-standard is skipped)
  // The gripper ("" : the one `model` was trained for; a named one must be the model's).
  std::string gripper;
  std::string output_dir = "report";
  std::string split = "test";           // objects evaluated ("" : all)
  std::vector<std::string> object_ids;  // only these (empty: the whole split)
  std::vector<std::string> protocols = {"sim", "robot"};
  // sim: base samplers, each a chain joined by '+' ("gpd+uniform": uniform fills what gpd misses).
  // "auto" in a chain is vae when sampler.vae_model is given, else gpd.
  std::vector<std::string> samplers = {"auto+gpd+uniform", "antipodal"};
  // S+T: S with the table classifier T (refine/table_classifier.h), the table without the arm.
  std::vector<std::string> methods = {
      "S", "S+T", "S+E", "S+E+H", "S-logD", "MH", "GraspNet", "S-standard"};
  int grasps = 50;  // sim: base grasps per object and sampler (all refined)
  // robot: the paper's real-robot setting.
  int placements = 3;
  std::string robot_sampler = "auto+gpd+uniform";
  int robot_samples = 200;
  int robot_top = 10;
  // shared: every method refines Base's grasps, the best robot_top by S, compared grasp by grasp.
  // own: each method refines the best robot_top of the same samples by its own classifiers'
  // product, as gf-refine --top does (S+E+H picks what H likes too); the grasp-by-grasp columns
  // then pair only the samples both methods picked.
  std::string robot_selection = "shared";
  int robot_steps = 50;
  std::vector<std::string> robot_methods = {"S", "S+E", "S+E+H"};
  int threads = 0;        // 0: all cores
  int render_grasps = 5;  // top grasps drawn per panel in renders/<id>.png (0: no renders)
  // Every refinement also as a glTF scene beside its grasps, <refined …>/<method>/<id>.glb
  // (refine/scene_export.h: cloud, mesh, table, base and refined grippers), in export_frame
  // ("robot": the arm's base; "obj": the object's frame).
  bool export_scenes = false;
  std::string export_frame = "robot";
  // On-policy training data (evaluate/onpolicy_grasps.h): every judged grasp of an object, labelled
  // by the judge, as <training_output>/<id>.h5 ("" : none); training_round is stored with them.
  std::string training_output;
  int training_round = 0;
  bool progress = true;
  PlacementOptions placement;  // the table area; resting poses (robot protocol)
  GraspJudgeOptions judge;     // the vote and the execution judge
  GraspSimOptions sim;         // the trial that judges stability (datagen's defaults)
  // Step sizes and steps of every method; flow.seed (--seed) also keys placements and jitters;
  // flow.trace (--trace) records every refined grasp's path and writes trace.md
  // (evaluate/flow_trace.h).
  FlowOptions flow;
  SamplerOptions sampler;      // the samplers' settings (count: grasps / robot_samples)
  StabilityOptions stability;  // how S's gradient is taken
  ExecutionOptions execution;  // execution.scene (--scene): the robot and the table
  HandoverOptions handover;
  void Check() const;
  void Register(OptionRegistry* registry);
};

// One judged grasp.
struct OutcomeRow {
  std::string protocol;  // sim | robot
  std::string sampler;   // the base sampler chain
  int placement = 0;
  std::string object_id;
  std::string category;
  std::string method;
  int rank = 0;           // 0 = the method's best
  int initial_index = 0;  // the base grasp it came from
  double p = 0.0;         // the method's own score ∏ pᵢ
  bool held = false;      // the judge's vote: most of its Bullet trials held the object
  double hold_fraction = 0.0;
  bool held_second = false;  // the judge's second, independent vote
  bool executable = false;
  std::string verdict;  // the execution judge's (JudgeVerdictName)
  std::string
      contact;  // its first contact for a collision verdict ("panda_hand/finger_left vs table")
  double manipulability = 0.0;
  bool e_executable = false;  // what E's own search says
  bool away_from_part = true;
  bool has_part = false;       // the object has a part to avoid (handover objects)
  bool hand_in_table = false;  // the open hand reaches into the table (GraspOutcome)
  bool Stable() const { return held && !hand_in_table; }   // as GraspOutcome::Stable
  bool Success() const { return Stable() && executable; }  // as GraspOutcome::Success
};

// What one method's flows did, summed over its refinements: steps at the edge of E's reachable set,
// and (flow.keep "best") the grasps handed back from an earlier step than the last.
struct FlowCounts {
  int64_t slid = 0;
  int64_t halved = 0;
  int64_t dropped = 0;
  int64_t refined = 0;       // grasps refined
  int64_t kept_earlier = 0;  // of them, handed back from an earlier step
  int64_t kept_start = 0;    // of those, from the start
};

struct EvaluateSummary {
  std::vector<OutcomeRow> rows;
  std::map<std::string, FlowCounts> flows;  // by "<protocol> <method>"
  std::vector<TracedGrasp> traces;          // with --trace
  std::vector<std::string> methods;         // sim: Base first, in the order run
  std::vector<std::string> robot_methods;   // robot: Base first
  std::vector<std::string> renders;  // renders/<id>.png written, relative to the output folder
  ObjectBatchReport objects;         // written: objects evaluated
  double seconds = 0.0;
};

// The refine options of a named method (Base included), built from `options`; throws OptionError
// for an unknown name.
RefineOptions MethodRefineOptions(const std::string& method, const EvaluateOptions& options);

EvaluateSummary RunEvaluate(const EvaluateOptions& options);

}  // namespace gf
