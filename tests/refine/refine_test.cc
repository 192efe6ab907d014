#include "refine/refine.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/gltf_scene.h"
#include "core/grasp_file.h"
#include "core/manifest.h"
#include "core/mesh_io.h"
#include "core/observation_file.h"
#include "core/options.h"
#include "datasets/procedural.h"
#include "refine/cloud_input.h"
#include "refine/refine_output.h"

#include <assimp/Importer.hpp>
#include <assimp/scene.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <tuple>

namespace gf {
namespace {

namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("gf_refine_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

// A hammer-like labelled cloud: a 20 × 2.5 × 2.5 cm handle box along −x (label 1) and a
// 3 × 10 × 2.5 cm head at +x (label 0), points on the surfaces ~5 mm apart.
ObservationSet HammerObservation() {
  ObservationSet set;
  set.object_id = "hammer_007";
  set.part_names = {"head", "handle"};
  ObservedCloud cloud;
  const auto box = [&](Eigen::Vector3f lo, Eigen::Vector3f hi, int label) {
    const float step = 0.005f;
    for (float x = lo.x(); x <= hi.x() + 1e-6f; x += step)
      for (float y = lo.y(); y <= hi.y() + 1e-6f; y += step)
        for (float z = lo.z(); z <= hi.z() + 1e-6f; z += step) {
          const bool surface = x - lo.x() < step || hi.x() - x < step || y - lo.y() < step ||
                               hi.y() - y < step || z - lo.z() < step || hi.z() - z < step;
          if (!surface) continue;
          cloud.points_obj.emplace_back(x, y, z);
          cloud.part_labels.push_back(label);
        }
  };
  box({-0.20f, -0.0125f, 0.0f}, {0.0f, 0.0125f, 0.025f}, 1);
  box({0.0f, -0.05f, 0.0f}, {0.03f, 0.05f, 0.025f}, 0);
  // Four cameras 0.5 m away, 45° above the table (their positions orient the normals).
  for (int k = 0; k < 4; ++k) {
    Eigen::Matrix4d T_obj_camera = Eigen::Matrix4d::Identity();
    T_obj_camera.topRightCorner<3, 1>() =
        Eigen::Vector3d(0.35 * std::cos(k * 1.5708), 0.35 * std::sin(k * 1.5708), 0.35);
    cloud.T_obj_camera.push_back(T_obj_camera);
  }
  set.clouds.push_back(cloud);
  return set;
}

RefineOptions BaseOptions(const std::string& dir) {
  const std::string cloud = dir + "/hammer_007.h5";
  WriteObservationFile(cloud, HammerObservation());
  RefineOptions options;
  options.cloud = cloud;
  options.classifiers = {"E", "H"};
  options.sampler.sampler = "antipodal";
  options.sampler.count = 40;
  options.top = 8;
  options.out = dir + "/out/refined.h5";
  options.threads = 2;
  options.quiet = true;
  return options;
}

TEST(RunRefine, RefinesRanksAndWritesReadableFiles) {
  const std::string dir = TempDir("run");
  RefineOptions options = BaseOptions(dir);
  options.flow.trajectories = true;
  const RefineSummary summary = RunRefine(options);
  ASSERT_EQ(summary.ranked.size(), 8u);
  EXPECT_EQ(summary.initial, 40);
  EXPECT_GE(summary.mean_p_after, summary.mean_p_before);
  for (size_t i = 1; i < summary.ranked.size(); ++i) {
    EXPECT_GE(summary.ranked[i - 1].p, summary.ranked[i].p);  // ranked
  }
  for (const RefinedGrasp& g : summary.ranked) {
    ASSERT_EQ(g.scores.size(), 2u);
    EXPECT_NEAR(g.p, g.scores[0] * g.scores[1], 1e-9);
  }
  // The handover classifier pushes grasps off the handle: the best grasp is > 4 cm from its
  // centroid (−0.1, 0, 0.0125).
  const Eigen::Vector3d centre = summary.ranked[0].T_obj_grasp.topRightCorner<3, 1>() +
                                 0.1034 * summary.ranked[0].T_obj_grasp.block<3, 1>(0, 2);
  EXPECT_GT((centre - Eigen::Vector3d(-0.1, 0.0, 0.0125)).norm(), 0.04);
  const GraspSet set = ReadGraspFile(options.out);
  ASSERT_EQ(set.size(), 8u);
  EXPECT_LT((set.T_obj_grasp[0] - summary.ranked[0].T_obj_grasp).norm(), 1e-12);
  EXPECT_EQ(set.producer, "gf-refine 0.1.0");
  std::ifstream csv(CsvPath(options.out));
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("rank,initial_index,p,p_E,p_H,initial_p,initial_p_E,initial_p_H,tx", 0),
            0u);
  int lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, 8);
  EXPECT_TRUE(FileExists(OptionsPath(options.out)));
  EXPECT_TRUE(FileExists(TrajectoryPath(options.out)));
  // The refined grasps read back as initial grasps (h5 and CSV) for another run.
  EXPECT_EQ(ReadInitialGrasps(options.out).size(), 8u);
  fs::remove_all(dir);
}

// --export_scene: the cloud, the table and the top grasps before and after, named by rank and
// score, in the object's or the robot's frame (the same scene, moved as a whole).
TEST(RunRefine, ExportsTheResultAsAGltfScene) {
  const std::string dir = TempDir("export");
  RefineOptions options = BaseOptions(dir);
  options.export_scene.path = dir + "/out/scene_obj.glb";
  options.export_scene.top = 5;
  const RefineSummary summary = RunRefine(options);
  options.export_scene.path = dir + "/out/scene_robot.glb";
  options.export_scene.frame = "robot";
  RunRefine(options);
  double max_initial_p = 0.0;
  for (int k = 0; k < 5; ++k) max_initial_p = std::max(max_initial_p, summary.ranked[k].initial_p);
  std::vector<double> distances;  // best refined grasp to the cloud's first point, per frame
  for (const char* name : {"scene_obj.glb", "scene_robot.glb"}) {
    Assimp::Importer importer;
    const aiScene* read = importer.ReadFile(dir + "/out/" + name, 0);
    ASSERT_NE(read, nullptr) << importer.GetErrorString();
    EXPECT_EQ(read->mNumMeshes, 12u) << name;  // cloud, table, 5 base and 5 refined grippers
    const aiNode* root = read->mRootNode->FindNode("graspflow_scene");
    ASSERT_NE(root, nullptr);
    const aiNode* best = root->FindNode(GripperNodeName("refined", 1, summary.ranked[0].p).c_str());
    ASSERT_NE(best, nullptr) << name;
    EXPECT_EQ(best->mParent->mName, aiString("refined"));
    ASSERT_NE(root->FindNode(GripperNodeName("base", 1, max_initial_p).c_str()), nullptr);
    EXPECT_EQ(root->FindNode("base")->mNumChildren, 5u);
    const aiMesh* cloud = read->mMeshes[root->FindNode("cloud")->mMeshes[0]];
    EXPECT_EQ(cloud->mNumVertices, HammerObservation().clouds[0].points_obj.size());
    const aiVector3D p = cloud->mVertices[0];
    const Eigen::Vector3d t(
        best->mTransformation.a4, best->mTransformation.b4, best->mTransformation.c4);
    distances.push_back((t - Eigen::Vector3d(p.x, p.y, p.z)).norm());
    if (std::string(name) == "scene_obj.glb") {
      EXPECT_LT((t - summary.ranked[0].T_obj_grasp.topRightCorner<3, 1>()).norm(), 1e-6);
    }
  }
  EXPECT_NEAR(distances[0], distances[1], 1e-5);
  options.export_scene.path = dir + "/out/scene.png";
  EXPECT_THROW(options.Check(), OptionError);
  fs::remove_all(dir);
}

// Grasps E could reach at the flow's start (logit >= -4: an unreachable grasp scores <= -5) that
// it could not reach at some later step.
int LeftEsReachableSet(const RefineTrace& trace, int* reachable_at_start) {
  int left = 0;
  *reachable_at_start = 0;
  for (size_t k = 0; k < trace.initial_index.size(); ++k) {
    if (trace.steps[0].logits[0][k] < -4.0) continue;  // E is the first classifier
    ++*reachable_at_start;
    bool out = false;
    for (const ScoreBatch& step : trace.steps) out = out || step.logits[0][k] < -4.0;
    left += out;
  }
  return left;
}

// --trace: every step's scores, weights and gradients per classifier, in the summary and in
// <out>_trace.csv. With E's constraint (the default) a grasp E can reach at the flow's start stays
// reachable at every step, even with steps 100 times the default that take grasps out without it.
TEST(RunRefine, TraceRecordsEveryStepAndEStaysReachable) {
  const std::string dir = TempDir("trace");
  RefineOptions options = BaseOptions(dir);
  options.flow.steps = 6;
  options.flow.trace = true;
  options.flow.eta_translation = 1e-3;
  options.flow.eta_rotation = 1e-2;
  options.flow.inside_gradient_scale = 1.0;
  const RefineSummary summary = RunRefine(options);
  const RefineTrace& trace = summary.trace;
  ASSERT_EQ(trace.initial_index.size(), 8u);
  ASSERT_EQ(trace.before_projection.size(), 8u);
  ASSERT_EQ(trace.steps.size(), 7u);  // steps 0..5 with gradients, then the final scores
  ASSERT_EQ(trace.grasps.size(), 7u);
  EXPECT_EQ(trace.steps.front().gradients.size(), 2u);
  EXPECT_TRUE(trace.steps.back().gradients.empty());
  int reachable = 0;
  EXPECT_EQ(LeftEsReachableSet(trace, &reachable), 0);
  EXPECT_GT(reachable, 0);
  EXPECT_GT(summary.halved_steps + summary.dropped_steps, 0);
  std::ifstream csv(TracePath(options.out));
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "step,grasp,tx,ty,tz,roll,pitch,yaw,d,l_E,w_E,gt_E,gr_E,l_H,w_H,gt_H,gr_H");
  int lines = 0, before_projection = 0;
  for (std::string line; std::getline(csv, line);) {
    ++lines;
    before_projection += line.rfind("-1,", 0) == 0;
  }
  EXPECT_EQ(lines, 8 * (1 + 7));
  EXPECT_EQ(before_projection, 8);

