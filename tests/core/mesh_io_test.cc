#include "core/mesh_io.h"

#include "core/file_utils.h"
#include "core/json_utils.h"
#include "core/mesh_repair.h"

#include "common/mutations.h"
#include "common/test_meshes.h"
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace gf {
namespace {

const std::string kModels = "/usr/share/assimp/models";

std::string TempDir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/mesh_io_test_" + name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

TEST(LoadMesh, ReadsCubesInSeveralFormats) {
  for (const std::string file :
       {"/OBJ/box.obj", "/PLY/cube.ply", "/PLY/cube_binary.ply", "/OFF/Cube.off"}) {
    SCOPED_TRACE(file);
    const TriangleMesh mesh = LoadMesh(kModels + file);
    EXPECT_EQ(mesh.NumFaces(), 12u);
    MeshRepairReport report;
    const TriangleMesh repaired = RepairMesh(mesh, MeshRepairOptions(), &report);
    EXPECT_TRUE(report.topology.IsWatertight()) << report.Summary();
    EXPECT_GT(ComputeMassProperties(repaired).volume, 0.0);
  }
}

TEST(LoadMesh, ScaleAppliesToEveryVertex) {
  const TriangleMesh unit = LoadMesh(kModels + "/OBJ/box.obj");
  MeshLoadOptions options;
  options.scale = 0.01;
  const TriangleMesh scaled = LoadMesh(kModels + "/OBJ/box.obj", options);
  ASSERT_EQ(unit.NumVertices(), scaled.NumVertices());
  for (size_t i = 0; i < unit.NumVertices(); ++i) {
    EXPECT_LT((scaled.vertices[i] - 0.01 * unit.vertices[i]).norm(), 1e-12);
  }
  options.scale = -1;
  EXPECT_THROW(LoadMesh(kModels + "/OBJ/box.obj", options), std::invalid_argument);
}

TEST(LoadMesh, MultiSolidStlMergesSubmeshes) {
  MeshLoadOptions options;
  options.parts_from_submeshes = true;
  const TriangleMesh mesh = LoadMesh(kModels + "/STL/triangle_with_two_solids.stl", options);
  EXPECT_EQ(mesh.NumFaces(), 2u);
  EXPECT_EQ(mesh.face_parts.size(), 2u);
}

TEST(LoadMesh, BrokenFilesGiveErrorsNamingTheFile) {
  // Every file that assimp-testmodels ships as invalid must fail cleanly, naming itself.
  for (const auto& entry : std::filesystem::directory_iterator(kModels + "/invalid")) {
    const std::string path = entry.path().string();
    if (entry.path().extension() == ".txt") continue;
    SCOPED_TRACE(path);
    try {
      TriangleMesh mesh = LoadMesh(path);
      ValidateMesh(mesh, path);
      // Some "invalid" files still hold usable triangles (malformed2.obj only lacks a material).
      EXPECT_GT(mesh.NumFaces(), 0u);
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(entry.path().filename().string()), std::string::npos)
          << e.what();
    }
  }
  EXPECT_THROW(LoadMesh(kModels + "/invalid/empty.obj"), InputError);
  EXPECT_THROW(LoadMesh(kModels + "/invalid/empty.ply"), InputError);
  EXPECT_THROW(LoadMesh(kModels + "/invalid/OutOfMemory.off"), InputError);
  EXPECT_THROW(LoadMesh("/nonexistent/file.obj"), InputError);
}

TEST(ValidateMesh, RejectsWhatRepairCannotFix) {
  const std::string file = "x.obj";
  TriangleMesh box = testing::MakeBox(Eigen::Vector3d(0.1, 0.1, 0.1));
  EXPECT_NO_THROW(ValidateMesh(box, file));
  TriangleMesh huge = testing::MakeBox(Eigen::Vector3d(100, 100, 100));
  try {
    ValidateMesh(huge, file);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("x.obj: extent"), std::string::npos) << e.what();
  }
  TriangleMesh nan = box;
  nan.vertices[3].x() = std::nan("");
  EXPECT_THROW(ValidateMesh(nan, file), InputError);
  TriangleMesh out_of_range = box;
  out_of_range.faces[0][0] = 99;
  EXPECT_THROW(ValidateMesh(out_of_range, file), InputError);
  TriangleMesh empty;
  EXPECT_THROW(ValidateMesh(empty, file), InputError);
  MeshValidationOptions tight;
  tight.max_faces = 10;
  EXPECT_THROW(ValidateMesh(box, file, tight), InputError);
}

