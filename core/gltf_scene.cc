#include "core/gltf_scene.h"

#include "core/file_utils.h"

#include <assimp/Exporter.hpp>
#include <assimp/material.h>
#include <assimp/scene.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

namespace gf {
namespace {

// assimp's aiScene owns its meshes, materials and nodes through raw arrays and deletes them in
// its destructor, so they are allocated with new[] here and handed over at once; the scene itself
// is held by a unique_ptr.

aiColor4D ScoreColour(double score) {
  // Red → yellow → green, as in the renders.
  const double s = std::clamp(score, 0.0, 1.0);
  return aiColor4D(static_cast<float>(s < 0.5 ? 1.0 : 2.0 * (1.0 - s)),
                   static_cast<float>(s < 0.5 ? 2.0 * s : 1.0),
                   0.1f,
                   1.0f);
}

// Blue → red over [0, 1].
aiColor4D RampColour(double t) {
  const double s = std::clamp(t, 0.0, 1.0);
  return aiColor4D(static_cast<float>(s), 0.3f, static_cast<float>(1.0 - s), 1.0f);
}

aiColor4D PartColour(int part) {
  static const float kPalette[6][3] = {{0.12f, 0.47f, 0.71f},
                                       {1.0f, 0.5f, 0.05f},
                                       {0.17f, 0.63f, 0.17f},
                                       {0.84f, 0.15f, 0.16f},
                                       {0.58f, 0.4f, 0.74f},
                                       {0.55f, 0.34f, 0.29f}};
  const float* c = kPalette[static_cast<size_t>(std::max(part, 0)) % 6];
  return aiColor4D(c[0], c[1], c[2], 1.0f);
}

aiMaterial* Material(const std::string& name, const aiColor4D& colour) {
  auto material = std::make_unique<aiMaterial>();
  const aiString label(name);
  material->AddProperty(&label, AI_MATKEY_NAME);
  material->AddProperty(&colour, 1, AI_MATKEY_BASE_COLOR);
  material->AddProperty(&colour, 1, AI_MATKEY_COLOR_DIFFUSE);
  return material.release();
}

aiMesh* TriangleMeshOf(const std::string& name,
                       const std::vector<Eigen::Vector3d>& vertices,
                       const std::vector<Eigen::Vector3i>& faces,
                       unsigned material) {
  auto mesh = std::make_unique<aiMesh>();
  mesh->mName = aiString(name);
  mesh->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  mesh->mMaterialIndex = material;
  mesh->mNumVertices = static_cast<unsigned>(vertices.size());
  mesh->mVertices = new aiVector3D[vertices.size()];
  for (size_t i = 0; i < vertices.size(); ++i) {
    mesh->mVertices[i] = aiVector3D(static_cast<float>(vertices[i].x()),
                                    static_cast<float>(vertices[i].y()),
                                    static_cast<float>(vertices[i].z()));
  }
  mesh->mNumFaces = static_cast<unsigned>(faces.size());
  mesh->mFaces = new aiFace[faces.size()];
  for (size_t f = 0; f < faces.size(); ++f) {
    mesh->mFaces[f].mNumIndices = 3;
    mesh->mFaces[f].mIndices = new unsigned[3];
    for (int k = 0; k < 3; ++k) mesh->mFaces[f].mIndices[k] = static_cast<unsigned>(faces[f][k]);
  }
  return mesh.release();
}

aiMesh* PointMeshOf(const ExportedScene& scene, unsigned material) {
  auto mesh = std::make_unique<aiMesh>();
  mesh->mName = aiString("cloud");
  mesh->mPrimitiveTypes = aiPrimitiveType_POINT;
  mesh->mMaterialIndex = material;
  const size_t n = scene.cloud_F.size();
  mesh->mNumVertices = static_cast<unsigned>(n);
  mesh->mVertices = new aiVector3D[n];
  mesh->mColors[0] = new aiColor4D[n];
  float low = 0.0f, high = 0.0f;
  if (n > 0) {
    low = high = scene.cloud_F[0].z();
    for (const Eigen::Vector3f& p : scene.cloud_F) {
      low = std::min(low, p.z());
      high = std::max(high, p.z());
    }
  }
  mesh->mNumFaces = static_cast<unsigned>(n);
  mesh->mFaces = new aiFace[n];
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = scene.cloud_F[i];
    mesh->mVertices[i] = aiVector3D(p.x(), p.y(), p.z());
    mesh->mColors[0][i] = !scene.labels.empty()
                              ? PartColour(scene.labels[i])
                              : RampColour(high > low ? (p.z() - low) / (high - low) : 0.5);
    mesh->mFaces[i].mNumIndices = 1;
    mesh->mFaces[i].mIndices = new unsigned[1]{static_cast<unsigned>(i)};
  }
  return mesh.release();
}

// The 12 outward triangles of a box whose corner k has signs (k&1, k&2, k&4)
// (OrientedBox::Corners).
void AppendBox(const OrientedBox& box,
               std::vector<Eigen::Vector3d>* vertices,
               std::vector<Eigen::Vector3i>* faces) {
  static const int kFaces[12][3] = {{0, 2, 3},
                                    {0, 3, 1},
                                    {4, 5, 7},
                                    {4, 7, 6},
                                    {0, 1, 5},
                                    {0, 5, 4},
                                    {2, 6, 7},
                                    {2, 7, 3},
                                    {0, 4, 6},
                                    {0, 6, 2},
                                    {1, 3, 7},
                                    {1, 7, 5}};
  const int base = static_cast<int>(vertices->size());
  for (const Eigen::Vector3d& c : box.Corners()) vertices->push_back(c);
  for (const auto& f : kFaces) faces->emplace_back(base + f[0], base + f[1], base + f[2]);
}

aiMatrix4x4 ToAssimp(const Eigen::Matrix4d& T) {
  return aiMatrix4x4(T(0, 0),
                     T(0, 1),
                     T(0, 2),
                     T(0, 3),
                     T(1, 0),
                     T(1, 1),
                     T(1, 2),
                     T(1, 3),
                     T(2, 0),
                     T(2, 1),
                     T(2, 2),
                     T(2, 3),
                     T(3, 0),
                     T(3, 1),
                     T(3, 2),
                     T(3, 3));
}

aiNode* MeshNode(const std::string& name, unsigned mesh, const Eigen::Matrix4d& T_parent_node) {
  auto node = std::make_unique<aiNode>(name);
  node->mTransformation = ToAssimp(T_parent_node);
  node->mNumMeshes = 1;
  node->mMeshes = new unsigned[1]{mesh};
  return node.release();
}

void AdoptChildren(aiNode* parent, const std::vector<aiNode*>& children) {
  if (children.empty()) return;
  parent->mNumChildren = static_cast<unsigned>(children.size());
  parent->mChildren = new aiNode*[children.size()];
  for (size_t i = 0; i < children.size(); ++i) {
    children[i]->mParent = parent;
    parent->mChildren[i] = children[i];
  }
}

void CheckScene(const ExportedScene& scene, const std::string& path) {
  for (const GripperGroup& group : scene.groups) {
    for (const SceneGripper& g : group.grippers) {
      if (!g.T_F_grasp.allFinite()) {
        throw std::invalid_argument(path + ": group '" + group.name + "': a non-finite grasp pose");
      }
      if (!(g.score >= 0.0 && g.score <= 1.0)) {
        throw std::invalid_argument(path + ": group '" + group.name + "': score " +
                                    std::to_string(g.score) + " outside [0, 1]");
      }
    }
  }
  if (!scene.labels.empty() && scene.labels.size() != scene.cloud_F.size()) {
    throw std::invalid_argument(path + ": " + std::to_string(scene.labels.size()) + " labels for " +
                                std::to_string(scene.cloud_F.size()) + " points");
  }
}

}  // namespace