  options.flow.constrain = false;
  const RefineSummary free = RunRefine(options);
  EXPECT_GT(LeftEsReachableSet(free.trace, &reachable), 0);
  fs::remove_all(dir);
}

// With E, RunRefine starts the flow from the closest executable turn of each rejected grasp: with
// no flow steps, every grasp it counts as turned or executable comes out executable.
TEST(RunRefine, UnexecutableGraspsStartFromTheClosestExecutableTurn) {
  const std::string dir = TempDir("project");
  RefineOptions options = BaseOptions(dir);
  options.classifiers = {"E"};
  options.sampler.sampler = "uniform";
  options.top = 0;
  options.flow.steps = 0;
  const RefineSummary turned = RunRefine(options);
  options.execution.project = false;
  const RefineSummary plain = RunRefine(options);
  ASSERT_EQ(turned.ranked.size(), plain.ranked.size());
  EXPECT_EQ(plain.projected, 0);
  EXPECT_GT(turned.projected, 0);
  const auto executable = [](const RefineSummary& s) {
    int n = 0;
    for (const RefinedGrasp& g : s.ranked) n += g.scores[0] >= 0.5;
    return n;
  };
  // p_E ≥ 0.5 exactly for executable grasps (reachable with ω ≥ ω_th).
  EXPECT_EQ(executable(turned), executable(plain) + turned.projected);
  EXPECT_EQ(executable(turned) + turned.unexecutable, static_cast<int>(turned.ranked.size()));
  fs::remove_all(dir);
}

