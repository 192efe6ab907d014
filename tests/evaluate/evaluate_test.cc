// RunEvaluate end to end on two procedural objects, with a tiny stability model trained here.
#include "evaluate/evaluate.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/grasp_file.h"
#include "core/gripper.h"
#include "core/manifest.h"
#include "core/mesh_io.h"
#include "datasets/object_set.h"
#include "datasets/render_observations.h"
#include "train/synthetic_data.h"
#include "train/trainer.h"

#include <assimp/Importer.hpp>
#include <assimp/scene.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <set>
#include <tuple>

namespace gf {
namespace {
namespace fs = std::filesystem;

// Objects, observations and a model, made once per test process.
const std::string& Fixture() {
  static const std::string dir = [] {
    const std::string d = ::testing::TempDir() + "/evaluate_test_" + std::to_string(getpid());
    fs::remove_all(d);
    GenerateObjectsOptions objects;
    objects.output_dir = d + "/objects";
    objects.categories = {"box", "hammer"};
    objects.objects_per_category = 1;
    RunGenerateObjects(objects);
    RenderObservationsOptions render;
    render.objects_dir = d + "/objects";
    render.output_dir = d + "/observations";
    render.clouds_per_object = 1;
    render.render.camera = {320, 240, 192.0, 192.0, 160.0, 120.0};
    render.render.points_per_cloud = 256;
    render.progress = false;
    RunRenderObservations(render);
    TrainOptions train;
    train.output_dir = d + "/model";
    train.network = testing::TinyNetwork();
    train.epochs = 1;
    train.batch_size = 16;
    train.micro_batch = 8;
    train.threads = 2;
    train.progress = false;
    Train(testing::SyntheticData(2, 1, 16, 64),
          train,
          LoadGripper(ResolveGripperPath("franka_panda")));
    return d;
  }();
  return dir;
}

EvaluateOptions SmallEvaluation(const std::string& out) {
  EvaluateOptions options;
  options.objects_dir = Fixture() + "/objects";
  options.observations_dir = Fixture() + "/observations";
  options.model = Fixture() + "/model";
  options.output_dir = Fixture() + "/" + out;
  options.split = "";  // both objects
  options.methods = {"S", "S+T", "S+E", "S+E+H", "MH", "GraspNet"};
  options.samplers = {"gpd+uniform"};
  options.grasps = 4;
  options.flow.steps = 3;
  options.placements = 1;
  options.robot_samples = 6;
  options.robot_top = 3;
  options.robot_steps = 3;
  options.robot_methods = {"S", "S+E"};
  options.threads = 2;
  options.progress = false;
  return options;
}

TEST(RunEvaluate, BothProtocolsRefineTheSameBaseGraspsAndJudgeEveryOne) {
  EvaluateOptions options = SmallEvaluation("report");
  options.training_output = options.output_dir + "/onpolicy";
  options.training_round = 2;
  const EvaluateSummary summary = RunEvaluate(options);
  ASSERT_TRUE(summary.objects.failed.empty()) << summary.objects.failed[0].second;
  EXPECT_EQ(summary.methods,
            (std::vector<std::string>{"Base", "S", "S+T", "S+E", "S+E+H", "MH", "GraspNet"}));
  EXPECT_EQ(summary.robot_methods, (std::vector<std::string>{"Base", "S", "S+E"}));
  std::map<std::tuple<std::string, std::string, std::string>, std::set<int>> initial;
  for (const OutcomeRow& row : summary.rows) {
    initial[{row.protocol, row.method, row.object_id}].insert(row.initial_index);
    EXPECT_EQ(row.has_part, row.category == "hammer") << row.object_id;
    EXPECT_TRUE(row.hold_fraction >= 0.0 && row.hold_fraction <= 1.0);
    EXPECT_EQ(row.executable, row.verdict == "executable") << row.verdict;
    // The hand in the table is a grasp collision of the judge's arm too, whenever its IK got
    // there; an executable grasp has none.
    if (row.contact.rfind("panda_hand/", 0) == 0 && row.verdict == "grasp_collision") {
      EXPECT_TRUE(row.hand_in_table) << row.contact;
    }
    if (row.executable) EXPECT_FALSE(row.hand_in_table);
    // T keeps the open hand out of the table; the judge's own hand boxes agree.
    if (row.method == "S+T") EXPECT_FALSE(row.hand_in_table) << row.object_id << " " << row.rank;
  }
  ASSERT_EQ(initial.size(), 20u);  // (7 sim + 3 robot methods) × 2 objects
  // Each refining method's flow counts: every judged grasp of it was refined, and the ones handed
  // back from an earlier step (--keep best) are a part of them.
  std::map<std::string, int64_t> judged;
  for (const OutcomeRow& row : summary.rows) ++judged[row.protocol + " " + row.method];
  for (const auto& [key, count] : judged) {
    const FlowCounts& flow = summary.flows.at(key);
    EXPECT_EQ(flow.refined, key.find("Base") != std::string::npos ? 0 : count) << key;
    EXPECT_LE(flow.kept_earlier, flow.refined) << key;
    EXPECT_LE(flow.kept_start, flow.kept_earlier) << key;
  }
  for (const auto& [key, indices] : initial) {
    const auto& [protocol, method, id] = key;
    // A permutation of Base's grasps in the same setting.
    EXPECT_EQ(indices, initial.at({protocol, "Base", id}))
        << protocol << " " << method << " " << id;
    if (protocol == "robot") {
      EXPECT_EQ(indices.size(), 3u) << method;  // the top 3 of 6 samples
    }
  }
  for (const char* id : {"box_000", "hammer_000"}) {
    const std::string out = options.output_dir;
    EXPECT_TRUE(FileExists(out + "/scenes/" + id + "_sim_p0.json"));
    EXPECT_TRUE(FileExists(out + "/scenes/" + id + "_robot_p0.json"));
    // One scene for the judge and E: the object rests on its lowest mesh vertex, and the scene
    // says so, so that refine does not put the lowest observed point on the table instead.
    const ObjectManifest manifest = ReadManifest(options.objects_dir + "/manifest.json");
    const TriangleMesh mesh = ReadObjectPly(options.objects_dir + "/" + manifest.Find(id)->mesh);
    for (const char* protocol : {"sim", "robot"}) {
      const Scene scene = LoadScene(out + "/scenes/" + id + "_" + protocol + "_p0.json");
      EXPECT_FALSE(scene.place_on_table) << id << " " << protocol;
      double lowest = 1e9;
      for (const Eigen::Vector3d& v : mesh.vertices) {
        lowest = std::min(lowest, (scene.T_world_obj * v.homogeneous()).z());
      }
      EXPECT_NEAR(lowest, scene.table_height, 1e-6) << id << " " << protocol;
    }
    EXPECT_TRUE(
        FileExists(out + "/observations/" + id + "_robot_p0.h5"));  // seen in its resting pose
    EXPECT_TRUE(FileExists(out + "/refined/sim/gpd_uniform/p0/S+E/" + id + ".h5"));
    EXPECT_TRUE(FileExists(out + "/refined/robot/gpd_uniform/p0/S+E/" + id + ".h5"));
    EXPECT_TRUE(FileExists(out + "/renders/" + id + ".png"));
  }

  // On-policy training data: every judged grasp of an object, labelled by the vote, its parent the
  // Base grasp it was refined from.
  for (const char* id : {"box_000", "hammer_000"}) {
    std::vector<const OutcomeRow*> rows;
    for (const OutcomeRow& row : summary.rows)
      if (row.object_id == id) rows.push_back(&row);
    const GraspSet set = ReadGraspFile(options.training_output + "/" + id + ".h5");
    ASSERT_EQ(set.size(), rows.size()) << id;
    ASSERT_EQ(set.parent_index.size(), rows.size());
    for (size_t i = 0; i < rows.size(); ++i) {
      EXPECT_EQ(set.object_in_gripper[i], rows[i]->held ? 1 : 0) << i;
      EXPECT_EQ(set.source[i], static_cast<uint8_t>(GraspSource::kOnPolicy));
      const OutcomeRow& parent = *rows[static_cast<size_t>(set.parent_index[i])];
      EXPECT_EQ(parent.method, "Base") << i;
      EXPECT_EQ(parent.protocol, rows[i]->protocol);
      EXPECT_EQ(parent.initial_index, rows[i]->initial_index);
    }
    EXPECT_GT(set.object.mass, 0.0);
  }

  // The same options give the same judged grasps.
  const EvaluateSummary again = RunEvaluate(SmallEvaluation("report_again"));
  ASSERT_EQ(again.rows.size(), summary.rows.size());
  for (size_t i = 0; i < summary.rows.size(); ++i) {
    EXPECT_EQ(again.rows[i].held, summary.rows[i].held) << i;
    EXPECT_EQ(again.rows[i].hand_in_table, summary.rows[i].hand_in_table) << i;
    EXPECT_EQ(again.rows[i].hold_fraction, summary.rows[i].hold_fraction) << i;
    EXPECT_EQ(again.rows[i].executable, summary.rows[i].executable) << i;
    EXPECT_EQ(again.rows[i].p, summary.rows[i].p) << i;
  }
}

// --robot_selection own: Base is the same as with shared selection, and each method refines the
// best robot_top of all the samples by its own classifiers (gf-refine --top's pick on the samples
// file), its rows indexed in the sampler's order as Base's are.
TEST(RunEvaluate, OwnSelectionLetsEachMethodPickItsBestSamples) {
  EvaluateOptions all = SmallEvaluation("report_all_samples");
  all.object_ids = {"hammer_000"};
  all.protocols = {"robot"};
  all.robot_methods = {};
  all.robot_top = all.robot_samples;  // Base: every sample, in S's order
  all.render_grasps = 0;
  EvaluateOptions own = all;
  own.output_dir = Fixture() + "/report_own_selection";
  own.robot_top = 3;
  own.robot_methods = {"S+E+H"};
  own.robot_selection = "own";
  // H steep at 12 cm from the handle, so that it, not S, decides which samples S+E+H takes.
  own.handover.gain = 1000.0;
  own.handover.threshold = 0.12;
  const EvaluateSummary a = RunEvaluate(all), b = RunEvaluate(own);
  ASSERT_TRUE(a.objects.failed.empty() && b.objects.failed.empty());
  const auto rows_of = [](const EvaluateSummary& s, const std::string& method) {
    std::vector<const OutcomeRow*> rows;
    for (const OutcomeRow& r : s.rows)
      if (r.method == method) rows.push_back(&r);
    return rows;
  };
  // The sampler's index of the k-th sample by S; Base is its first 3 with own selection too.
  std::vector<int> sampler_index;
  for (const OutcomeRow* r : rows_of(a, "Base")) sampler_index.push_back(r->initial_index);
  ASSERT_EQ(sampler_index.size(), 6u);
  const auto base = rows_of(b, "Base");
  ASSERT_EQ(base.size(), 3u);
  for (size_t k = 0; k < 3; ++k) EXPECT_EQ(base[k]->initial_index, sampler_index[k]) << k;

  // The samples file holds all 6, in S's order; S+E+H starts from its own best 3 of them.
  const std::string folder = own.output_dir + "/refined/robot/gpd_uniform/p0";
  ASSERT_EQ(ReadGraspFile(folder + "/Samples/hammer_000.h5").size(), 6u);
  RefineOptions pick = MethodRefineOptions("S+E+H", own);
  pick.grasps = folder + "/Samples/hammer_000.h5";
  pick.cloud = own.output_dir + "/observations/hammer_000_robot_p0.h5";
  pick.execution.scene = own.output_dir + "/scenes/hammer_000_robot_p0.json";
  pick.category = "hammer";
  pick.top = 3;
  pick.flow.steps = 0;
  pick.out = ::testing::TempDir() + "/own_selection_pick.h5";
  std::set<int> expected, got;
  for (const RefinedGrasp& g : RunRefine(pick).ranked) {
    expected.insert(sampler_index.at(static_cast<size_t>(g.initial_index)));
  }
  for (const OutcomeRow* r : rows_of(b, "S+E+H")) got.insert(r->initial_index);
  EXPECT_EQ(got, expected);
  EXPECT_EQ(got.size(), 3u);
  // Not S's pick: the test can tell the two apart.
  EXPECT_NE(got, std::set<int>(sampler_index.begin(), sampler_index.begin() + 3));
}

// --export_scenes: each refinement's glTF scene beside its grasps, with the object's mesh.
TEST(RunEvaluate, ExportsEveryRefinementAsAGltfScene) {
  EvaluateOptions options = SmallEvaluation("report_scenes");
  options.object_ids = {"box_000"};
  options.protocols = {"robot"};
  options.robot_methods = {"S"};
  options.render_grasps = 0;
  options.export_scenes = true;
  const EvaluateSummary summary = RunEvaluate(options);
  ASSERT_TRUE(summary.objects.failed.empty()) << summary.objects.failed[0].second;
  for (const char* method : {"Base", "S"}) {
    const std::string path =
        options.output_dir + "/refined/robot/gpd_uniform/p0/" + method + "/box_000.glb";
    Assimp::Importer importer;
    const aiScene* read = importer.ReadFile(path, 0);
    ASSERT_NE(read, nullptr) << path << ": " << importer.GetErrorString();
    const aiNode* root = read->mRootNode->FindNode("graspflow_scene");
    ASSERT_NE(root, nullptr) << path;
    for (const char* node : {"cloud", "mesh", "table", "base", "refined"}) {
      EXPECT_NE(root->FindNode(node), nullptr) << path << " " << node;
    }
    EXPECT_EQ(root->FindNode("refined")->mNumChildren, 3u) << path;  // robot_top
  }
}

TEST(RunEvaluate, ReportsAnObjectWithoutObservations) {
  EvaluateOptions options = SmallEvaluation("missing");
  options.observations_dir = Fixture() + "/no_such_folder";
  options.object_ids = {"box_000"};
  options.methods = {"S"};
  options.protocols = {"sim"};
  const EvaluateSummary summary = RunEvaluate(options);
  ASSERT_EQ(summary.objects.failed.size(), 1u);
  EXPECT_NE(summary.objects.failed[0].second.find("box_000.h5"), std::string::npos);
}

// The gripper comes from the model; asking for another one is refused before any object runs.
TEST(RunEvaluate, RefusesAGripperTheModelWasNotTrainedFor) {
  EvaluateOptions options = SmallEvaluation("report_other_gripper");
  options.gripper = "robotiq_2f85";  // shipped, but not what the model was trained for
  try {
    RunEvaluate(options);
    FAIL() << "a gripper the model was not trained for was accepted";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(options.model), std::string::npos) << message;
    EXPECT_NE(message.find("'franka_panda'"), std::string::npos) << message;
    EXPECT_NE(message.find("robotiq_2f85"), std::string::npos) << message;
  }
  EXPECT_FALSE(fs::exists(options.output_dir + "/outcomes.csv"));
}

TEST(EvaluateOptions, RejectsUnknownMethods) {
  EvaluateOptions options;
  options.methods = {"S", "Magic"};
  EXPECT_THROW(options.Check(), OptionError);
  EXPECT_THROW(MethodRefineOptions("Magic", options), OptionError);
  options.methods = {"S"};
  options.protocols = {"sim", "lab"};
  EXPECT_THROW(options.Check(), OptionError);
  options.protocols = {"robot"};
  options.robot_top = options.robot_samples + 1;
  EXPECT_THROW(options.Check(), OptionError);
  // Equal compute: 13 forward passes per smoothed-gradient flow step, 2.7 with autograd (the
  // paper's 135 MH iterations against 50 flow steps).
  // MH spends it on the point score (one pass), whatever S's score for the other methods.
  EXPECT_EQ(MethodRefineOptions("MH", options).flow.mh_steps, 650);
  EXPECT_EQ(MethodRefineOptions("MH", options).stability.score, "point");
  EXPECT_EQ(MethodRefineOptions("S", options).stability.score, "box");
  options.stability.gradient = "autograd";
  options.stability.score = "point";
  EXPECT_EQ(MethodRefineOptions("MH", options).flow.mh_steps, 135);
  EXPECT_EQ(MethodRefineOptions("Base", options).flow.steps, 0);
}

}  // namespace
}  // namespace gf
