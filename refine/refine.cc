#include "refine/refine.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/grasp_file.h"
#include "core/gripper.h"
#include "core/mesh_io.h"
#include "core/object_batch.h"
#include "core/options.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "core/transform.h"
#include "refine/cloud_input.h"
#include "refine/part_segmentation.h"
#include "refine/refine_output.h"
#include "refine/scan_input.h"
#include "refine/scene_export.h"
#include "refine/stability_classifier.h"
#include "refine/table_classifier.h"
#include "train/compute_threads.h"

#include <spdlog/fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numeric>
#include <optional>

namespace gf {
namespace {

// Owns the classifiers named in the options, in the order given.
struct ClassifierStack {
  std::vector<std::unique_ptr<GraspClassifier>> owned;
  std::vector<const GraspClassifier*> pointers;
  void Add(std::unique_ptr<GraspClassifier> classifier) {
    pointers.push_back(classifier.get());
    owned.push_back(std::move(classifier));
  }
};

// The robot's scene (--scene) with the object's lowest point on its table.
Scene SceneOfCloud(const RefineOptions& options, const ObjectCloud& cloud) {
  Scene scene = LoadScene(ResolveScenePath(options.execution.scene));
  PlaceOnTable(cloud.points, &scene);
  return scene;
}

ClassifierStack BuildClassifiers(const RefineOptions& options,
                                 const ObjectCloud& cloud,
                                 const GripperModel& gripper,
                                 const Scene& scene) {
  ClassifierStack stack;
  for (const std::string& name : options.classifiers) {
    if (name == "S") {
      StabilityOptions stability = options.stability;
      stability.threads = options.threads;
      stack.Add(
          std::make_unique<StabilityClassifier>(options.model, gripper, cloud.points, stability));
    } else if (name == "E") {
      ExecutionOptions execution = options.execution;
      execution.threads = options.threads;
      stack.Add(std::make_unique<ExecutionClassifier>(scene, gripper, execution, cloud.points));
    } else if (name == "H") {
      const std::string category =
          options.category.empty() ? CategoryFromObjectId(cloud.object_id) : options.category;
      const std::string part = options.handover.PartFor(category);
      if (part.empty()) {
        throw InputError(cloud.source + ": classifier H: no handover part for category '" +
                         category + "' (set --handover_part or --handover_parts " + category +
                         ":<part>)");
      }
      if (!cloud.HasLabels()) {
        throw InputError(cloud.source +
                         ": classifier H needs part labels, and this cloud has none (use an "
                         "observation file, or a PCD/PLY with a 'label' field and --part_names)");
      }
      stack.Add(std::make_unique<HandoverClassifier>(
          cloud.points, cloud.labels, cloud.part_names, part, gripper.tcp_depth, options.handover));
    } else if (name == "T") {
      stack.Add(std::make_unique<TableClassifier>(scene, gripper, options.execution));
    }
  }
  return stack;
}

// With E: the grasps E rejects start the flow from the closest executable grasp with the same
// finger contacts (ExecutionClassifier::ClosestExecutable), where one exists.
void ProjectToExecutable(const ClassifierStack& stack,
                         const RefineOptions& options,
                         std::vector<Vector6d>* grasps,
                         RefineSummary* summary) {
  if (!options.execution.project) return;
  const ExecutionClassifier* e = nullptr;
  for (const GraspClassifier* c : stack.pointers) {
    if (c->name() == "E") e = dynamic_cast<const ExecutionClassifier*>(c);
  }
  if (e == nullptr) return;
  std::vector<int> outcome(grasps->size(), 0);  // 0 executable, 1 turned, 2 none found
  ParallelFor(grasps->size(), ResolveThreadCount(options.threads), [&](size_t i, int) {
    const std::optional<Vector6d> closest = e->ClosestExecutable((*grasps)[i]);
    if (!closest) {
      outcome[i] = 2;
    } else if (*closest != (*grasps)[i]) {
      (*grasps)[i] = *closest;
      outcome[i] = 1;
    }
  });
  summary->projected = static_cast<int>(std::count(outcome.begin(), outcome.end(), 1));
  summary->unexecutable = static_cast<int>(std::count(outcome.begin(), outcome.end(), 2));
}

std::vector<double> Probabilities(const ScoreBatch& scores, size_t grasp) {
  std::vector<double> p;
  for (const std::vector<double>& logits : scores.logits) p.push_back(Sigmoid(logits[grasp]));
  return p;
}

// The observed cloud, with part labels from --mesh when the cloud has none: the mesh's own labels,
// or an SDF segmentation of an unlabelled mesh.
ObjectCloud LoadLabelledCloud(const RefineOptions& options) {
  ObjectCloud cloud = LoadObjectCloud(options.cloud, options.cloud_index, options.part_names);
  if (options.mesh.empty() || cloud.HasLabels()) return cloud;
  TriangleMesh mesh = LoadObjectMesh(options.mesh);
  if (!mesh.HasParts()) {
    SdfSegmentationOptions sdf;
    sdf.clusters = options.sdf_clusters;
    sdf.smoothing = options.sdf_smoothing;
    const std::string category =
        options.category.empty() ? CategoryFromObjectId(cloud.object_id) : options.category;
    sdf.handle_rule = options.sdf_handle != "auto" ? options.sdf_handle
                      : category == "hammer"       ? "thinnest"
                                                   : "thickest";
    ApplySegmentation(SegmentMeshBySdf(mesh, sdf), &mesh);
    if (!options.quiet) {
      spdlog::info("{}: SDF segmentation into {} parts", options.mesh, mesh.part_names.size());
    }
  }
  cloud.labels = LabelPointsFromMesh(mesh, cloud.points);
  cloud.part_names = mesh.part_names;
  return cloud;
}

// The grasps the flow starts from: --grasps, or the sampler chain's. Throws InputError when there
// are none.
std::vector<Eigen::Matrix4d> InitialGrasps(const RefineOptions& options,
                                           const ObjectCloud& cloud,
                                           const GripperModel& gripper,
                                           const Scene& robot_scene,
                                           SamplerCounts* counts) {
  std::vector<Eigen::Matrix4d> initial;
  if (!options.grasps.empty()) {
    initial = ReadInitialGrasps(options.grasps);
  } else {
    const SamplerScene scene =
        MakeSamplerScene(robot_scene, cloud.T_obj_camera, options.sampler.scene_rules.table);
    if (scene.cameras_obj.empty() && options.sampler.scene_rules.observed_side && !options.quiet) {
      spdlog::info(
          "{}: the cloud has no camera poses: normals point away from its centroid and "
          "the samplers' view rule is off",
          cloud.source);
    }
    // A chain such as "gpd,uniform": each sampler supplies what the ones before it did not find.
    for (const std::string& name : SamplerChain(options.sampler.Resolved())) {
      const int missing = options.sampler.count - static_cast<int>(initial.size());
      if (missing <= 0) break;
      SamplerOptions one = options.sampler;
      one.sampler = name;
      one.count = missing;
      SamplerCounts found_counts;
      const std::vector<Eigen::Matrix4d> found = SampleGrasps(
          cloud.points, gripper, one, options.flow.seed, cloud.object_id, scene, &found_counts);
      if (!options.quiet || static_cast<int>(found.size()) < missing) {
        spdlog::info("{}: {} sampler: {} of {} grasps ({})",
                     cloud.object_id,
                     name,
                     found.size(),
                     missing,
                     found_counts.Summary());
      }
      *counts += found_counts;
      initial.insert(initial.end(), found.begin(), found.end());
    }
  }
  if (initial.empty()) {
    const std::string chain = options.sampler.Resolved();
    throw InputError(cloud.source + ": the " + chain +
                     " sampler found no grasp on this cloud (try --sampler " + chain +
                     ",uniform or more --sampler_attempts)");
  }
  return initial;
}

// Indices of the best `top` initial grasps by log ∏ pᵢ (0: all), best first; ties keep the lower
// index first.
std::vector<int> BestInitialGrasps(const std::vector<double>& log_p0, int top) {
  std::vector<int> order(log_p0.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return log_p0[a] > log_p0[b]; });
  if (top > 0 && static_cast<int>(order.size()) > top) order.resize(top);
  return order;
}

// Metropolis–Hastings at equal compute: as many forward passes as `steps` flow steps cost, timed
// on these grasps.
int MhStepsAtEqualCompute(const ClassifierStack& stack,
                          const std::vector<Vector6d>& grasps,
                          int steps) {
  auto start = std::chrono::steady_clock::now();
  ScoreGrasps(stack.pointers, grasps, true);
  const double with_gradients = SecondsSince(start);
  start = std::chrono::steady_clock::now();
  ScoreGrasps(stack.pointers, grasps, false);
  const double forward = std::max(SecondsSince(start), 1e-9);
  return std::max(1, static_cast<int>(std::lround(steps * with_gradients / forward)));
}

// The refined grasps with their scores before and after, best first (ties: flow order).
void RankRefined(const FlowResult& result,
                 const ScoreBatch& initial_scores,
                 const std::vector<double>& log_p0,
                 const std::vector<int>& order,
                 RefineSummary* summary) {
  const size_t n = order.size();
  std::vector<RefinedGrasp> refined;
  for (size_t k = 0; k < n; ++k) {
    RefinedGrasp grasp;
    grasp.T_obj_grasp = GraspPose(result.grasps[k]);
    grasp.initial_index = order[k];
    grasp.p = std::exp(Combine(result.final_scores, k).log_p);
    grasp.initial_p = std::exp(log_p0[order[k]]);
    grasp.scores = Probabilities(result.final_scores, k);
    grasp.initial_scores = Probabilities(initial_scores, order[k]);
    summary->mean_p_before += grasp.initial_p / n;
    summary->mean_p_after += grasp.p / n;
    refined.push_back(grasp);
  }
  std::vector<size_t> rank(n);
  std::iota(rank.begin(), rank.end(), 0);
  std::stable_sort(
      rank.begin(), rank.end(), [&](size_t a, size_t b) { return refined[a].p > refined[b].p; });
  for (size_t k : rank) summary->ranked.push_back(refined[k]);
}

}  // namespace

