// gf-refine --export_scene out.glb: one refinement as a 3D scene for any glTF viewer
// (core/gltf_scene.h): the observed cloud, the object's mesh when known, the table, and the top
// grasps before (node group "base") and after refinement ("refined"), each coloured and named by
// its ∏ᵢ pᵢ.
#pragma once

#include "core/gltf_scene.h"
#include "core/gripper.h"
#include "refine/cloud_input.h"
#include "refine/refine.h"
#include "refine/scene.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace gf {

// The object's mesh from a file: one of this project's PLYs (with its part labels), else any
// file assimp reads. Throws InputError naming the file.
TriangleMesh LoadObjectMesh(const std::string& path);

// The scene of one refinement in `export_options.frame` ("obj": the cloud's object frame;
// "robot": the robot base's frame of `scene`). `initial` holds every initial grasp (T_obj_grasp),
// indexed by RefinedGrasp::initial_index; the best `export_options.top` refined grasps and their
// initial grasps are drawn. `mesh_obj` may be null.
ExportedScene RefinedScene(const SceneExportOptions& export_options,
                           const RefineSummary& summary,
                           const std::vector<Eigen::Matrix4d>& initial,
                           const ObjectCloud& cloud,
                           const Scene& scene,
                           const TriangleMesh* mesh_obj);

}  // namespace gf
