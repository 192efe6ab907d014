// Objects and grasps shared by the datagen tests.
#pragma once

#include "core/gripper.h"
#include "core/mesh.h"
#include "core/transform.h"

namespace gf::testing {

inline GripperModel Panda() {
  return LoadGripper(std::string(GF_SOURCE_DIR) + "/configs/grippers/franka_panda.json");
}

// Axis-aligned closed box centred at the origin (12 triangles).
inline TriangleMesh Box(const Eigen::Vector3d& size) {
  TriangleMesh mesh;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d sign((i & 1) ? 0.5 : -0.5, (i & 2) ? 0.5 : -0.5, (i & 4) ? 0.5 : -0.5);
    mesh.vertices.push_back(size.cwiseProduct(sign));
  }
  const int quads[6][4] = {
      {0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    mesh.faces.emplace_back(q[0], q[1], q[2]);
    mesh.faces.emplace_back(q[0], q[2], q[3]);
  }
  return mesh;
}

// A top-down grasp: approach −z of the object (gripper above), fingers closing along the object's x,
// with the TCP at `tcp_obj`.
inline Eigen::Matrix4d TopDownGrasp(const GripperModel& gripper, const Eigen::Vector3d& tcp_obj) {
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d::UnitX();
  R.col(2) = -Eigen::Vector3d::UnitZ();
  R.col(1) = R.col(2).cross(R.col(0));
  return MakeTransform(R, tcp_obj - gripper.tcp_depth * R.col(2));
}

}  // namespace gf::testing
