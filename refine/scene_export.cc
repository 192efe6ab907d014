#include "refine/scene_export.h"

#include "core/errors.h"
#include "core/mesh_io.h"

#include <Eigen/Geometry>

#include <algorithm>

namespace gf {

TriangleMesh LoadObjectMesh(const std::string& path) {
  try {
    return ReadObjectPly(path);  // ours, with part labels
  } catch (const InputError&) {
    return LoadMesh(path);  // any other mesh file (assimp), unlabelled
  }
}

ExportedScene RefinedScene(const SceneExportOptions& export_options,
                           const RefineSummary& summary,
                           const std::vector<Eigen::Matrix4d>& initial,
                           const ObjectCloud& cloud,
                           const Scene& scene,
                           const TriangleMesh* mesh_obj) {
  const Eigen::Matrix4d T_F_obj =
      export_options.frame == "robot"
          ? Eigen::Matrix4d(scene.T_world_base.inverse() * scene.T_world_obj)
          : Eigen::Matrix4d::Identity();
  const Eigen::Matrix3f R = T_F_obj.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f t = T_F_obj.topRightCorner<3, 1>().cast<float>();

  ExportedScene out;
  for (const Eigen::Vector3f& p : cloud.points) out.cloud_F.push_back(R * p + t);
  if (cloud.HasLabels()) {
    out.labels.assign(cloud.labels.begin(), cloud.labels.end());
  }
  if (mesh_obj != nullptr) {
    TriangleMesh mesh = *mesh_obj;
    for (Eigen::Vector3d& v : mesh.vertices) {
      v = T_F_obj.topLeftCorner<3, 3>() * v + T_F_obj.topRightCorner<3, 1>();
    }
    out.mesh_F = std::move(mesh);
  }
  // The table top below the object, level in the world.
  Eigen::Matrix4d T_world_table = Eigen::Matrix4d::Identity();
  T_world_table.topRightCorner<3, 1>() << scene.T_world_obj(0, 3), scene.T_world_obj(1, 3),
      scene.table_height;
  out.T_F_table = T_F_obj * scene.T_world_obj.inverse() * T_world_table;

  const size_t count = std::min<size_t>(export_options.top, summary.ranked.size());
  GripperGroup base{"base", {}}, refined{"refined", {}};
  for (size_t k = 0; k < count; ++k) {
    const RefinedGrasp& g = summary.ranked[k];
    refined.grippers.push_back({T_F_obj * g.T_obj_grasp, std::clamp(g.p, 0.0, 1.0)});
    base.grippers.push_back({T_F_obj * initial.at(static_cast<size_t>(g.initial_index)),
                             std::clamp(g.initial_p, 0.0, 1.0)});
  }
  std::stable_sort(base.grippers.begin(),
                   base.grippers.end(),
                   [](const SceneGripper& a, const SceneGripper& b) { return a.score > b.score; });
  out.groups = {base, refined};
  return out;
}

}  // namespace gf
