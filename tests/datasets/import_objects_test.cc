#include "core/json_utils.h"
#include "core/manifest.h"
#include "core/mesh_io.h"
#include "datasets/object_set.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace gf {
namespace {
namespace fs = std::filesystem;

const std::string kModels = "/usr/share/assimp/models";

std::string FreshDir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/import_test_" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// A folder with good meshes in several formats, broken ones, and a companion file that is no mesh.
std::string MakeMixedFolder() {
  const std::string dir = FreshDir("input");
  fs::create_directories(dir + "/boxes");
  fs::create_directories(dir + "/broken");
  fs::copy_file(kModels + "/OBJ/box.obj", dir + "/boxes/box.obj");
  fs::copy_file(kModels + "/PLY/cube_binary.ply", dir + "/boxes/cube.ply");
  fs::copy_file(kModels + "/OFF/Cube.off", dir + "/boxes/cube.off");
  fs::copy_file(kModels + "/invalid/empty.obj", dir + "/broken/empty.obj");
  fs::copy_file(kModels + "/invalid/malformed.obj", dir + "/broken/malformed.obj");
  fs::copy_file(kModels + "/invalid/OutOfMemory.off", dir + "/broken/huge_header.off");
  fs::copy_file(kModels + "/STL/sphereWithHole.stl", dir + "/broken/open_sphere.stl");
  std::ofstream(dir + "/boxes/notes.txt") << "not a mesh";
  return dir;
}

TEST(RunImportObjects, ImportsTheGoodNamesTheBroken) {
  ImportObjectsOptions options;
  options.input_dir = MakeMixedFolder();
  options.output_dir = FreshDir("output");
  options.units = "cm";  // the sample cubes are 1-2 units wide: centimetres make them hand-sized
  options.threads = 2;
  options.repair_mode = "basic";           // no wrap and
  options.repair.max_hole_fraction = 0.0;  // no hole filling: the open sphere must be refused
  const ObjectSetSummary summary = RunImportObjects(options);
  // The two cube files share an id stem, so both get their extension appended.
  EXPECT_EQ(summary.written,
            (std::vector<std::string>{"boxes_box", "boxes_cube_off", "boxes_cube_ply"}));
  ASSERT_EQ(summary.failed.size(), 4u);
  for (const auto& [source, reason] : summary.failed) {
    EXPECT_NE(reason.find(fs::path(source).filename().string()), std::string::npos) << reason;
  }
  EXPECT_NE(summary.failed[3].second.find("not watertight"), std::string::npos)
      << summary.failed[3].second;  // broken/open_sphere.stl (sorted last)

  const ObjectManifest manifest = ReadManifest(summary.manifest_path);
  ASSERT_EQ(manifest.objects.size(), 3u);
  for (const ObjectRecord& r : manifest.objects) {
    EXPECT_EQ(r.category, "boxes");
    EXPECT_TRUE(r.watertight);
    EXPECT_GT(r.volume, 0.0);
    EXPECT_NEAR(r.scale, 0.01, 1e-12);
    EXPECT_LT(r.extent.maxCoeff(), 0.05);
    const TriangleMesh mesh = ReadObjectPly(options.output_dir + "/" + r.mesh);
    EXPECT_TRUE(ComputeTopology(mesh).IsWatertight());
  }
  // The report names every failure; nothing half-written is left.
  const nlohmann::json report = ReadJsonFile(options.output_dir + "/import_report.json");
  EXPECT_EQ(report["failed"].size(), 4u);
  for (const auto& entry : fs::recursive_directory_iterator(options.output_dir)) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp."), std::string::npos) << entry.path();
  }
  EXPECT_TRUE(fs::exists(options.output_dir + "/import_options.json"));
}

TEST(RunImportObjects, TargetSizeRecenterAndOpenMeshesWhenAllowed) {
  ImportObjectsOptions options;
  options.input_dir = FreshDir("input2");
  fs::copy_file(kModels + "/OBJ/box.obj", options.input_dir + "/box.obj");
  fs::copy_file(kModels + "/STL/sphereWithHole.stl", options.input_dir + "/open.stl");
  options.output_dir = FreshDir("output2");
  options.target_size = 0.06;
  options.recenter = true;
  options.require_watertight = false;
  options.repair_mode = "basic";
  options.repair.max_hole_fraction = 0.0;  // the sphere stays open, and is kept
  options.category = "test_shapes";
  const ObjectSetSummary summary = RunImportObjects(options);
  EXPECT_TRUE(summary.failed.empty());
  const ObjectManifest manifest = ReadManifest(summary.manifest_path);
  ASSERT_EQ(manifest.objects.size(), 2u);
  const ObjectRecord& box = *manifest.Find("box");
  EXPECT_NEAR(box.extent.maxCoeff(), 0.06, 1e-9);
  const MassProperties props =
      ComputeMassProperties(ReadObjectPly(options.output_dir + "/" + box.mesh));
  EXPECT_NEAR(props.bbox_min.z(), 0.0, 1e-12);
  EXPECT_NEAR(props.bbox_min.x() + props.bbox_max.x(), 0.0, 1e-12);
  EXPECT_FALSE(manifest.Find("open")->watertight);
  EXPECT_EQ(manifest.Find("open")->category, "test_shapes");
}

