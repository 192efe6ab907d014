// WriteGltfScene, checked by reading the file back with assimp's glTF importer.
#include "core/gltf_scene.h"

#include "core/file_utils.h"

#include <assimp/Importer.hpp>
#include <assimp/material.h>
#include <assimp/scene.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace gf {
namespace {
namespace fs = std::filesystem;

const aiNode* Child(const aiNode* node, const std::string& name) {
  for (unsigned i = 0; i < node->mNumChildren; ++i) {
    if (name == node->mChildren[i]->mName.C_Str()) return node->mChildren[i];
  }
  return nullptr;
}

ExportedScene TestScene() {
  ExportedScene scene;
  for (int i = 0; i < 100; ++i) {
    scene.cloud_F.emplace_back(0.001f * i, 0.02f, 0.0005f * i);
    scene.labels.push_back(i < 50 ? 0 : 1);
  }
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {0.1, 0, 0}, {0, 0.1, 0}, {0, 0, 0.1}};
  mesh.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  scene.mesh_F = mesh;
  scene.T_F_table = Eigen::Matrix4d::Identity();
  GripperGroup base{"base", {}}, refined{"refined", {}};
  for (int k = 0; k < 2; ++k) {
    SceneGripper g;
    g.T_F_grasp(0, 3) = 0.01 * k;
    g.score = 0.2;
    base.grippers.push_back(g);
  }
  for (int k = 0; k < 3; ++k) {
    SceneGripper g;
    g.T_F_grasp(2, 3) = 0.1 + 0.01 * k;
    g.score = 1.0 - 0.1 * k;
    refined.grippers.push_back(g);
  }
  scene.groups = {base, refined};
  return scene;
}

TEST(WriteGltfScene, AssimpReadsBackTheNodesMeshesPosesAndColours) {
  const std::string path = ::testing::TempDir() + "/gltf_scene_test/scene.glb";
  fs::remove_all(fs::path(path).parent_path());
  const GripperModel gripper = LoadGripper(ResolveGripperPath("franka_panda"));
  WriteGltfScene(path, TestScene(), gripper);
  ASSERT_TRUE(FileExists(path));

  Assimp::Importer importer;
  const aiScene* read = importer.ReadFile(path, 0);
  ASSERT_NE(read, nullptr) << importer.GetErrorString();
  EXPECT_EQ(read->mNumMeshes, 8u);  // cloud, mesh, table, 2 + 3 grippers
  const aiNode* root = read->mRootNode;
  // The importer may wrap the file's root in a node of its own.
  if (Child(root, "graspflow_scene") != nullptr) root = Child(root, "graspflow_scene");
  ASSERT_NE(Child(root, "cloud"), nullptr);
  ASSERT_NE(Child(root, "mesh"), nullptr);
  ASSERT_NE(Child(root, "table"), nullptr);
  const aiNode* base = Child(root, "base");
  const aiNode* refined = Child(root, "refined");
  ASSERT_NE(base, nullptr);
  ASSERT_NE(refined, nullptr);
  EXPECT_EQ(base->mNumChildren, 2u);
  ASSERT_EQ(refined->mNumChildren, 3u);
  const aiNode* best = Child(refined, "refined_1_p1.000");
  ASSERT_NE(best, nullptr);
  ASSERT_NE(Child(refined, "refined_3_p0.800"), nullptr);
  EXPECT_NEAR(best->mTransformation.c4, 0.1, 1e-6);  // T_F_grasp's z translation

  const aiMesh* cloud = read->mMeshes[Child(root, "cloud")->mMeshes[0]];
  EXPECT_EQ(cloud->mNumVertices, 100u);
  EXPECT_EQ(cloud->mPrimitiveTypes, static_cast<unsigned>(aiPrimitiveType_POINT));
  EXPECT_TRUE(cloud->HasVertexColors(0));
  const aiMesh* hand = read->mMeshes[best->mMeshes[0]];
  const size_t boxes = gripper.CollisionBoxes(gripper.max_opening).size();
  EXPECT_EQ(hand->mNumFaces, 12 * boxes);
  aiColor4D colour;
  ASSERT_EQ(read->mMaterials[hand->mMaterialIndex]->Get(AI_MATKEY_BASE_COLOR, colour),
            aiReturn_SUCCESS);
  EXPECT_LT(colour.r, 0.05f);  // score 1: green
  EXPECT_GT(colour.g, 0.95f);
}

TEST(WriteGltfScene, RefusesAScoreOutsideTheUnitIntervalAndWritesNothing) {
  const std::string path = ::testing::TempDir() + "/gltf_scene_test_bad/scene.glb";
  fs::remove_all(fs::path(path).parent_path());
  ExportedScene scene = TestScene();
  scene.groups[1].grippers[0].score = 1.5;
  EXPECT_THROW(WriteGltfScene(path, scene, LoadGripper(ResolveGripperPath("franka_panda"))),
               std::invalid_argument);
  EXPECT_FALSE(FileExists(path));
}

}  // namespace
}  // namespace gf
