#include "refine/closing_contact.h"

#include <algorithm>
#include <stdexcept>

namespace gf {
namespace {

// A point in the box's own frame, and its distance from the box (0 inside).
struct BoxDistance {
  double distance = 0.0;
  Eigen::Vector3d outside_box = Eigen::Vector3d::Zero();  // point minus its nearest box point
};

BoxDistance DistanceToBox(const Eigen::Vector3d& p_box, const Eigen::Vector3d& half) {
  BoxDistance d;
  d.outside_box = p_box - p_box.cwiseMax(-half).cwiseMin(half);
  d.distance = d.outside_box.norm();
  return d;
}

}  // namespace

ClosingContact::ClosingContact(std::vector<Eigen::Vector3f> cloud_obj,
                               const OrientedBox& closing_volume_grasp,
                               int min_points)
    : volume_(closing_volume_grasp), min_points_(min_points) {
  if (min_points < 1) throw std::invalid_argument("ClosingContact: min_points must be >= 1");
  cloud_obj_.reserve(cloud_obj.size());
  for (const Eigen::Vector3f& p : cloud_obj) cloud_obj_.push_back(p.cast<double>());
}

int ClosingContact::PointsInside(const Vector6d& g) const {
  const Eigen::Matrix4d T_obj_grasp = GraspPose(g);
  const Eigen::Matrix3d R = T_obj_grasp.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = T_obj_grasp.topRightCorner<3, 1>();
  int inside = 0;
  for (const Eigen::Vector3d& p : cloud_obj_) inside += volume_.Contains(R.transpose() * (p - t));
  return inside;
}

double ClosingContact::Gap(const Vector6d& g, Vector6d* gradient) const {
  if (gradient != nullptr) gradient->setZero();
  if (cloud_obj_.empty()) return 0.0;
  const Eigen::Matrix4d T_obj_grasp = GraspPose(g);
  const Eigen::Matrix3d R = T_obj_grasp.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = T_obj_grasp.topRightCorner<3, 1>();
  // Box frame from the object frame: p_box = R_boxᵀ (Rᵀ (p − t) − c).
  const Eigen::Matrix3d R_box_obj = volume_.rotation.transpose() * R.transpose();
  const Eigen::Vector3d c_box = volume_.rotation.transpose() * volume_.center;
  const Eigen::Vector3d half = 0.5 * volume_.size;
  const auto distance_of = [&](size_t i) {
    return DistanceToBox(R_box_obj * (cloud_obj_[i] - t) - c_box, half);
  };
  std::vector<std::pair<double, int>> distances(cloud_obj_.size());
  for (size_t i = 0; i < cloud_obj_.size(); ++i) {
    distances[i] = {distance_of(i).distance, static_cast<int>(i)};
  }
  const size_t k = std::min(distances.size(), static_cast<size_t>(min_points_)) - 1;
  std::nth_element(distances.begin(), distances.begin() + k, distances.end());
  const auto [gap, index] = distances[k];
  if (gap <= 0.0 || gradient == nullptr) return gap;
  // d gap / d p_grasp = u_grasp (the unit direction from the box to the point, grasp frame), and
  // p_grasp = Rᵀ (p − t): d/dt = −R u, d/d rpy_k = (dR_k u) · (p − t).
  const Eigen::Vector3d p_minus_t = cloud_obj_[index] - t;
  const Eigen::Vector3d u_grasp = volume_.rotation * distance_of(index).outside_box / gap;
  gradient->head<3>() = -R * u_grasp;
  const std::array<Eigen::Matrix3d, 3> dR = RpyDerivatives(g.tail<3>());
  for (int j = 0; j < 3; ++j) (*gradient)[3 + j] = (dR[j] * u_grasp).dot(p_minus_t);
  return gap;
}

}  // namespace gf