// assimp's sphere with a hole (9 border edges) imports watertight once its hole is filled, with a
// positive volume, and the repair says so.
TEST(RunImportObjects, FillsTheHoleOfAnOpenSphere) {
  ImportObjectsOptions options;
  options.input_dir = FreshDir("input3");
  fs::copy_file(kModels + "/STL/sphereWithHole.stl", options.input_dir + "/open.stl");
  options.output_dir = FreshDir("output3");
  options.target_size = 0.06;
  options.category = "test_shapes";
  const ObjectSetSummary summary = RunImportObjects(options);
  ASSERT_TRUE(summary.failed.empty()) << summary.failed[0].second;
  const ObjectManifest manifest = ReadManifest(summary.manifest_path);
  ASSERT_EQ(manifest.objects.size(), 1u);
  EXPECT_TRUE(manifest.objects[0].watertight);
  EXPECT_GT(manifest.objects[0].volume, 0.0);
  const TriangleMesh mesh = ReadObjectPly(options.output_dir + "/" + manifest.objects[0].mesh);
  EXPECT_TRUE(ComputeTopology(mesh).IsWatertight());
}

// A box without a side, with hole filling off: --repair basic refuses it as open, auto wraps
// it (and says so) into a watertight object of about the box's size.
TEST(RunImportObjects, AutoRepairWrapsWhatBasicCannotClose) {
  ImportObjectsOptions options;
  options.input_dir = FreshDir("input4");
  {
    std::ofstream obj(options.input_dir + "/open_box.obj");
    obj << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
           "f 1 3 2\nf 1 4 3\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\n"
           "f 4 1 5\nf 4 5 8\n";  // the top (z = 1) is missing
  }
  options.units = "cm";
  options.scale = 5.0;  // a 5 cm box
  options.repair.max_hole_fraction = 0.0;
  options.repair_mode = "basic";
  options.output_dir = FreshDir("output4");
  const ObjectSetSummary refused = RunImportObjects(options);
  ASSERT_EQ(refused.failed.size(), 1u);
  EXPECT_NE(refused.failed[0].second.find("not watertight"), std::string::npos);
  options.repair_mode = "auto";
  options.output_dir = FreshDir("output5");
  const ObjectSetSummary wrapped = RunImportObjects(options);
  ASSERT_TRUE(wrapped.failed.empty()) << wrapped.failed[0].second;
  const ObjectManifest manifest = ReadManifest(wrapped.manifest_path);
  ASSERT_EQ(manifest.objects.size(), 1u);
  EXPECT_TRUE(manifest.objects[0].watertight);
  EXPECT_NEAR(manifest.objects[0].extent.maxCoeff(), 0.05, 0.002);  // the offset adds < 1 mm
  // import_report.json names the step that closed it.
  const nlohmann::json report = ReadJsonFile(options.output_dir + "/import_report.json");
  ASSERT_EQ(report["repaired"].size(), 1u);
  EXPECT_EQ(report["repaired"][0]["id"], manifest.objects[0].id);
  EXPECT_EQ(report["repaired"][0]["repair"].get<std::string>().rfind("alpha wrap: ", 0), 0u);
  options.repair_mode = "glue";
  EXPECT_THROW(RunImportObjects(options), std::invalid_argument);
}

// One file through ImportMesh, the importer's own path: a closed cube whose corner is pushed
// through its bottom crosses itself; basic repair keeps it closed and flags it, auto wraps it and
// reports the Hausdorff distance, within the limit; the Wuson scan (408 border edges) is closed by
// the hole filling under basic.
TEST(ImportMesh, SaysWhichStepClosedTheMesh) {
  const std::string dir = FreshDir("import_mesh");
  {
    std::ofstream obj(dir + "/folded.obj");
    obj << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 -0.5\n"
           "f 1 3 4\nf 1 4 2\nf 5 6 8\nf 5 8 7\nf 1 2 6\nf 1 6 5\nf 3 7 8\nf 3 8 4\n"
           "f 1 5 7\nf 1 7 3\nf 2 4 8\nf 2 8 6\n";
  }
  ImportObjectsOptions options;
  options.target_size = 0.04;
  options.repair_mode = "basic";
  MeshImportReport report;
  ImportMesh(dir + "/folded.obj", options, &report);
  EXPECT_TRUE(report.repair.self_intersecting);
  EXPECT_FALSE(report.wrapped);
  options.repair_mode = "auto";
  const TriangleMesh wrapped = ImportMesh(dir + "/folded.obj", options, &report);
  EXPECT_EQ(report.watertight_by, "alpha wrap");
  EXPECT_TRUE(ComputeTopology(wrapped).IsWatertight());
  EXPECT_GT(report.wrap.deviation, 0.0);
  EXPECT_LE(report.wrap.deviation, options.wrap.max_deviation_fraction * 0.04);
  EXPECT_NE(report.summary.find("alpha-wrapped"), std::string::npos);

  options.repair_mode = "basic";
  options.target_size = 0.12;
  const TriangleMesh wuson = ImportMesh(kModels + "/STL/Wuson.stl", options, &report);
  EXPECT_EQ(report.watertight_by, "hole filling");
  EXPECT_GT(report.repair.holes_filled, 10);
  EXPECT_TRUE(ComputeTopology(wuson).IsWatertight());
  EXPECT_THROW(ImportMesh(kModels + "/invalid/empty.obj", options, &report), std::runtime_error);
}

TEST(RunImportObjects, BadOptionsNameTheField) {
  ImportObjectsOptions options;
  options.input_dir = "/nonexistent/folder";
  try {
    RunImportObjects(options);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("input"), std::string::npos);
  }
  options.input_dir = ::testing::TempDir();
  options.units = "furlong";
  EXPECT_THROW(RunImportObjects(options), std::invalid_argument);
}

}  // namespace
}  // namespace gf