TEST(RunRefine, SameSeedSameOutputForAnyThreadCount) {
  const std::string dir = TempDir("determinism");
  RefineOptions options = BaseOptions(dir);
  options.threads = 1;
  const RefineSummary a = RunRefine(options);
  options.threads = 2;
  const RefineSummary b = RunRefine(options);
  ASSERT_EQ(a.ranked.size(), b.ranked.size());
  for (size_t i = 0; i < a.ranked.size(); ++i)
    EXPECT_EQ(a.ranked[i].T_obj_grasp, b.ranked[i].T_obj_grasp);
  fs::remove_all(dir);
}

TEST(RunRefine, BaselinesRunFromAGraspFile) {
  const std::string dir = TempDir("baselines");
  RefineOptions options = BaseOptions(dir);
  RunRefine(options);
  options.grasps = CsvPath(options.out);  // refine the CSV of the first run again
  options.out = dir + "/mh.h5";
  options.flow.method = "mh";
  options.flow.mh_steps = 0;  // equal compute
  const RefineSummary mh = RunRefine(options);
  EXPECT_GE(mh.mh_steps, 1);
  EXPECT_EQ(mh.initial, 8);
  options.flow.method = "graspnet";
  options.out = dir + "/graspnet.h5";
  EXPECT_EQ(RunRefine(options).ranked.size(), 8u);
  fs::remove_all(dir);
}