std::string CategoryFromObjectId(const std::string& object_id) {
  size_t end = object_id.size();
  while (end > 0 && std::isdigit(static_cast<unsigned char>(object_id[end - 1]))) --end;
  if (end < object_id.size() && end > 1 &&
      (object_id[end - 1] == '_' || object_id[end - 1] == '-')) {
    return object_id.substr(0, end - 1);
  }
  return object_id;
}

void RefineOptions::Check() const {
  const bool from_scan = IsScanFile(execution.scene);
  CheckOption(!cloud.empty() || !objects.empty() || from_scan,
              "cloud",
              "an observation .h5, .pcd or .ply file (or a scan: --scene scan.pcd)");
  CheckOption(!from_scan || (cloud.empty() && objects.empty()),
              "cloud",
              "no --cloud or --objects with a scan (--scene " + execution.scene +
                  "): the object cloud is segmented from the scan");
  if (from_scan) scan.Check();
  CheckOption(IsObjectSplit(split), "split", kObjectSplits);
  CheckOption(cloud_index >= 0, "cloud_index", "an index >= 0");
  CheckOption(!classifiers.empty(), "classifiers", "a list of S, E, H and/or T (e.g. S,E)");
  for (size_t i = 0; i < classifiers.size(); ++i) {
    const std::string& name = classifiers[i];
    CheckOption(name == "S" || name == "E" || name == "H" || name == "T",
                "classifiers",
                "a list of S, E, H and/or T, got unknown classifier '" + name + "'");
    CheckOption(std::count(classifiers.begin(), classifiers.end(), name) == 1,
                "classifiers",
                "each classifier once, got '" + name + "' twice");
  }
  const bool has_s = std::count(classifiers.begin(), classifiers.end(), "S") > 0;
  CheckOption(!has_s || !model.empty(), "model", "a gf-train model (required by classifier S)");
  CheckOption(top >= 0, "top", "an integer >= 0 (0: refine all)");
  CheckOption(print_top >= 0, "print_top", "an integer >= 0");
  CheckOption(!out.empty() && LowerExtension(out) == "h5", "out", "an output path ending in .h5");
  CheckOption(threads >= 0, "threads", "an integer >= 0 (0: all cores)");
  CheckOption(sdf_clusters >= 2 && sdf_clusters <= 20, "sdf_clusters", "an integer in [2, 20]");
  CheckOption(sdf_smoothing >= 0.0 && sdf_smoothing <= 1.0, "sdf_smoothing", "a value in [0, 1]");
  CheckOption(sdf_handle == "auto" || sdf_handle == "thinnest" || sdf_handle == "thickest",
              "sdf_handle",
              "auto, thinnest or thickest");
  flow.Check();
  sampler.Check();
  stability.Check();
  execution.Check();
  handover.Check();
  export_scene.Check(!objects.empty());
}

