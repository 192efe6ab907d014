#include "datagen/geometric_labels.h"

namespace gf {

OrientedBox TransformBox(const OrientedBox& box_grasp, const Eigen::Matrix4d& T_obj_grasp) {
  OrientedBox box = box_grasp;
  const Eigen::Matrix3d R = T_obj_grasp.topLeftCorner<3, 3>();
  box.center = R * box_grasp.center + T_obj_grasp.topRightCorner<3, 1>();
  box.rotation = R * box_grasp.rotation;
  return box;
}

std::vector<OrientedBox> GripperBoxesInObjectFrame(const GripperModel& gripper,
                                                   const Eigen::Matrix4d& T_obj_grasp) {
  std::vector<OrientedBox> boxes = gripper.CollisionBoxes(gripper.max_opening);
  for (OrientedBox& box : boxes) box = TransformBox(box, T_obj_grasp);
  return boxes;
}

GeometricLabel LabelGeometry(const MeshQuery& object,
                             const GripperModel& gripper,
                             const Eigen::Matrix4d& T_obj_grasp) {
  for (const OrientedBox& box : GripperBoxesInObjectFrame(gripper, T_obj_grasp)) {
    if (object.Overlaps(box)) return GeometricLabel::kCollision;
  }
  if (!object.Overlaps(TransformBox(gripper.closing_volume, T_obj_grasp)))
    return GeometricLabel::kEmpty;
  return GeometricLabel::kCandidate;
}

}  // namespace gf