TEST(RunRefine, BadInputsGetClearErrors) {
  const std::string dir = TempDir("errors");
  RefineOptions options = BaseOptions(dir);
  // Unknown classifier, S without a model, bad output name.
  options.classifiers = {"S", "X"};
  EXPECT_THROW(options.Check(), OptionError);
  options.classifiers = {"S"};
  EXPECT_THROW(options.Check(), OptionError);
  options = BaseOptions(dir);
  // A cloud with a NaN point, as a depth camera gives: the point is removed, the rest refined.
  ObservationSet set = HammerObservation();
  std::vector<Eigen::Vector3f> points = set.clouds[0].points_obj;
  points[5].x() = std::numeric_limits<float>::quiet_NaN();
  WritePcdWithLabels(dir + "/hammer_005.pcd", points, set.clouds[0].part_labels);
  options.cloud = dir + "/hammer_005.pcd";
  options.part_names = set.part_names;
  EXPECT_GT(RunRefine(options).initial, 0);
  // An empty cloud.
  WritePcdWithLabels(dir + "/empty.pcd", {}, {});
  options.cloud = dir + "/empty.pcd";
  EXPECT_THROW(RunRefine(options), InputError);
  // NaN grasps in a CSV file.
  options = BaseOptions(dir);
  WriteFileAtomically(dir + "/nan.csv", "1,0,0,0,0,1,0,0,0,0,1,nan,0,0,0,1\n");
  options.grasps = dir + "/nan.csv";
  try {
    RunRefine(options);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line 1"), std::string::npos) << e.what();
  }
  // H on a cloud without labels, and on a category without a handover part.
  std::vector<int32_t> no_labels;
  options = BaseOptions(dir);
  WritePcdWithLabels(dir + "/plain.pcd", set.clouds[0].points_obj, no_labels);
  options.cloud = dir + "/plain.pcd";  // a 'label' field of zeros, but no --part_names
  EXPECT_THROW(RunRefine(options), InputError);
  options = BaseOptions(dir);
  options.category = "mug";
  EXPECT_THROW(RunRefine(options), InputError);
  fs::remove_all(dir);
}

TEST(RunRefine, UnlabelledCloudTakesPartLabelsFromAMesh) {
  const std::string dir = TempDir("mesh");
  ProceduralObjectOptions small;
  small.angular_segments = 24;
  TriangleMesh mesh = GenerateProceduralObject(ParseObjectCategory("hammer"), 2, small).mesh;
  std::vector<Eigen::Vector3f> points;
  for (const Eigen::Vector3d& v : mesh.vertices) points.push_back(v.cast<float>());
  WritePcdWithLabels(dir + "/hammer_002.pcd", points, {});
  RefineOptions options = BaseOptions(dir);
  options.cloud = dir + "/hammer_002.pcd";
  options.sampler.sampler = "uniform";
  // Without labels H is refused; with the labelled mesh its labels are transferred, and with the
  // same mesh unlabelled the SDF segmentation finds a handle.
  EXPECT_THROW(RunRefine(options), InputError);
  WriteObjectPly(dir + "/labelled.ply", mesh);
  options.mesh = dir + "/labelled.ply";
  EXPECT_EQ(RunRefine(options).ranked.size(), 8u);
  mesh.face_parts.clear();
  mesh.part_names.clear();
  WriteObjectPly(dir + "/plain.ply", mesh);
  options.mesh = dir + "/plain.ply";
  EXPECT_EQ(RunRefine(options).ranked.size(), 8u);
  fs::remove_all(dir);
}

