#include "refine/table_classifier.h"

#include "refine/execution_classifier.h"

#include <algorithm>
#include <limits>

namespace gf {

TableClearance::TableClearance(const Scene& scene,
                               const GripperModel& gripper,
                               double pregrasp_distance,
                               double margin)
    : T_world_obj_(scene.T_world_obj),
      table_height_(scene.table_height),
      pregrasp_distance_(pregrasp_distance),
      margin_(margin) {
  for (const OrientedBox& box : gripper.CollisionBoxes(gripper.max_opening)) {
    for (const Eigen::Vector3d& c : box.Corners()) corners_grasp_.push_back(c);
  }
}

double TableClearance::Penetration(const Vector6d& g, Vector6d* gradient) const {
  const Eigen::Matrix4d T_world_grasp = T_world_obj_ * GraspPose(g);
  const Eigen::Matrix3d R = T_world_grasp.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = T_world_grasp.topRightCorner<3, 1>();
  const Eigen::Vector3d approach = R.col(2);
  double lowest = std::numeric_limits<double>::infinity();
  Eigen::Vector3d p_lowest_grasp = Eigen::Vector3d::Zero();  // where it is, in the grasp frame
  for (const Eigen::Vector3d& corner : corners_grasp_) {
    const double z = (R * corner + t).z();
    // The pre-grasp: the same corner moved back along the approach.
    const double z_pregrasp = z - pregrasp_distance_ * approach.z();
    if (z < lowest) lowest = z, p_lowest_grasp = corner;
    if (z_pregrasp < lowest) {
      lowest = z_pregrasp;
      p_lowest_grasp = corner - pregrasp_distance_ * Eigen::Vector3d::UnitZ();
    }
  }
  const double penetration = std::max(0.0, table_height_ + margin_ - lowest);
  if (gradient != nullptr) {
    gradient->setZero();
    if (penetration > 0.0) {
      // z = e_zᵀ (R_world_obj (R(rpy) p + t_g) + t_world_obj), and the penetration is −z + const.
      const Eigen::RowVector3d up_obj = T_world_obj_.block<1, 3>(2, 0);
      gradient->head<3>() = -up_obj.transpose();
      const std::array<Eigen::Matrix3d, 3> dR = RpyDerivatives(g.tail<3>());
      for (int k = 0; k < 3; ++k) (*gradient)[3 + k] = -up_obj * (dR[k] * p_lowest_grasp);
    }
  }
  return penetration;
}

TableClassifier::TableClassifier(const Scene& scene,
                                 const GripperModel& gripper,
                                 const ExecutionOptions& options)
    : clearance_(scene, gripper, options.pregrasp_distance, options.table_margin),
      gain_(options.table_gain),
      offset_(options.unexecutable_offset) {
  options.Check();
}

void TableClassifier::Evaluate(const std::vector<Vector6d>& grasps,
                               std::vector<double>* logits,
                               std::vector<Vector6d>* gradients) const {
  logits->resize(grasps.size());
  if (gradients != nullptr) gradients->resize(grasps.size());
  for (size_t i = 0; i < grasps.size(); ++i) {
    Vector6d d_penetration;
    const double penetration = clearance_.Penetration(grasps[i], &d_penetration);
    (*logits)[i] = penetration > 0.0 ? -offset_ - gain_ * penetration : kClearLogit;
    if (gradients != nullptr) (*gradients)[i] = -gain_ * d_penetration;
  }
}

void TableClassifier::Feasible(const std::vector<Vector6d>& grasps,
                               std::vector<char>* inside) const {
  inside->resize(grasps.size());
  for (size_t i = 0; i < grasps.size(); ++i) {
    (*inside)[i] = clearance_.Penetration(grasps[i]) > 0.0 ? 0 : 1;
  }
}

void TableClassifier::ExitGradients(const std::vector<Vector6d>& grasps,
                                    std::vector<Vector6d>* gradients) const {
  gradients->resize(grasps.size());
  for (size_t i = 0; i < grasps.size(); ++i) clearance_.Penetration(grasps[i], &(*gradients)[i]);
}

}  // namespace gf