void SceneExportOptions::Check(bool batch) const {
  CheckOption(path.empty() || batch || LowerExtension(path) == "glb",
              "export_scene",
              "a .glb path (in batch mode, a folder for <id>.glb), got '" + path + "'");
  CheckOption(frame == "obj" || frame == "robot", "export_frame", "obj or robot");
  CheckOption(top >= 1, "export_top", "an integer >= 1");
}

void RefineOptions::Register(OptionRegistry* r) {
  r->Add("cloud", &cloud, "observed cloud: observations/<id>.h5, or a .pcd / .ply file");
  r->Add("cloud_index", &cloud_index, "which fused cloud of an observation file");
  r->Add("part_names", &part_names, "names of the label values of a PCD/PLY cloud (a,b,...)");
  r->Add("category", &category, "object category for H (default: from the object id)");
  r->Add("mesh", &mesh, "object mesh in the cloud's frame: part labels for an unlabelled cloud");
  r->Add("sdf_clusters", &sdf_clusters, "SDF segmentation of an unlabelled mesh: clusters");
  r->Add("sdf_smoothing", &sdf_smoothing, "SDF segmentation: graph-cut smoothness in [0, 1]");
  r->Add("sdf_handle",
         &sdf_handle,
         "SDF segmentation: the handle is the thinnest | thickest part | auto");
  r->Add("grasps", &grasps, "initial grasps: .h5 (ours or ACRONYM), .csv (16 per line) or .json");
  r->Add("classifiers",
         &classifiers,
         "classifiers combined by product: S (stability), E (execution), H (handover), T (the "
         "hand clear of the table); e.g. S, S,E, S,E,H or S,T");
  r->Add("model", &model, "S: the gf-train model (model.pt or its folder)");
  r->Add("gripper", &gripper, "gripper config name or .json path");
  r->Add("top", &top, "refine the best K initial grasps (0: all)");
  r->Add("print_top", &print_top, "grasps printed at the end");
  r->Add("objects", &objects, "batch mode: object set folder (refines every object of --split)");
  r->Add("observations", &observations, "batch mode: folder of observation files <id>.h5");
  r->Add("split", &split, "batch mode: train | test | validation | empty for all");
  r->Add("output_dir", &output_dir, "batch mode: output folder <id>.h5");
  r->Add("out", &out, "output .h5 (also writes .csv and _options.json beside it)");
  r->Add("threads", &threads, "threads (0: all cores)");
  r->Add("quiet", &quiet, "no console table");
  flow.Register(r);
  sampler.Register(r);
  stability.Register(r);
  execution.Register(r);
  handover.Register(r);
  scan.Register(r);
  r->Add("export_scene",
         &export_scene.path,
         "also write the result as a glTF 2.0 binary (.glb; batch mode: a folder/ for <id>.glb)");
  r->Add("export_frame", &export_scene.frame, "--export_scene frame: obj | robot (the arm's base)");
  r->Add(
      "export_top", &export_scene.top, "--export_scene: refined grasps drawn (with their bases)");
  r->Add("export_mesh", &export_scene.mesh, "--export_scene: the object's mesh ('' : --mesh)");
}