std::string GripperNodeName(const std::string& group, int rank, double score) {
  char text[64];
  std::snprintf(text, sizeof(text), "_%d_p%.3f", rank, score);
  return group + text;
}

void WriteGltfScene(const std::string& path,
                    const ExportedScene& scene,
                    const GripperModel& gripper) {
  CheckScene(scene, path);
  std::vector<aiMesh*> meshes;
  std::vector<aiMaterial*> materials;
  std::vector<aiNode*> children;
  const auto add = [&](aiMesh* mesh, aiMaterial* material) {
    mesh->mMaterialIndex = static_cast<unsigned>(materials.size());
    materials.push_back(material);
    meshes.push_back(mesh);
    return static_cast<unsigned>(meshes.size() - 1);
  };
  const Eigen::Matrix4d I = Eigen::Matrix4d::Identity();
  if (!scene.cloud_F.empty()) {
    const unsigned m = add(PointMeshOf(scene, 0), Material("cloud", aiColor4D(1, 1, 1, 1)));
    children.push_back(MeshNode("cloud", m, I));
  }
  if (scene.mesh_F) {
    const unsigned m = add(TriangleMeshOf("mesh", scene.mesh_F->vertices, scene.mesh_F->faces, 0),
                           Material("mesh", aiColor4D(0.75f, 0.75f, 0.78f, 1.0f)));
    children.push_back(MeshNode("mesh", m, I));
  }
  if (scene.T_F_table) {
    const double h = 0.5 * scene.table_size;
    const std::vector<Eigen::Vector3d> corners = {
        {-h, -h, 0.0}, {h, -h, 0.0}, {h, h, 0.0}, {-h, h, 0.0}};
    const unsigned m = add(TriangleMeshOf("table", corners, {{0, 1, 2}, {0, 2, 3}}, 0),
                           Material("table", aiColor4D(0.55f, 0.45f, 0.35f, 1.0f)));
    children.push_back(MeshNode("table", m, *scene.T_F_table));
  }
  std::vector<Eigen::Vector3d> box_vertices;
  std::vector<Eigen::Vector3i> box_faces;
  for (const OrientedBox& box : gripper.CollisionBoxes(gripper.max_opening)) {
    AppendBox(box, &box_vertices, &box_faces);
  }
  for (const GripperGroup& group : scene.groups) {
    auto group_node = std::make_unique<aiNode>(group.name);
    std::vector<aiNode*> grippers;
    for (size_t k = 0; k < group.grippers.size(); ++k) {
      const SceneGripper& g = group.grippers[k];
      const std::string name = GripperNodeName(group.name, static_cast<int>(k) + 1, g.score);
      const unsigned m = add(TriangleMeshOf(name, box_vertices, box_faces, 0),
                             Material(name, ScoreColour(g.score)));
      grippers.push_back(MeshNode(name, m, g.T_F_grasp));
    }
    AdoptChildren(group_node.get(), grippers);
    children.push_back(group_node.release());
  }

  auto ai = std::make_unique<aiScene>();
  ai->mRootNode = new aiNode("graspflow_scene");
  Eigen::Matrix4d T_gltf_F = Eigen::Matrix4d::Identity();  // F's +z up → glTF's +y up
  T_gltf_F.block<3, 3>(0, 0) << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  ai->mRootNode->mTransformation = ToAssimp(T_gltf_F);
  AdoptChildren(ai->mRootNode, children);
  ai->mNumMeshes = static_cast<unsigned>(meshes.size());
  ai->mMeshes = new aiMesh*[meshes.size()];
  std::copy(meshes.begin(), meshes.end(), ai->mMeshes);
  ai->mNumMaterials = static_cast<unsigned>(materials.size());
  ai->mMaterials = new aiMaterial*[materials.size()];
  std::copy(materials.begin(), materials.end(), ai->mMaterials);

  AtomicFile file(path);  // creates the parent folder
  Assimp::Exporter exporter;
  if (exporter.Export(ai.get(), "glb2", file.temp_path()) != aiReturn_SUCCESS) {
    throw std::runtime_error(
        path + ": assimp could not write the glTF file: " + exporter.GetErrorString());
  }
  file.Commit();
}

}  // namespace gf
