// Cheap labels before physics: is the open gripper in collision with the object, and is there
// anything between its fingers?
#pragma once

#include "core/gripper.h"
#include "core/mesh_query.h"

#include <Eigen/Core>

namespace gf {

enum class GeometricLabel : uint8_t {
  kCandidate = 0,  // collision-free and the closing volume holds part of the object: simulate it
  kCollision = 1,  // palm or a finger (fully open) overlaps the object
  kEmpty = 2,      // nothing of the object inside the closing volume
};

// The gripper's boxes at full opening, moved into the object frame by T_obj_grasp.
std::vector<OrientedBox> GripperBoxesInObjectFrame(const GripperModel& gripper,
                                                   const Eigen::Matrix4d& T_obj_grasp);
OrientedBox TransformBox(const OrientedBox& box_grasp, const Eigen::Matrix4d& T_obj_grasp);

// Collision is tested first: a colliding grasp is "collision" whatever its closing volume holds.
GeometricLabel LabelGeometry(const MeshQuery& object,
                             const GripperModel& gripper,
                             const Eigen::Matrix4d& T_obj_grasp);

}  // namespace gf
