// RunImportAcronym on files in ACRONYM's layout written here (only ACRONYM's own datasets), one
// mesh at two scales, a file whose mesh is missing and one whose mesh is broken.
#include "datasets/import_acronym.h"

#include "core/errors.h"
#include "core/grasp_file.h"
#include "core/hdf5_utils.h"
#include "core/json_utils.h"
#include "core/manifest.h"
#include "core/mesh_io.h"
#include "core/options.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

namespace gf {
namespace {
namespace fs = std::filesystem;

std::string FreshDir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/import_acronym_test_" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// A 10 × 6 × 4 box in file units, not centred (ACRONYM's grasps are in the file's frame).
void WriteBoxObj(const std::string& path) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream out(path);
  for (int i = 0; i < 8; ++i) {
    out << "v " << 2 + 10 * (i & 1) << " " << 6 * ((i >> 1) & 1) << " " << 4 * ((i >> 2) & 1)
        << "\n";
  }
  // Outward triangles of the box whose corner k has bits (x, y, z) = (k&1, k>>1&1, k>>2&1).
  const int faces[12][3] = {{1, 3, 4},
                            {1, 4, 2},
                            {5, 6, 8},
                            {5, 8, 7},
                            {1, 2, 6},
                            {1, 6, 5},
                            {3, 7, 8},
                            {3, 8, 4},
                            {1, 5, 7},
                            {1, 7, 3},
                            {2, 4, 8},
                            {2, 8, 6}};
  for (const auto& f : faces) out << "f " << f[0] << " " << f[1] << " " << f[2] << "\n";
}

// What ACRONYM's files hold, and nothing of this project's.
void WriteAcronymFile(const std::string& path,
                      const std::string& object_file,
                      double scale,
                      const std::vector<Eigen::Matrix4d>& T_obj_grasp,
                      const std::vector<int64_t>& labels) {
  H5Writer w(path, path);
  w.Group("object");
  w.String("object/file", object_file);
  w.Scalar("object/scale", scale);
  w.Scalar("object/density", 150.0);
  w.Scalar("object/mass", 0.3);
  w.Scalar("object/friction", 0.8);
  w.Scalar("object/volume", 0.002);
  const double inertia[9] = {1e-3, 0, 0, 0, 1e-3, 0, 0, 0, 1e-3};
  w.SmallDoubles("object/inertia", inertia, {3, 3});
  const double com[3] = {0.07, 0.03, 0.02};
  w.SmallDoubles("object/com", com, {3});
  w.Group("gripper");
  w.String("gripper/type", "panda");
  const double opening = 0.08;
  w.SmallDoubles("gripper/configuration", &opening, {});
  w.Group("grasps");
  w.Matrices("grasps/transforms", T_obj_grasp, H5Chunking{});
  w.Group("grasps/qualities");
  w.Group("grasps/qualities/flex");
  w.Array("grasps/qualities/flex/object_in_gripper", labels, H5T_STD_I64LE, H5Chunking{});
  w.Close();
}

std::vector<Eigen::Matrix4d> SomeGrasps(int n) {
  std::vector<Eigen::Matrix4d> grasps(n, Eigen::Matrix4d::Identity());
  for (int i = 0; i < n; ++i) grasps[i].topRightCorner<3, 1>() << 0.01 * i, 0.02, -0.1;
  return grasps;
}

TEST(RunImportAcronym, ImportsEachFileAtItsScaleAndSkipsMissingOrBrokenMeshes) {
  const std::string root = FreshDir("data");
  WriteBoxObj(root + "/models/meshes/Box/abc123.obj");
  fs::create_directories(root + "/models/meshes/Mug");
  std::ofstream(root + "/models/meshes/Mug/broken.obj") << "v 0 0 0\nf 1 2 3\n";
  const std::string grasps = root + "/grasps";
  fs::create_directories(grasps);
  WriteAcronymFile(grasps + "/Box_abc123_0.01.h5",
                   "meshes/Box/abc123.obj",
                   0.01,
                   SomeGrasps(5),
                   {1, 0, 1, 1, 0});
  WriteAcronymFile(
      grasps + "/Box_abc123_0.02.h5", "meshes/Box/abc123.obj", 0.02, SomeGrasps(3), {0, 0, 1});
  WriteAcronymFile(
      grasps + "/Mug_gone_0.01.h5", "meshes/Mug/gone.obj", 0.01, SomeGrasps(2), {1, 1});
  WriteAcronymFile(
      grasps + "/Mug_broken_0.01.h5", "meshes/Mug/broken.obj", 0.01, SomeGrasps(2), {1, 0});

  ImportAcronymOptions options;
  options.grasps_dir = grasps;
  options.meshes_dir = root + "/models";
  options.output_dir = FreshDir("out");
  options.threads = 2;
  const AcronymImportSummary summary = RunImportAcronym(options);

  EXPECT_EQ(summary.objects.written,
            (std::vector<std::string>{"box_abc123_0_01", "box_abc123_0_02"}));
  EXPECT_EQ(summary.grasps, 8);
  EXPECT_EQ(summary.positives, 4);
  ASSERT_EQ(summary.objects.failed.size(), 2u);
  std::map<std::string, std::string> failed(summary.objects.failed.begin(),
                                            summary.objects.failed.end());
  // The missing mesh names the grasp file, its object/file and where it was looked for.
  const std::string& gone = failed.at("Mug_gone_0.01.h5");
  EXPECT_NE(gone.find("Mug_gone_0.01.h5"), std::string::npos) << gone;
  EXPECT_NE(gone.find("meshes/Mug/gone.obj"), std::string::npos) << gone;
  EXPECT_NE(gone.find(options.meshes_dir + "/Mug/gone.obj"), std::string::npos) << gone;
  const std::string& broken = failed.at("Mug_broken_0.01.h5");
  EXPECT_NE(broken.find("Mug_broken_0.01.h5"), std::string::npos) << broken;
  EXPECT_NE(broken.find("Mug/broken.obj"), std::string::npos) << broken;

  const ObjectManifest manifest = ReadManifest(options.output_dir + "/objects/manifest.json");
  ASSERT_EQ(manifest.objects.size(), 2u);
  for (const auto& [id, scale] : {std::pair<std::string, double>{"box_abc123_0_01", 0.01},
                                  std::pair<std::string, double>{"box_abc123_0_02", 0.02}}) {
    const ObjectRecord* record = manifest.Find(id);
    ASSERT_NE(record, nullptr) << id;
    EXPECT_EQ(record->category, "box");
    EXPECT_DOUBLE_EQ(record->scale, scale);
    EXPECT_DOUBLE_EQ(record->mass, 0.3);
    EXPECT_DOUBLE_EQ(record->friction, 0.8);
    // Each file's own scale, and the mesh not moved: the box spans x ∈ [2, 12] file units.
    EXPECT_NEAR(record->extent.x(), 10 * scale, 1e-9) << id;
    EXPECT_NEAR(record->extent.y(), 6 * scale, 1e-9) << id;
    const TriangleMesh mesh = ReadObjectPly(options.output_dir + "/objects/" + record->mesh);
    EXPECT_NEAR(ComputeMassProperties(mesh).bbox_min.x(), 2 * scale, 1e-9) << id;

    const GraspSet set = ReadGraspFile(summary.grasps_dir + "/" + id + ".h5");
    const int n = scale == 0.01 ? 5 : 3;
    ASSERT_EQ(set.size(), static_cast<size_t>(n));
    EXPECT_EQ(set.T_obj_grasp, SomeGrasps(n));
    const std::vector<int> labels =
        scale == 0.01 ? std::vector<int>{1, 0, 1, 1, 0} : std::vector<int>{0, 0, 1};
    EXPECT_EQ(set.object_in_gripper, labels);
    EXPECT_EQ(set.source, std::vector<uint8_t>(n, static_cast<uint8_t>(GraspSource::kImported)));
    EXPECT_EQ(set.candidate_index.back(), n - 1);
    EXPECT_EQ(set.object.file, record->mesh);
    EXPECT_DOUBLE_EQ(set.object.scale, 1.0);  // the stored mesh is in metres
    EXPECT_EQ(set.gripper_type, "panda");
    const nlohmann::json provenance = nlohmann::json::parse(set.options_json);
    EXPECT_EQ(provenance.at("object_file"), "meshes/Box/abc123.obj");
    EXPECT_DOUBLE_EQ(provenance.at("object_scale").get<double>(), scale);
  }
  EXPECT_FALSE(fs::exists(summary.grasps_dir + "/mug_gone_0_01.h5"));
  const nlohmann::json report =
      ReadJsonFile(options.output_dir + "/objects/import_acronym_report.json");
  EXPECT_EQ(report.at("failed").size(), 2u);
}

TEST(RunImportAcronym, FindsMeshesInAFlatFolderAndRefusesBadOptions) {
  const std::string root = FreshDir("flat");
  WriteBoxObj(root + "/meshes/abc123.obj");  // the user's flat copy of the meshes
  fs::create_directories(root + "/grasps");
  WriteAcronymFile(
      root + "/grasps/Box_abc123_0.01.h5", "meshes/Box/abc123.obj", 0.01, SomeGrasps(2), {1, 0});
  ImportAcronymOptions options;
  options.grasps_dir = root + "/grasps";
  options.meshes_dir = root + "/meshes";
  options.output_dir = root + "/out";
  EXPECT_EQ(RunImportAcronym(options).objects.written.size(), 1u);

  options.meshes_dir = root + "/no_such_folder";
  try {
    options.Check();
    FAIL() << "a missing --meshes folder was accepted";
  } catch (const OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("meshes"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace gf