TEST(ObjectPly, RoundTripsExactlyWithLabels) {
  const std::string dir = TempDir("ply");
  TriangleMesh mesh;
  AppendMesh(testing::MakeBox(Eigen::Vector3d(0.1, 0.2, 0.3)), "body", &mesh);
  AppendMesh(testing::MakeBox(Eigen::Vector3d(0.01, 0.02, 0.03), Eigen::Vector3d(0.2, 0, 0)),
             "handle",
             &mesh);
  const std::string path = dir + "/m.ply";
  WriteObjectPly(path, mesh);
  const TriangleMesh back = ReadObjectPly(path);
  EXPECT_EQ(back.vertices, mesh.vertices);
  EXPECT_EQ(back.faces, mesh.faces);
  EXPECT_EQ(back.face_parts, mesh.face_parts);
  EXPECT_EQ(back.part_names, mesh.part_names);
  // assimp reads it as an ordinary PLY.
  EXPECT_EQ(LoadMesh(path).NumFaces(), mesh.NumFaces());
  // Nothing but the final file is left in the folder.
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), {}), 1);
}

TEST(ObjectPly, TruncatedFileIsRejected) {
  const std::string dir = TempDir("truncated");
  const std::string path = dir + "/m.ply";
  WriteObjectPly(path, testing::MakeBox(Eigen::Vector3d(0.1, 0.1, 0.1)));
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 5);
  EXPECT_THROW(ReadObjectPly(path), InputError);
  EXPECT_THROW(ReadObjectPly(kModels + "/PLY/cube.ply"), InputError);
}

// Mutated mesh files (issue 19): truncated, bits flipped, counts made huge, chunks cut or repeated,
// numbers replaced — each ends in a mesh or an error naming the file, never a crash or hang, in
// every format family the importer sees most (OBJ, PLY text and binary, OFF, binary STL, glTF
// binary) and our own object PLY.
TEST(LoadMesh, MutatedFilesEndInAMeshOrAClearError) {
  const std::string dir = TempDir("mutations");
  int accepted = 0, refused = 0;
  for (const std::string& file : {std::string("OBJ/box.obj"),
                                  std::string("PLY/cube.ply"),
                                  std::string("PLY/cube_binary.ply"),
                                  std::string("OFF/Cube.off"),
                                  std::string("STL/Spider_binary.stl"),
                                  std::string("glTF2/BoxTextured-glTF-Binary/BoxTextured.glb")}) {
    const std::string path = dir + "/mutated." + LowerExtension(file);
    const testing::MutationTally tally =
        testing::RunMutations(kModels + "/" + file, path, 150, [](const std::string& p) {
          MeshLoadOptions load;
          load.reader_timeout_seconds = 20.0;  // a hang is stopped, and named
          MeshValidationOptions any_size;  // the spider is 3 units wide: keep it
          any_size.max_extent = 1e6;
          ValidateMesh(LoadMesh(p, load), p, any_size);
        });
    accepted += tally.accepted;
    refused += tally.refused;
  }
  WriteObjectPly(dir + "/object.ply", testing::MakeBox(Eigen::Vector3d(0.1, 0.05, 0.02)));
  const testing::MutationTally own = testing::RunMutations(
      dir + "/object.ply", dir + "/mutated_object.ply", 300, [](const std::string& p) {
        ReadObjectPly(p);
      });
  EXPECT_GT(own.refused, 100);  // most damage to our own format is caught
  EXPECT_GT(refused, 100);
  EXPECT_EQ(accepted + refused, 6 * 150);
}

}  // namespace
}  // namespace gf
