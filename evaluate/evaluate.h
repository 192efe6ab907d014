// RunEvaluate (gf-evaluate): the paper's comparisons, in this project's simulator, on held-out
// objects.
//
// Per object of the chosen split: its first rendered cloud is the observation; the object is put
// on the table at a random pose in front of the robot (keyed by seed and object id, saved as
// <output>/scenes/<id>.json); the base sampler draws `grasps` initial grasps (<output>/refined/
// Base/<id>.h5). Every method then refines those same grasps with gf-refine's RunRefine
// (<output>/refined/<method>/<id>.h5), and every set, Base included, is judged by the ground truth
// (evaluate/grasp_judge.h): the datagen trial, the exact IK search and the mesh's part labels.
// The results go to <output>/outcomes.csv (one line per judged grasp) and the tables and figures
// of evaluate/report.h.
//
// Methods are named (docs/evaluate.md): Base (no refinement, ranked by S), S, S+E, S+E+H
// (GraspFlow, KL), S-logD, MH and GraspNet (baselines at equal compute: the flow's steps), and
// S-standard (GraspFlow S with the standard classifier instead of the robust one).
#pragma once

#include "core/batch_report.h"
#include "datagen/grasp_labeler.h"
#include "refine/refine.h"

#include <cstdint>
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
  std::string output_dir = "report";
  std::string split = "test";           // objects evaluated ("" : all)
  std::vector<std::string> object_ids;  // only these (empty: the whole split)
  std::vector<std::string> methods = {
      "S", "S+E", "S+E+H", "S-logD", "MH", "GraspNet", "S-standard"};
  int grasps = 50;        // base grasps per object (all refined)
  int threads = 0;        // 0: all cores
  int render_grasps = 5;  // top grasps drawn per panel in renders/<id>.png (0: no renders)
  bool progress = true;
  // Object pose on the table, in the scene's world frame: x and y uniform in these ranges, yaw
  // uniform in [-pi, pi).
  double table_x_min = 0.45, table_x_max = 0.6;
  double table_y_min = -0.2, table_y_max = 0.2;
  GraspSimOptions sim;  // the trial that judges stability (datagen's defaults)
  // Step sizes and steps of every method; flow.seed (--seed) also keys the object poses.
  FlowOptions flow;
  SamplerOptions sampler;      // the base sampler (count is `grasps`)
  StabilityOptions stability;  // how S's gradient is taken
  ExecutionOptions execution;  // execution.scene (--scene): the robot and the table
  HandoverOptions handover;
  void Check() const;
  void Register(OptionRegistry* registry);
};

// One judged grasp.
struct OutcomeRow {
  std::string object_id;
  std::string category;
  std::string method;
  int rank = 0;           // 0 = the method's best
  int initial_index = 0;  // the base grasp it came from
  double p = 0.0;         // the method's own score ∏ pᵢ
  bool stable = false;
  bool executable = false;
  bool away_from_part = true;
  bool has_part = false;  // the object has a part to avoid (handover objects)
};

struct EvaluateSummary {
  std::vector<OutcomeRow> rows;
  std::vector<std::string> methods;  // Base first, in the order run
  std::vector<std::string> renders;  // renders/<id>.png written, relative to the output folder
  ObjectBatchReport objects;         // written: objects evaluated
  double seconds = 0.0;
};

// The refine options of a named method (Base included), built from `options`; throws OptionError
// for an unknown name.
RefineOptions MethodRefineOptions(const std::string& method, const EvaluateOptions& options);

EvaluateSummary RunEvaluate(const EvaluateOptions& options);

}  // namespace gf
