// Objects and grasps shared by the datagen tests.
#pragma once

#include "core/gripper.h"
#include "core/mesh.h"
#include "core/transform.h"

#include "common/test_meshes.h"

namespace gf::testing {

inline GripperModel Panda() {
  return LoadGripper(std::string(GF_SOURCE_DIR) + "/configs/grippers/franka_panda.json");
}

// A top-down grasp: approach −z of the object (gripper above), fingers closing along the object's
// x, with the TCP at `tcp_obj`.
inline Eigen::Matrix4d TopDownGrasp(const GripperModel& gripper, const Eigen::Vector3d& tcp_obj) {
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d::UnitX();
  R.col(2) = -Eigen::Vector3d::UnitZ();
  R.col(1) = R.col(2).cross(R.col(0));
  return MakeTransform(R, tcp_obj - gripper.tcp_depth * R.col(2));
}

}  // namespace gf::testing
