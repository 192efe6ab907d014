#include "evaluate/evaluate.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/grasp_file.h"
#include "core/gripper.h"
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
#include "evaluate/flow_trace.h"
#include "evaluate/grasp_judge.h"
#include "evaluate/grasp_render.h"
#include "evaluate/onpolicy_grasps.h"
#include "refine/cloud_input.h"
#include "refine/stability_classifier.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>

namespace gf {
namespace {

// renders/<id>.png: Base's top grasps beside those of the most complete GraspFlow method run.
std::string RenderObject(const EvaluateOptions& options,
                         const std::string& cloud_path,
                         const GripperModel& gripper,
                         const std::map<std::string, std::vector<GraspDrawing>>& ranked,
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
    const std::vector<GraspDrawing>& grasps = ranked.at(method);
    for (size_t k = 0; k < grasps.size() && k < static_cast<size_t>(options.render_grasps); ++k) {
      panel.grasps.push_back(grasps[k]);
      panel.grasps.back().rgb = rgb;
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

// The ranked grasps of one method with their labels: rank, ∏pᵢ and the judge's verdict.
std::vector<GraspDrawing> Drawings(const std::vector<Eigen::Matrix4d>& poses,
                                   std::vector<OutcomeRow>::const_iterator rows,
                                   std::vector<OutcomeRow>::const_iterator rows_end) {
  std::vector<GraspDrawing> drawings;
  for (size_t k = 0; k < poses.size() && rows != rows_end; ++k, ++rows) {
    char label[64];
    std::snprintf(label,
                  sizeof(label),
                  "p %.2f  %s%s",
                  rows->p,
                  rows->Stable() ? "held" : (rows->held ? "held, hand in table" : "dropped"),
                  rows->executable ? "" : ", unexecutable");
    drawings.push_back({poses[k], 0xd62728, rows->p, label});
  }
  return drawings;
}

const std::vector<std::string>& KnownMethods() {
  static const std::vector<std::string> names = {
      "Base", "S", "S+T", "S+E", "S+E+H", "S-logD", "MH", "GraspNet", "S-standard"};
  return names;
}

// One refinement setting of an object: a protocol, a base sampler and a placement.
struct Setting {
  std::string protocol;
  std::string sampler;  // a chain joined by '+'
  Placement placement;
  int base_count = 0;          // grasps the sampler draws
  int top = 0;                 // Base keeps the best `top` by S (0: all)
  bool own_selection = false;  // every method picks its own best `top` of the samples file
  EvaluateOptions options;     // with the protocol's step count
};

std::string SettingFolder(const EvaluateOptions& options, const Setting& setting) {
  std::string sampler = setting.sampler;
  std::replace(sampler.begin(), sampler.end(), '+', '_');
  return options.output_dir + "/refined/" + setting.protocol + "/" + sampler + "/p" +
         std::to_string(setting.placement.index);
}

// <folder>/Samples/<id>.h5: all the sampler's grasps of a setting, unmoved, for own selection.
std::string SamplesFile(const Setting& setting, const std::string& id) {
  return SettingFolder(setting.options, setting) + "/Samples/" + id + ".h5";
}

// A method's refine options in a setting: its cloud, scene, category and sampler chain.
RefineOptions SettingRefineOptions(const std::string& method,
                                   const ObjectRecord& record,
                                   const Setting& setting) {
  RefineOptions r = MethodRefineOptions(method, setting.options);
  r.cloud = setting.placement.cloud_path;
  r.category = record.category;
  r.execution.scene = setting.placement.scene_path;
  r.sampler.sampler = setting.sampler;
  std::replace(r.sampler.sampler.begin(), r.sampler.sampler.end(), '+', ',');
  r.sampler.count = setting.base_count;
  return r;
}

// Writes SamplesFile: the sampler's grasps of the setting, scored by S and not moved, in S's
// rank order, as gf-refine writes them. Returns each one's index in the sampler's order.
std::vector<int> WriteSamples(const ObjectRecord& record, const Setting& setting) {
  RefineOptions r = SettingRefineOptions("Base", record, setting);
  r.flow.trace = false;
  r.out = SamplesFile(setting, record.id);
  CreateDirectories(SettingFolder(setting.options, setting) + "/Samples");
  const RefineSummary samples = RunRefine(r);
  std::vector<int> sampler_index;
  for (const RefinedGrasp& g : samples.ranked) sampler_index.push_back(g.initial_index);
  return sampler_index;
}

// One method in one setting: its grasps from RunRefine (Base: the sampler's, ranked by S; the
// others: Base's, refined; with own selection every method, Base too, takes its best `top` of the
// samples file), each judged. Returns the ranked poses; appends the judged rows, whose
// initial_index is always the sampler's index of the base grasp (Base's file holds Base's ranked
// grasps, so a method's index into it goes through `base_indices`, Base's rows' indices in rank
// order, which the Base call fills; with own selection, the samples file's, from WriteSamples).
std::vector<Eigen::Matrix4d> RefineAndJudge(const std::string& method,
                                            const ObjectRecord& record,
                                            const Setting& setting,
                                            const std::string& avoid_part,
                                            GraspJudge* judge,
                                            std::vector<int>* base_indices,
                                            std::vector<OutcomeRow>* rows,
                                            std::vector<TracedGrasp>* traces,
                                            FlowCounts* flows) {
  const std::string& id = record.id;
  const std::string folder = SettingFolder(setting.options, setting);
  RefineOptions r = SettingRefineOptions(method, record, setting);
  r.out = folder + "/" + method + "/" + id + ".h5";
  if (setting.options.export_scenes) {
    r.export_scene.path = folder + "/" + method + "/" + id + ".glb";
    r.export_scene.frame = setting.options.export_frame;
    r.export_scene.mesh = setting.options.objects_dir + "/" + record.mesh;
  }
  if (method == "Base") r.flow.trace = false;
  if (setting.own_selection) {
    r.grasps = SamplesFile(setting, id);
    r.top = setting.top;
  } else if (method == "Base") {
    r.top = setting.top;
  } else {
    r.grasps = folder + "/Base/" + id + ".h5";
  }
  // H needs a part to avoid; on other objects S+E+H is S+E (the paper reports handovers on
  // hammers and spatulas only).
  if (avoid_part.empty()) {
    r.classifiers.erase(std::remove(r.classifiers.begin(), r.classifiers.end(), "H"),
                        r.classifiers.end());
  }
  CreateDirectories(folder + "/" + method);
  const RefineSummary refined = RunRefine(r);
  flows->slid += refined.slid_steps;
  flows->halved += refined.halved_steps;
  flows->dropped += refined.dropped_steps;
  if (method != "Base") flows->refined += static_cast<int64_t>(refined.ranked.size());
  flows->kept_earlier += refined.kept_earlier;
  flows->kept_start += refined.kept_start;
  std::vector<Eigen::Matrix4d> poses;
  for (const RefinedGrasp& g : refined.ranked) poses.push_back(g.T_obj_grasp);
  if (method == "Base" && !setting.own_selection) {
    base_indices->clear();
    for (const RefinedGrasp& g : refined.ranked) base_indices->push_back(g.initial_index);
  }
  if (r.flow.trace) {
    for (TracedGrasp& t : TracedGrasps(refined, *base_indices)) {
      t.protocol = setting.protocol;
      t.sampler = setting.sampler;
      t.placement = setting.placement.index;
      t.object_id = id;
      t.method = method;
      traces->push_back(std::move(t));
    }
  }
  const std::vector<GraspOutcome> outcomes = judge->Judge(poses);
  for (size_t k = 0; k < outcomes.size(); ++k) {
    const GraspOutcome& o = outcomes[k];
    OutcomeRow row;
    row.protocol = setting.protocol;
    row.sampler = setting.sampler;
    row.placement = setting.placement.index;
    row.object_id = id;
    row.category = record.category;
    row.method = method;
    row.rank = static_cast<int>(k);
    row.initial_index = method == "Base" && !setting.own_selection
                            ? refined.ranked[k].initial_index
                            : base_indices->at(refined.ranked[k].initial_index);
    row.p = refined.ranked[k].p;
    row.held = o.held;
    row.hold_fraction = o.hold_fraction;
    row.held_second = o.held_second;
    row.executable = o.executable;
    row.verdict = JudgeVerdictName(o.verdict);
    row.contact = o.contact;
    row.manipulability = o.manipulability;
    row.e_executable = o.e_executable;
    row.away_from_part = o.away_from_part;
    row.has_part = judge->has_avoid_part();
    row.hand_in_table = o.hand_in_table;
    rows->push_back(row);
  }
  return poses;
}

// One object: every setting of both protocols run and judged; its rows are added to the summary
// only when all of them succeeded, so a failed object leaves no partial rows.
void EvaluateObject(const ObjectRecord& record,
                    const EvaluateOptions& options,
                    const GripperModel& gripper,
                    ProgressBar* progress,
                    EvaluateSummary* summary) {
  const std::string& id = record.id;
  const std::string cloud = options.observations_dir + "/" + id + ".h5";
  if (!FileExists(cloud)) throw InputError(cloud + ": no observation file for the object");
  const std::string part = options.handover.PartFor(record.category);
  ObjectLabelerOptions labeler;
  labeler.sim = options.sim;
  labeler.threads = options.threads;
  labeler.hull_cache_dir = options.output_dir + "/.cache";
  ExecutionOptions execution = options.execution;
  execution.threads = ResolveThreadCount(options.threads);
  GraspJudgeOptions judge_options = options.judge;
  judge_options.seed = options.flow.seed;
  GraspJudge judge(record, options.objects_dir, gripper, labeler, execution, judge_options, part);
  const auto has = [&](const char* protocol) {
    return std::find(options.protocols.begin(), options.protocols.end(), protocol) !=
           options.protocols.end();
  };

  std::vector<OutcomeRow> object_rows;
  std::vector<Eigen::Matrix4d> object_poses;  // parallel to object_rows
  std::vector<TracedGrasp> object_traces;
  std::map<std::string, std::vector<GraspDrawing>> shown;  // the first sim setting's grasps
  const auto refine_and_judge =
      [&](const std::string& method, const Setting& setting, std::vector<int>* base_indices) {
        return RefineAndJudge(method,
                              record,
                              setting,
                              part,
                              &judge,
                              base_indices,
                              &object_rows,
                              &object_traces,
                              &summary->flows[setting.protocol + " " + method]);
      };
  if (has("sim")) {
    PlacementOptions upright = options.placement;
    upright.resting_poses = false;  // the object in its own frame, the dataset's cloud
    Setting setting;
    setting.protocol = "sim";
    setting.placement = MakePlacement(upright,
                                      options.execution.scene,
                                      record,
                                      judge.mesh(),
                                      cloud,
                                      "sim",
                                      0,
                                      options.flow.seed,
                                      options.output_dir);
    setting.base_count = options.grasps;
    setting.options = options;
    judge.Place(setting.placement.scene, LoadObjectCloud(setting.placement.cloud_path, 0).points);
    for (const std::string& sampler : options.samplers) {
      setting.sampler = sampler;
      std::vector<int> base_indices;
      for (const std::string& method : summary->methods) {
        std::vector<Eigen::Matrix4d> poses = refine_and_judge(method, setting, &base_indices);
        object_poses.insert(object_poses.end(), poses.begin(), poses.end());
        if (sampler == options.samplers.front()) {
          shown[method] = Drawings(poses, object_rows.end() - poses.size(), object_rows.end());
        }
        progress->Advance();
      }
    }
  }
  if (has("robot")) {
    Setting setting;
    setting.protocol = "robot";
    setting.sampler = options.robot_sampler;
    setting.base_count = options.robot_samples;
    setting.top = options.robot_top;
    setting.own_selection = options.robot_selection == "own";
    setting.options = options;
    setting.options.flow.steps = options.robot_steps;
    for (int k = 0; k < options.placements; ++k) {
      setting.placement = MakePlacement(options.placement,
                                        options.execution.scene,
                                        record,
                                        judge.mesh(),
                                        cloud,
                                        "robot",
                                        k,
                                        options.flow.seed,
                                        options.output_dir);
      judge.Place(setting.placement.scene, LoadObjectCloud(setting.placement.cloud_path, 0).points);
      std::vector<int> base_indices;
      if (setting.own_selection) base_indices = WriteSamples(record, setting);
      for (const std::string& method : summary->robot_methods) {
        const std::vector<Eigen::Matrix4d> poses = refine_and_judge(method, setting, &base_indices);
        object_poses.insert(object_poses.end(), poses.begin(), poses.end());
        progress->Advance();
      }
    }
  }
  if (!options.training_output.empty() && !object_rows.empty()) {
    WriteOnPolicyGrasps(options.training_output + "/" + id + ".h5",
                        judge.Header(),
                        object_rows,
                        object_poses,
                        options.training_round,
                        OptionsToJson(options));
  }
  summary->rows.insert(summary->rows.end(), object_rows.begin(), object_rows.end());
  summary->traces.insert(summary->traces.end(), object_traces.begin(), object_traces.end());
  if (options.render_grasps > 0 && !shown.empty()) {
    const std::string drawn = RenderObject(options, cloud, gripper, shown, id);
    if (!drawn.empty()) summary->renders.push_back(drawn);
  }
}

}  // namespace

RefineOptions MethodRefineOptions(const std::string& method, const EvaluateOptions& options) {
  RefineOptions r;
  r.model = options.model;
  if (!options.gripper.empty()) r.gripper = options.gripper;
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
  } else if (method == "S+T") {
    r.classifiers = {"S", "T"};
  } else if (method == "S+E") {
    r.classifiers = {"S", "E"};
  } else if (method == "S+E+H") {
    r.classifiers = {"S", "E", "H"};
  } else if (method == "S-logD") {
    r.flow.divergence = "logD";
  } else if (method == "MH") {
    // Equal compute: one MH iteration costs one forward pass of S, a flow step one gradient. MH
    // spends it on the point score, as many iterations as it buys (with the box score it would
    // get 13 times fewer).
    r.flow.method = "mh";
    r.stability.score = "point";
    r.flow.mh_steps = static_cast<int>(
        std::lround(options.stability.ForwardPassesPerGradient() * options.flow.steps));
  } else if (method == "GraspNet") {
    r.flow.method = "graspnet";
  } else if (method == "S-standard") {
    r.model = options.standard_model;
  } else {
    throw OptionError("option 'methods': unknown method '" + method +
                      "' (Base, S, S+T, S+E, S+E+H, S-logD, MH, GraspNet, S-standard)");
  }
  return r;
}

void EvaluateOptions::Check() const {
  CheckOption(!objects_dir.empty(), "objects", "a folder with manifest.json");
  CheckOption(!observations_dir.empty(), "observations", "a folder of observation files");
  CheckOption(!model.empty(), "model", "a gf-train model (the robust classifier)");
  CheckOption(!output_dir.empty(), "output", "an output folder");
  CheckOption(IsObjectSplit(split), "split", kObjectSplits);
  CheckOption(!protocols.empty(), "protocol", "sim, robot or both");
  for (const std::string& p : protocols) {
    CheckOption(p == "sim" || p == "robot", "protocol", "names among sim, robot; got '" + p + "'");
  }
  const auto check_methods = [](const std::vector<std::string>& names, const char* field) {
    for (const std::string& m : names) {
      CheckOption(
          std::find(KnownMethods().begin(), KnownMethods().end(), m) != KnownMethods().end(),
          field,
          "names among Base, S, S+T, S+E, S+E+H, S-logD, MH, GraspNet, S-standard; got '" + m +
              "'");
    }
  };
  check_methods(methods, "methods");
  check_methods(robot_methods, "robot_methods");
  CheckOption(!samplers.empty(), "samplers", "at least one base sampler (e.g. gpd+uniform)");
  for (const std::string& chain : samplers) {
    CheckOption(
        !chain.empty() && chain.find(',') == std::string::npos,
        "samplers",
        "sampler chains joined by '+' (gpd+uniform), separated by ','; got '" + chain + "'");
  }
  CheckOption(!robot_sampler.empty(), "robot_sampler", "a sampler chain (e.g. gpd+uniform)");
  std::vector<std::string> chains = samplers;
  chains.push_back(robot_sampler);
  for (std::string chain : chains) {
    std::replace(chain.begin(), chain.end(), '+', ',');
    SamplerOptions one = sampler;
    one.sampler = chain;
    one.Check();  // known names; vae needs --vae_model
  }
  CheckOption(sampler.sampler == SamplerOptions{}.sampler,
              "sampler",
              "not used by gf-evaluate: choose the base samplers with --samplers (sim) and "
              "--robot_sampler (robot)");
  CheckOption(grasps >= 1, "grasps", "at least 1 base grasp per object");
  CheckOption(placements >= 1, "placements", "at least 1 placement per object");
  CheckOption(robot_samples >= 1, "robot_samples", "at least 1 sample per placement");
  CheckOption(robot_top >= 1 && robot_top <= robot_samples,
              "robot_top",
              "1 to robot_samples grasps kept by S");
  CheckOption(robot_steps >= 1, "robot_steps", "at least 1 flow step");
  CheckOption(
      robot_selection == "shared" || robot_selection == "own", "robot_selection", "shared or own");
  CheckOption(threads >= 0, "threads", "0 (all cores) or a positive count");
  CheckOption(render_grasps >= 0, "render_grasps", "a count >= 0 (0: no renders)");
  CheckOption(export_frame == "obj" || export_frame == "robot", "export_frame", "obj or robot");
  CheckOption(training_round >= 0, "training_round", "a round number >= 0");
  placement.Check();
  judge.Check();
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
  r->Add("gripper", &gripper, "gripper config name or .json path ('' : the model's own)");
  r->Add("output", &output_dir, "report folder");
  r->Add("split",
         &split,
         "objects evaluated: test, train, validation (the train objects gf-train --eval_split "
         "validation holds out) or '' (all)");
  r->Add("object_ids", &object_ids, "only these objects (empty: the whole split)");
  r->Add("protocol", &protocols, "protocols run: sim (Fig. 3), robot (Fig. 4, Table I) or both");
  r->Add("samplers", &samplers, "sim: base samplers, chains joined by '+' (gpd+uniform,antipodal)");
  r->Add("methods", &methods, "sim: methods compared with Base: S,S+T,S+E,S+E+H,S-logD,MH,...");
  r->Add("grasps", &grasps, "sim: base grasps per object and sampler (every one is refined)");
  r->Add("placements", &placements, "robot: table placements per object");
  r->Add("robot_sampler", &robot_sampler, "robot: the base sampler chain");
  r->Add("robot_samples", &robot_samples, "robot: grasps sampled per placement");
  r->Add("robot_top", &robot_top, "robot: the best K by S are Base and are refined");
  r->Add("robot_selection",
         &robot_selection,
         "robot: shared (every method refines Base's best K by S; grasp-by-grasp pairs) | own "
         "(each method refines its own best K of the samples by its classifiers' product, as "
         "gf-refine --top does)");
  r->Add("robot_steps", &robot_steps, "robot: flow steps (the paper: 50)");
  r->Add("robot_methods", &robot_methods, "robot: methods compared with Base");
  r->Add("threads", &threads, "worker threads (0: all cores)");
  r->Add("render_grasps", &render_grasps, "top grasps drawn per method in renders/<id>.png");
  r->Add("export_scenes",
         &export_scenes,
         "also write every refinement as a glTF scene <method>/<id>.glb beside its grasps");
  r->Add("export_frame", &export_frame, "--export_scenes frame: robot (the arm's base) | obj");
  r->Add("training_output",
         &training_output,
         "write every judged grasp of an object as labelled training data <dir>/<id>.h5 (on-policy "
         "grasps for gf-train --onpolicy; run it with --split train)");
  r->Add("training_round", &training_round, "the data round stored with --training_output");
  r->Add("progress", &progress, "show a progress bar");
  placement.Register(r);
  judge.Register(r);
  sim.Register(r);
  flow.Register(r);
  sampler.Register(r);
  stability.Register(r);
  execution.Register(r);
  handover.Register(r);
}

namespace {

// The chains with "auto" replaced by the sampler it stands for (SamplerOptions::Resolved), so that
// reports and folders name the real sampler.
EvaluateOptions WithResolvedSamplers(EvaluateOptions options) {
  const auto resolve = [&](std::string chain) {
    std::replace(chain.begin(), chain.end(), '+', ',');
    SamplerOptions one = options.sampler;
    one.sampler = chain;
    std::string resolved = one.Resolved();
    std::replace(resolved.begin(), resolved.end(), ',', '+');
    return resolved;
  };
  for (std::string& chain : options.samplers) chain = resolve(chain);
  options.robot_sampler = resolve(options.robot_sampler);
  return options;
}

// The gripper is the one the stability model was trained for; a --gripper or a standard model for
// another one is refused before any object is evaluated.
EvaluateOptions WithModelGripper(EvaluateOptions options) {
  if (!StabilityClassifierAvailable()) {
    if (options.gripper.empty()) options.gripper = "franka_panda";
    return options;
  }
  const std::string trained_for = StabilityModelGripper(options.model);
  if (!options.gripper.empty() &&
      LoadGripper(ResolveGripperPath(options.gripper)).name != trained_for) {
    throw InputError(options.model + ": the model was trained for gripper '" + trained_for +
                     "', but --gripper is '" + options.gripper + "'");
  }
  if (!options.standard_model.empty()) {
    const std::string standard_for = StabilityModelGripper(options.standard_model);
    if (standard_for != trained_for) {
      throw InputError(options.standard_model + ": the standard model was trained for gripper '" +
                       standard_for + "', but --model (" + options.model + ") for '" + trained_for +
                       "'");
    }
  }
  if (options.gripper.empty()) options.gripper = trained_for;
  return options;
}

}  // namespace

EvaluateSummary RunEvaluate(const EvaluateOptions& given) {
  given.Check();
  const EvaluateOptions options = WithModelGripper(WithResolvedSamplers(given));
  const GripperModel gripper = LoadGripper(ResolveGripperPath(options.gripper));
  ObjectBatchSpec spec;
  spec.stage = "evaluate";
  spec.objects_dir = options.objects_dir;
  spec.object_ids = options.object_ids;
  spec.split = options.split;
  spec.output_dir = options.output_dir;
  spec.options_json = OptionsToJson(options);
  spec.resume = false;  // the report needs every object's rows
  const ObjectBatch batch(spec);

  const auto with_base = [&](const std::vector<std::string>& methods) {
    std::vector<std::string> run = {"Base"};
    for (const std::string& m : methods) {
      if (m == "Base") continue;
      if (m == "S-standard" && options.standard_model.empty()) {
        spdlog::warn("evaluate: no --standard_model; S-standard is skipped");
        continue;
      }
      run.push_back(m);
    }
    return run;
  };
  const auto has = [&](const char* protocol) {
    return std::find(options.protocols.begin(), options.protocols.end(), protocol) !=
           options.protocols.end();
  };
  EvaluateSummary summary;
  size_t steps_per_object = 0;
  if (has("sim")) {
    summary.methods = with_base(options.methods);
    steps_per_object += options.samplers.size() * summary.methods.size();
    spdlog::info("evaluate: sim protocol, {} base grasps per object from each of {}; methods {}",
                 options.grasps,
                 fmt::join(options.samplers, ", "),
                 fmt::join(summary.methods, ", "));
  }
  if (has("robot")) {
    summary.robot_methods = with_base(options.robot_methods);
    steps_per_object += options.placements * summary.robot_methods.size();
    spdlog::info(
        "evaluate: robot protocol, {} placements per object, top {} of {} samples ({}), "
        "{} steps; methods {}",
        options.placements,
        options.robot_top,
        options.robot_samples,
        options.robot_sampler,
        options.robot_steps,
        fmt::join(summary.robot_methods, ", "));
  }
  spdlog::info(
      "evaluate: {} objects; held by a vote of {} trials{}; stable: held, the hand clear of the "
      "table",
      batch.selected().size(),
      options.judge.votes,
      options.judge.self_agreement ? ", each grasp voted on twice" : "");
  ProgressBar progress("evaluate", batch.todo().size() * steps_per_object, options.progress);
  summary.objects = batch.Run(
      [&](const ObjectRecord& record) {
        EvaluateObject(record, options, gripper, &progress, &summary);
      },
      &progress);
  summary.seconds = batch.Seconds();
  for (const auto& [key, flow] : summary.flows) {
    if (flow.slid + flow.halved + flow.dropped > 0) {
      spdlog::info(
          "evaluate: {}: flow steps at a feasible set's edge (E's, T's): {} slid along, {} halved, "
          "{} dropped",
          key,
          flow.slid,
          flow.halved,
          flow.dropped);
    }
    if (flow.kept_earlier > 0) {
      spdlog::info(
          "evaluate: {}: {} of {} grasps handed back from an earlier step, {} of them the start",
          key,
          flow.kept_earlier,
          flow.refined,
          flow.kept_start);
    }
  }
  batch.LogSummary(summary.objects);
  return summary;
}

}  // namespace gf