RefineSummary RunRefine(const RefineOptions& options_in) {
  RefineOptions options = options_in;
  options.Check();
  options.sampler.threads = options.threads;
  // libtorch and BLAS single-threaded: S's micro-batches run on `threads` workers of their own,
  // so the VAE's samples and S's logits, and with them the grasps, are the same for any thread
  // count (train/stability_evaluator.h).
  SetComputeThreads(1);
  const GripperModel gripper = LoadGripper(ResolveGripperPath(options.gripper));
  RefineSummary summary;
  ObjectCloud cloud;
  Scene scene;
  if (IsScanFile(options.execution.scene)) {
    const SegmentedScan scan = SegmentScan(options.execution.scene, options.scan);
    cloud = scan.object;
    scene = scan.scene;
    summary.T_base_obj = scan.T_base_obj;
    if (!options.quiet) {
      spdlog::info(
          "{}: table plane of {} points; {} object cluster(s) ({} points); chose {} "
          "({} points)",
          options.execution.scene,
          scan.table_points,
          scan.cluster_sizes.size(),
          fmt::join(scan.cluster_sizes, ", "),
          scan.chosen,
          scan.cluster_sizes[scan.chosen]);
    }
  } else {
    cloud = LoadLabelledCloud(options);
    scene = SceneOfCloud(options, cloud);
  }
  if (cloud.removed_non_finite > 0 && !options.quiet) {
    // A scan's cloud is the chosen object's cluster, not what is left of the scan.
    spdlog::warn(
        "{}: removed {} points or pixels without a valid depth (NaN, inf, 0); the {} has {} "
        "points",
        cloud.source,
        cloud.removed_non_finite,
        summary.T_base_obj ? "object's cluster" : "cloud",
        cloud.points.size());
  }
  const ClassifierStack stack = BuildClassifiers(options, cloud, gripper, scene);

  summary.classifiers = options.classifiers;
  const auto start = std::chrono::steady_clock::now();
  const std::vector<Eigen::Matrix4d> initial =
      InitialGrasps(options, cloud, gripper, scene, &summary.sampler_counts);
  summary.initial = static_cast<int>(initial.size());
  std::vector<Vector6d> g0;
  for (const Eigen::Matrix4d& T : initial) g0.push_back(GraspCoordinates(T));
  const ScoreBatch initial_scores = ScoreGrasps(stack.pointers, g0, false);
  summary.sample_seconds = SecondsSince(start);

  std::vector<double> log_p0(g0.size());
  for (size_t i = 0; i < g0.size(); ++i) log_p0[i] = Combine(initial_scores, i).log_p;
  const std::vector<int> order = BestInitialGrasps(log_p0, options.top);
  std::vector<Vector6d> selected;
  for (int i : order) selected.push_back(g0[i]);
  if (options.flow.trace) {
    summary.trace.initial_index = order;
    summary.trace.before_projection = selected;
    summary.trace.before_projection_scores = ScoreGrasps(stack.pointers, selected, false);
  }
  ProjectToExecutable(stack, options, &selected, &summary);
  if (!options.quiet && (summary.projected > 0 || summary.unexecutable > 0)) {
    spdlog::info(
        "E: {} of {} grasps turned about their closing axis to the closest executable "
        "grasp; {} have no executable turn",
        summary.projected,
        selected.size(),
        summary.unexecutable);
  }

  FlowOptions flow = options.flow;
  if (flow.method == "mh" && flow.mh_steps == 0) {
    flow.mh_steps = MhStepsAtEqualCompute(stack, selected, flow.steps);
  }
  summary.mh_steps = flow.method == "mh" ? flow.mh_steps : 0;
  FlowResult result = RunRefinement(stack.pointers, selected, flow);
  summary.refine_seconds = result.seconds;
  summary.halved_steps = result.halved_steps;
  summary.dropped_steps = result.dropped_steps;
  summary.slid_steps = result.slid_steps;
  if (!options.quiet && result.halved_steps + result.dropped_steps + result.slid_steps > 0) {
    spdlog::info("flow: {} steps slid along, {} halved and {} dropped at a feasible set's edge",
                 result.slid_steps,
                 result.halved_steps,
                 result.dropped_steps);
  }
  const int last_step = flow.method == "mh" ? flow.mh_steps : flow.steps;
  for (const int step : result.kept_step) {
    summary.kept_earlier += step < last_step;
    summary.kept_start += step == 0 && step < last_step;
  }
  if (!options.quiet && summary.kept_earlier > 0) {
    spdlog::info("flow: {} of {} grasps handed back from an earlier step, {} of them the start",
                 summary.kept_earlier,
                 result.kept_step.size(),
                 summary.kept_start);
  }
  RankRefined(result, initial_scores, log_p0, order, &summary);

  WriteRefinedGrasps(options, summary, cloud.object_id);
  if (!options.export_scene.path.empty()) {
    const std::string& mesh_path =
        options.export_scene.mesh.empty() ? options.mesh : options.export_scene.mesh;
    std::optional<TriangleMesh> mesh;
    if (!mesh_path.empty()) mesh = LoadObjectMesh(mesh_path);
    WriteGltfScene(
        options.export_scene.path,
        RefinedScene(options.export_scene, summary, initial, cloud, scene, mesh ? &*mesh : nullptr),
        gripper);
    if (!options.quiet) spdlog::info("3D scene: {}", options.export_scene.path);
  }
  if (options.flow.trajectories) {
    WriteTrajectoryCsv(TrajectoryPath(options.out), result.trajectory, order);
  }
  if (options.flow.trace) {
    summary.trace.steps = std::move(result.trace);
    summary.trace.grasps = std::move(result.trajectory);
    WriteTraceCsv(TracePath(options.out), summary.classifiers, summary.trace);
  }
  if (!options.quiet) LogRefinedGrasps(summary, options.print_top);
  return summary;
}

