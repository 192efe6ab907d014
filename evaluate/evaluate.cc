#include "evaluate/evaluate.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/grasp_file.h"
#include "core/json_utils.h"
#include "core/mesh_io.h"
#include "core/object_batch.h"
#include "core/observation_file.h"
#include "core/options.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "core/rng.h"
#include "core/transform.h"
#include "datagen/grasp_labeler.h"
#include "evaluate/grasp_judge.h"
#include "evaluate/grasp_render.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

namespace gf {
namespace {

// The scene of `options.scene` with the object at a random pose on the table; written to `path`
// so that refine (through --scene) and the judge see the same table.
Scene WriteObjectScene(const EvaluateOptions& options,
                       const std::string& object_id,
                       const std::string& path) {
  nlohmann::json json = ReadJsonFile(ResolveScenePath(options.execution.scene));
  Rng rng(options.flow.seed, HashString(object_id + "/table_pose"));
  const double x = rng.Uniform(options.table_x_min, options.table_x_max);
  const double y = rng.Uniform(options.table_y_min, options.table_y_max);
  const double yaw = rng.Uniform(-kPi, kPi);
  json["name"] = json.value("name", std::string("scene")) + "/" + object_id;
  json["object"] = {
      {"frame", "T_world_obj"}, {"translation", {x, y, 0.0}}, {"rpy", {0.0, 0.0, yaw}}};
  WriteJsonFile(path, json);
  return LoadScene(path);
}

// renders/<id>.png: Base's top grasps beside those of the most complete GraspFlow method run.
std::string RenderObject(const EvaluateOptions& options,
                         const std::string& cloud_path,
                         const GripperModel& gripper,
                         const std::map<std::string, std::vector<Eigen::Matrix4d>>& ranked,
                         const std::string& id) {
  std::string best;
  for (const char* m : {"S+E+H", "S+E", "S"}) {
    if (ranked.count(m)) {
      best = m;
      break;
    }
  }
  if (best.empty() || !ranked.count("Base")) return "";
  const auto top = [&](const std::string& method, uint32_t rgb) {
    GraspPanel panel;
    panel.title = method;
    const std::vector<Eigen::Matrix4d>& poses = ranked.at(method);
    for (size_t k = 0; k < poses.size() && k < static_cast<size_t>(options.render_grasps); ++k) {
      panel.grasps.push_back({poses[k], rgb});
    }
    return panel;
  };
  const ObservationSet observations = ReadObservationFile(cloud_path);
  const std::string relative = "renders/" + id + ".png";
  CreateDirectories(options.output_dir + "/renders");
  WritePng(options.output_dir + "/" + relative,
           RenderGraspPanels(
               observations.clouds.at(0), gripper, {top("Base", 0xd62728), top(best, 0x2ca02c)}));
  return relative;
}

const std::vector<std::string>& KnownMethods() {
  static const std::vector<std::string> names = {
      "Base", "S", "S+E", "S+E+H", "S-logD", "MH", "GraspNet", "S-standard"};
  return names;
}

// One method on one object: its grasps from RunRefine (Base: the sampler's, ranked by S; the
// others: Base's, refined), each judged. Returns the ranked poses; appends the judged rows.
std::vector<Eigen::Matrix4d> RefineAndJudge(const std::string& method,
                                            const ObjectRecord& record,
                                            const EvaluateOptions& options,
                                            const std::string& cloud,
                                            const std::string& scene_path,
                                            const std::string& avoid_part,
                                            GraspJudge* judge,
                                            std::vector<OutcomeRow>* rows) {
  const std::string& id = record.id;
  RefineOptions r = MethodRefineOptions(method, options);
  r.cloud = cloud;
  r.category = record.category;
  r.execution.scene = scene_path;
  r.out = options.output_dir + "/refined/" + method + "/" + id + ".h5";
  if (method != "Base") r.grasps = options.output_dir + "/refined/Base/" + id + ".h5";
  // H needs a part to avoid; on other objects S+E+H is S+E (the paper reports handovers on
  // hammers and spatulas only).
  if (avoid_part.empty()) {
    r.classifiers.erase(std::remove(r.classifiers.begin(), r.classifiers.end(), "H"),
                        r.classifiers.end());
  }
  CreateDirectories(options.output_dir + "/refined/" + method);
  const RefineSummary refined = RunRefine(r);
  std::vector<Eigen::Matrix4d> poses;
  for (const RefinedGrasp& g : refined.ranked) poses.push_back(g.T_obj_grasp);
  const std::vector<GraspOutcome> outcomes = judge->Judge(poses);
  for (size_t k = 0; k < outcomes.size(); ++k) {
    OutcomeRow row;
    row.object_id = id;
    row.category = record.category;
    row.method = method;
    row.rank = static_cast<int>(k);
    row.initial_index = refined.ranked[k].initial_index;
    row.p = refined.ranked[k].p;
    row.stable = outcomes[k].stable;
    row.executable = outcomes[k].executable;
    row.away_from_part = outcomes[k].away_from_part;
    row.has_part = judge->has_avoid_part();
    rows->push_back(row);
  }
  return poses;
}

// One object: placed on the table, every method run and judged; its rows are added to the summary
// only when all methods succeeded, so a failed object leaves no partial rows.
void EvaluateObject(const ObjectRecord& record,
                    const EvaluateOptions& options,
                    const GripperModel& gripper,
                    ProgressBar* progress,
                    EvaluateSummary* summary) {
  const std::string& id = record.id;
  const std::string cloud = options.observations_dir + "/" + id + ".h5";
  if (!FileExists(cloud)) throw InputError(cloud + ": no observation file for the object");
  const std::string scene_path = options.output_dir + "/scenes/" + id + ".json";
  CreateDirectories(options.output_dir + "/scenes");
  const Scene scene = WriteObjectScene(options, id, scene_path);
  const std::string part = options.handover.PartFor(record.category);
  ObjectLabelerOptions labeler;
  labeler.sim = options.sim;
  labeler.threads = options.threads;
  labeler.hull_cache_dir = options.output_dir + "/.cache";
  ExecutionOptions execution = options.execution;
  execution.threads = ResolveThreadCount(options.threads);
  GraspJudge judge(record, options.objects_dir, gripper, labeler, scene, execution, part);

  std::vector<OutcomeRow> object_rows;
  std::map<std::string, std::vector<Eigen::Matrix4d>> ranked_poses;
  for (const std::string& method : summary->methods) {
    ranked_poses[method] =
        RefineAndJudge(method, record, options, cloud, scene_path, part, &judge, &object_rows);
    progress->Advance();
  }
  summary->rows.insert(summary->rows.end(), object_rows.begin(), object_rows.end());
  if (options.render_grasps > 0) {
    const std::string shown = RenderObject(options, cloud, gripper, ranked_poses, id);
    if (!shown.empty()) summary->renders.push_back(shown);
  }
}

}  // namespace

RefineOptions MethodRefineOptions(const std::string& method, const EvaluateOptions& options) {
  RefineOptions r;
  r.model = options.model;
  r.flow = options.flow;
  r.sampler = options.sampler;
  r.sampler.count = options.grasps;
  r.stability = options.stability;
  r.execution = options.execution;
  r.handover = options.handover;
  r.top = 0;  // every base grasp is refined
  r.print_top = 0;
  r.quiet = true;
  r.threads = options.threads;
  r.classifiers = {"S"};
  if (method == "Base") {
    r.flow.steps = 0;  // scored and ranked by S, not moved
  } else if (method == "S") {
  } else if (method == "S+E") {
    r.classifiers = {"S", "E"};
  } else if (method == "S+E+H") {
    r.classifiers = {"S", "E", "H"};
  } else if (method == "S-logD") {
    r.flow.divergence = "logD";
  } else if (method == "MH") {
    // Equal compute: one MH iteration costs one forward pass of S, a flow step one gradient.
    r.flow.method = "mh";
    r.flow.mh_steps = static_cast<int>(
        std::lround(options.stability.ForwardPassesPerGradient() * options.flow.steps));
  } else if (method == "GraspNet") {
    r.flow.method = "graspnet";
  } else if (method == "S-standard") {
    r.model = options.standard_model;
  } else {
    throw OptionError("option 'methods': unknown method '" + method +
                      "' (Base, S, S+E, S+E+H, S-logD, MH, GraspNet, S-standard)");
  }
  return r;
}

void EvaluateOptions::Check() const {
  CheckOption(!objects_dir.empty(), "objects", "a folder with manifest.json");
  CheckOption(!observations_dir.empty(), "observations", "a folder of observation files");
  CheckOption(!model.empty(), "model", "a gf-train model (the robust classifier)");
  CheckOption(!output_dir.empty(), "output", "an output folder");
  CheckOption(
      split.empty() || split == "train" || split == "test", "split", "\"\", \"train\" or \"test\"");
  for (const std::string& m : methods) {
    CheckOption(
        std::find(KnownMethods().begin(), KnownMethods().end(), m) != KnownMethods().end(),
        "methods",
        "names among Base, S, S+E, S+E+H, S-logD, MH, GraspNet, S-standard; got '" + m + "'");
  }
  CheckOption(grasps >= 1, "grasps", "at least 1 base grasp per object");
  CheckOption(threads >= 0, "threads", "0 (all cores) or a positive count");
  CheckOption(render_grasps >= 0, "render_grasps", "a count >= 0 (0: no renders)");
  CheckOption(table_x_min <= table_x_max && table_y_min <= table_y_max,
              "table_x_min",
              "min <= max for the object's table position");
  sim.Check();
  flow.Check();
  sampler.Check();
  stability.Check();
  execution.Check();
  handover.Check();
}

void EvaluateOptions::Register(OptionRegistry* r) {
  r->Add("objects", &objects_dir, "object set folder (manifest.json from gf-datasets)");
  r->Add("observations", &observations_dir, "folder of observation files (gf-datasets render)");
  r->Add("model", &model, "the robust stability model (gf-train output folder or model.pt)");
  r->Add("standard_model", &standard_model, "the standard model, for S-standard ('' : skip it)");
  r->Add("output", &output_dir, "report folder");
  r->Add("split", &split, "objects evaluated: test, train or '' (all)");
  r->Add("object_ids", &object_ids, "only these objects (empty: the whole split)");
  r->Add("methods", &methods, "methods compared with Base: S,S+E,S+E+H,S-logD,MH,GraspNet,...");
  r->Add("grasps", &grasps, "base grasps per object (every one is refined)");
  r->Add("threads", &threads, "worker threads (0: all cores)");
  r->Add("render_grasps", &render_grasps, "top grasps drawn per method in renders/<id>.png");
  r->Add("progress", &progress, "show a progress bar");
  r->Add("table_x_min", &table_x_min, "object position on the table, world x range, m");
  r->Add("table_x_max", &table_x_max, "object position on the table, world x range, m");
  r->Add("table_y_min", &table_y_min, "object position on the table, world y range, m");
  r->Add("table_y_max", &table_y_max, "object position on the table, world y range, m");
  sim.Register(r);
  flow.Register(r);
  sampler.Register(r);
  stability.Register(r);
  execution.Register(r);
  handover.Register(r);
}

EvaluateSummary RunEvaluate(const EvaluateOptions& options) {
  options.Check();
  const GripperModel gripper = LoadGripper(ResolveGripperPath("franka_panda"));
  ObjectBatchSpec spec;
  spec.stage = "evaluate";
  spec.objects_dir = options.objects_dir;
  spec.object_ids = options.object_ids;
  spec.split = options.split;
  spec.output_dir = options.output_dir;
  spec.options_json = OptionsToJson(options);
  spec.resume = false;  // the report needs every object's rows
  const ObjectBatch batch(spec);

  EvaluateSummary summary;
  summary.methods = {"Base"};
  for (const std::string& m : options.methods) {
    if (m == "Base") continue;
    if (m == "S-standard" && options.standard_model.empty()) {
      spdlog::warn("evaluate: no --standard_model; S-standard is skipped");
      continue;
    }
    summary.methods.push_back(m);
  }
  spdlog::info("evaluate: {} objects, {} base grasps each, methods {}",
               batch.selected().size(),
               options.grasps,
               fmt::join(summary.methods, ", "));
  ProgressBar progress("evaluate", batch.todo().size() * summary.methods.size(), options.progress);
  summary.objects = batch.Run(
      [&](const ObjectRecord& record) {
        EvaluateObject(record, options, gripper, &progress, &summary);
      },
      &progress);
  summary.seconds = batch.Seconds();
  batch.LogSummary(summary.objects);
  return summary;
}

}  // namespace gf
