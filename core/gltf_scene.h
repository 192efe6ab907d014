// 3D results for any viewer: a glTF 2.0 binary (.glb) of an observed cloud, the object's mesh, the
// table and gripper poses coloured by their score, written with assimp's exporter. Any glTF viewer
// opens it (Blender, MeshLab, three.js editors, Windows 3D Viewer, `gltf-viewer`).
//
// Node tree (names are what a viewer's outline shows):
//   graspflow_scene
//   ├── cloud                     points, coloured by part when labelled, else by height (blue→red)
//   ├── mesh                      the object's triangles, when known
//   ├── table                     a square of `table_size` on the table plane, when known
//   ├── <group>                   one per GripperGroup ("base", "refined")
//   │   └── <group>_<rank>_p<score>  the gripper's collision boxes at full opening, placed at
//   │                               T_F_grasp, coloured red (score 0) → yellow → green (score 1)
// Every pose is in one frame F (the object's or the robot's, as the caller chooses), +z up. glTF's
// units are metres, as here, but its up axis is +y: the root node's transform turns F's +z to +y
// (−90° about x), so viewers show the table level; every child keeps F's coordinates.
#pragma once

#include "core/gripper.h"
#include "core/mesh.h"

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

namespace gf {

struct SceneGripper {
  Eigen::Matrix4d T_F_grasp = Eigen::Matrix4d::Identity();
  double score = 0.0;  // in [0, 1]: the colour, and the node's name
};

struct GripperGroup {
  std::string name;                    // node name: "base", "refined"
  std::vector<SceneGripper> grippers;  // best first: the node names count ranks from 1
};

struct ExportedScene {
  std::vector<Eigen::Vector3f> cloud_F;
  // Part index per point (empty: colour by height), and the parts' names.
  std::vector<int> labels;
  std::optional<TriangleMesh> mesh_F;  // the object's mesh, already in F
  // The table's frame in F: the table top is its z = 0 plane, drawn as a square about its origin.
  std::optional<Eigen::Matrix4d> T_F_table;
  double table_size = 0.6;  // m, side of the square drawn
  std::vector<GripperGroup> groups;
};

// Writes `scene` as a glTF 2.0 binary to `path` atomically (a temporary renamed when complete).
// Throws std::invalid_argument for a non-finite pose or a score outside [0, 1], std::runtime_error
// naming the file when assimp cannot write it.
void WriteGltfScene(const std::string& path,
                    const ExportedScene& scene,
                    const GripperModel& gripper);

// The node name of the gripper of rank `rank` (from 1) in `group`: "refined_3_p0.812".
std::string GripperNodeName(const std::string& group, int rank, double score);

}  // namespace gf