TEST(RunRefineObjects, RefinesTheSplitAndSkipsWhatItCannot) {
  const std::string dir = TempDir("batch");
  fs::create_directories(dir + "/observations");
  WriteObservationFile(dir + "/observations/hammer_007.h5", HammerObservation());
  WriteObservationFile(dir + "/observations/mug_001.h5", HammerObservation());
  ObjectManifest manifest;
  for (const auto& [id, category, split] :
       std::vector<std::tuple<std::string, std::string, std::string>>{
           {"hammer_007", "hammer", "test"},      // refined
           {"mug_001", "mug", "test"},            // no handover part for mugs: skipped with H
           {"box_002", "box", "test"},            // no observation: skipped
           {"hammer_008", "hammer", "train"}}) {  // not in the split
    ObjectRecord record;
    record.id = id;
    record.category = category;
    record.split = split;
    record.mesh = "meshes/" + id + ".ply";
    record.parts = {"head", "handle"};
    manifest.Upsert(record);
  }
  WriteManifest(dir + "/manifest.json", manifest);
  RefineOptions options = BaseOptions(dir);
  options.objects = dir;
  options.observations = dir + "/observations";
  options.output_dir = dir + "/refined";
  const RefineSetSummary summary = RunRefineObjects(options);
  ASSERT_EQ(summary.refined.size(), 1u);
  EXPECT_EQ(summary.refined[0].first, "hammer_007");
  EXPECT_EQ(summary.skipped.size(), 2u);
  EXPECT_TRUE(summary.failed.empty());
  EXPECT_EQ(ReadGraspFile(dir + "/refined/hammer_007.h5").size(), 8u);
  fs::remove_all(dir);
}

TEST(CloudInput, PcdLabelsAndGraspFormats) {
  const std::string dir = TempDir("input");
  const ObservationSet set = HammerObservation();
  WritePcdWithLabels(dir + "/c.pcd", set.clouds[0].points_obj, set.clouds[0].part_labels);
  const ObjectCloud cloud = LoadObjectCloud(dir + "/c.pcd", 0, {"head", "handle"});
  ASSERT_EQ(cloud.points.size(), set.clouds[0].points_obj.size());
  EXPECT_EQ(cloud.labels, set.clouds[0].part_labels);
  EXPECT_EQ(cloud.object_id, "c");
  EXPECT_EQ(CategoryFromObjectId("hammer_007"), "hammer");
  EXPECT_EQ(CategoryFromObjectId("my-mug"), "my-mug");
  WriteFileAtomically(dir + "/g.json",
                      "{\"grasps\": [[[1,0,0,0.1],[0,1,0,0],[0,0,1,0],[0,0,0,1]]]}");
  const std::vector<Eigen::Matrix4d> grasps = ReadInitialGrasps(dir + "/g.json");
  ASSERT_EQ(grasps.size(), 1u);
  EXPECT_EQ(grasps[0](0, 3), 0.1);
  WriteFileAtomically(dir + "/bad.json", "[[[1,0,0,null],[0,1,0,0],[0,0,1,0],[0,0,0,1]]]");
  EXPECT_THROW(ReadInitialGrasps(dir + "/bad.json"), InputError);
  WriteFileAtomically(dir + "/skew.csv", "2,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1\n");
  EXPECT_THROW(ReadInitialGrasps(dir + "/skew.csv"), InputError);
  EXPECT_THROW(LoadObjectCloud(dir + "/missing.ply", 0), InputError);
  EXPECT_THROW(LoadObjectCloud(dir + "/g.json", 0), InputError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gf
