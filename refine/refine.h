// RunRefine: gf-refine's whole job — an observed cloud and initial grasps (a base sampler or a
// file) in, refined grasps ranked by ∏ᵢ pᵢ out (HDF5 + CSV), with every classifier's score.
//
// Steps: load and check the cloud → build the classifiers named in `classifiers` (S: the trained
// network; E: Panda IK in the scene; H: handover by part) → sample or read the initial grasps →
// score them and keep the `top` best → refine with `method` (GraspFlow, GraspNet gradient ascent
// or Metropolis–Hastings) → rank → write <out>.h5 (the ACRONYM grasp layout plus a
// graspflow/refine/ group of scores), <out>.csv, <out>_options.json and, with --trajectories,
// <out>_trajectory.csv; print the top grasps.
#pragma once

#include "refine/execution_classifier.h"
#include "refine/flow.h"
#include "refine/handover_classifier.h"
#include "refine/samplers.h"
#include "refine/scan_input.h"
#include "refine/stability_classifier.h"

#include <optional>
#include <string>
#include <vector>

namespace gf {

class OptionRegistry;

// --export_scene: the refinement as a glTF 2.0 binary (refine/scene_export.h).
struct SceneExportOptions {
  std::string path;           // "" : none; else a .glb path
  std::string frame = "obj";  // obj: the cloud's object frame; robot: the robot base's frame
  int top = 10;               // refined grasps drawn, each with its initial grasp
  std::string mesh;           // the object's mesh in the cloud's frame ("" : RefineOptions::mesh)
  // `batch`: path is a folder for <id>.glb (gf-refine --objects).
  void Check(bool batch) const;
};

struct RefineOptions {
  std::string cloud;                    // observations/<id>.h5, or a .pcd / .ply cloud
  int cloud_index = 0;                  // which fused cloud of an observation file
  std::vector<std::string> part_names;  // names of the label values of a PCD/PLY cloud
  std::string category;  // object category for H; "" → from the object id ("hammer_003" → hammer)
  // A mesh of the object in the cloud's frame, for part labels of an unlabelled cloud: its own
  // face labels (object PLY), or CGAL's shape-diameter-function segmentation when it has none.
  std::string mesh;
  int sdf_clusters = 2;         // SDF segmentation: mixture components
  double sdf_smoothing = 0.02;  // SDF segmentation: graph-cut smoothness
  // Which SDF part is the handle: thinnest | thickest | auto (thinnest for a hammer, else
  // thickest).
  std::string sdf_handle = "auto";
  std::string grasps;  // initial grasps (.h5 ours/ACRONYM, .csv, .json); "" → the sampler
  std::vector<std::string> classifiers = {"S", "E"};  // any of S, E, H
  std::string model;                                  // S: gf-train model (model.pt or its folder)
  std::string gripper = "franka_panda";               // configs/grippers/<name>.json or a path
  int top = 10;        // refine the best `top` initial grasps (0: all)
  int print_top = 10;  // grasps printed at the end
  std::string out = "refined.h5";
  // Batch mode (when `objects` is set): every object of the set's `split` that has an observation
  // file <observations>/<id>.h5 is refined into <output_dir>/<id>.h5 (--cloud and --out unused).
  // With H, objects whose category has no handover part are skipped (listed in the summary).
  std::string objects;  // object set folder (manifest.json)
  std::string observations = "observations";
  std::string split = "test";  // train | test | "" (all)
  std::string output_dir = "refined";
  int threads = 0;  // 0: all cores
  bool quiet = false;
  FlowOptions flow;
  SamplerOptions sampler;
  StabilityOptions stability;
  ExecutionOptions execution;
  HandoverOptions handover;
  ScanOptions scan;  // with --scene scan.pcd (refine/scan_input.h)
  SceneExportOptions export_scene;
  void Check() const;
  void Register(OptionRegistry* registry);
};

struct RefinedGrasp {
  Eigen::Matrix4d T_obj_grasp;
  int initial_index = 0;  // position among the initial grasps
  double p = 0.0;         // ∏ᵢ pᵢ after refinement
  double initial_p = 0.0;
  std::vector<double> scores;          // pᵢ per classifier, after
  std::vector<double> initial_scores;  // pᵢ before
};

// With flow.trace: how the flow moved each refined grasp k (in the flow's order; its initial index
// is initial_index[k]). Step 0 is the flow's start, after E's projection; `before_projection` is
// the grasp and its scores before it.
struct RefineTrace {
  std::vector<int> initial_index;
  std::vector<Vector6d> before_projection;
  ScoreBatch before_projection_scores;        // without gradients
  std::vector<ScoreBatch> steps;              // FlowResult::trace
  std::vector<std::vector<Vector6d>> grasps;  // [step][k], FlowResult::trajectory
};

struct RefineSummary {
  std::vector<std::string> classifiers;
  int initial = 0;                   // grasps sampled or read
  std::vector<RefinedGrasp> ranked;  // best first
  int mh_steps = 0;                  // MH iterations used
  // With E (execution.project): grasps turned to the closest executable one before the flow, and
  // grasps for which no executable turn exists (they start the flow as they are).
  int projected = 0;
  int unexecutable = 0;
  // With flow.constrain: flow steps slid along, halved or dropped at the edge of E's reachable set.
  int64_t halved_steps = 0;
  int64_t dropped_steps = 0;
  int64_t slid_steps = 0;
  // With flow.keep "best": grasps handed back from an earlier step than the last (0: the start).
  int kept_earlier = 0;
  int kept_start = 0;
  SamplerCounts sampler_counts;
  // From a scan: the object frame in the robot's base frame (the grasps are also written as
  // T_base_grasp, <out>_base.csv).
  std::optional<Eigen::Matrix4d>
      T_base_obj;  // the sampler chain's attempts and what each scene rule dropped
  double sample_seconds = 0.0;
  double refine_seconds = 0.0;
  double mean_p_before = 0.0;  // over the refined grasps
  double mean_p_after = 0.0;
  RefineTrace trace;  // with flow.trace
};

// The category of an object id: the id without a trailing "_<digits>" ("mug_012" → "mug").
std::string CategoryFromObjectId(const std::string& object_id);

RefineSummary RunRefine(const RefineOptions& options);

struct RefineSetSummary {
  std::vector<std::pair<std::string, RefineSummary>> refined;  // (object id, summary)
  std::vector<std::pair<std::string, std::string>> skipped;    // (id, why)
  std::vector<std::pair<std::string, std::string>> failed;     // (id, error)
};
// Batch mode; per-object failures are caught, reported and listed in the summary.
RefineSetSummary RunRefineObjects(const RefineOptions& options);

}  // namespace gf