RefineSetSummary RunRefineObjects(const RefineOptions& options) {
  options.Check();
  ObjectBatchSpec spec;
  spec.stage = "refine";
  spec.objects_dir = options.objects;
  spec.split = options.split;
  spec.output_dir = options.output_dir;
  spec.resume = false;  // every RunRefine writes its own options beside its output
  const ObjectBatch batch(spec);
  const bool with_h = std::count(options.classifiers.begin(), options.classifiers.end(), "H") > 0;
  const auto cloud_path = [&](const ObjectRecord& record) {
    return options.observations + "/" + record.id + ".h5";
  };
  const auto skip = [&](const ObjectRecord& record) -> std::string {
    if (!FileExists(cloud_path(record))) return "no observation file " + cloud_path(record);
    if (with_h && options.handover.PartFor(record.category).empty()) {
      return "no handover part for category " + record.category;
    }
    return "";
  };
  RefineSetSummary summary;
  const ObjectBatchReport report = batch.Run(
      [&](const ObjectRecord& record) {
        RefineOptions one = options;
        one.objects.clear();
        one.cloud = cloud_path(record);
        one.category = record.category;
        one.out = batch.OutputPath(record);
        if (!options.export_scene.path.empty()) {
          one.export_scene.path = options.export_scene.path + "/" + record.id + ".glb";
        }
        if (!options.quiet) spdlog::info("== {} ({})", record.id, record.category);
        summary.refined.emplace_back(record.id, RunRefine(one));
      },
      nullptr,
      skip);
  summary.skipped = report.skipped;
  summary.failed = report.failed;
  batch.LogSummary(report, [&] {
    double before = 0.0, after = 0.0;
    for (const auto& [id, s] : summary.refined) {
      before += s.mean_p_before / summary.refined.size();
      after += s.mean_p_after / summary.refined.size();
    }
    spdlog::info("  mean p over objects {:.3f} -> {:.3f}", before, after);
  });
  return summary;
}

}  // namespace gf
