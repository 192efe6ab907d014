#include "refine/sampler_scene.h"

#include "core/options.h"
#include "refine/scene.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace gf {

void SceneRuleOptions::Check() const {
  CheckOption(pregrasp_distance >= 0.0 && pregrasp_distance <= 0.5,
              "sampler_pregrasp_distance",
              "a distance in [0, 0.5] m");
  CheckOption(std::abs(table_clearance) <= 0.05,
              "sampler_table_clearance",
              "a distance in [-0.05, 0.05] m");
  CheckOption(view_angle > 0.0 && view_angle <= 3.1415926535897931,
              "sampler_view_angle",
              "an angle in (0, pi] rad");
}

void SceneRuleOptions::Register(OptionRegistry* r) {
  r->Add("sampler_table",
         &table,
         "samplers drop grasps whose gripper or pre-grasp reaches below the scene's table");
  r->Add("sampler_pregrasp_distance",
         &pregrasp_distance,
         "samplers' table rule: pre-grasp distance back along the approach, m");
  r->Add("sampler_table_clearance",
         &table_clearance,
         "samplers' table rule: clearance of the gripper above the table, m");
  r->Add("sampler_observed_side",
         &observed_side,
         "samplers drop grasps approaching from a side no camera of the cloud saw");
  r->Add(
      "sampler_view_angle",
      &view_angle,
      "samplers' view rule: largest angle between the approach's back direction and a camera, rad");
  r->Add("sampler_clear_approach",
         &clear_approach,
         "samplers drop grasps whose open hand passes through the observed cloud on its way in "
         "from the pre-grasp");
}

TablePlane TableInObjectFrame(const Scene& scene) {
  // World plane z = h: n_w = e_z, offset −h. In the object frame p_w = R p_o + t, so
  // n_o = Rᵀ e_z and offset = n_w·t − h.
  const Eigen::Matrix3d R_world_obj = scene.T_world_obj.topLeftCorner<3, 3>();
  const Eigen::Vector3d t_world_obj = scene.T_world_obj.topRightCorner<3, 1>();
  TablePlane plane;
  plane.normal = R_world_obj.transpose() * Eigen::Vector3d::UnitZ();
  plane.offset = t_world_obj.z() - scene.table_height;
  return plane;
}

SamplerScene MakeSamplerScene(const Scene& scene,
                              const std::vector<Eigen::Matrix4d>& T_obj_camera,
                              bool with_table) {
  SamplerScene out;
  if (with_table) out.table_obj = TableInObjectFrame(scene);
  for (const Eigen::Matrix4d& T : T_obj_camera) out.cameras_obj.push_back(T.topRightCorner<3, 1>());
  return out;
}

SamplerCounts& SamplerCounts::operator+=(const SamplerCounts& other) {
  attempts += other.attempts;
  no_grasp += other.no_grasp;
  table += other.table;
  pregrasp_table += other.pregrasp_table;
  unobserved += other.unobserved;
  approach += other.approach;
  kept += other.kept;
  non_antipodal += other.non_antipodal;
  return *this;
}

std::string SamplerCounts::Summary() const {
  std::ostringstream out;
  out << attempts << " attempts";
  const char* separator = ": ";
  const auto part = [&](int64_t n, const char* what) {
    if (n == 0) return;
    out << separator << n << ' ' << what;
    separator = ", ";
  };
  part(no_grasp, "found nothing");
  part(table, "below the table");
  part(pregrasp_table, "pre-grasp below the table");
  part(unobserved, "from an unobserved side");
  part(approach, "with the hand passing through the cloud on the approach");
  part(kept, "kept");
  part(non_antipodal, "of them without antipodal contacts");
  return out.str();
}

SceneGraspFilter::SceneGraspFilter(const SamplerScene& scene,
                                   const GripperModel& gripper,
                                   const SceneRuleOptions& options,
                                   const std::vector<Eigen::Vector3f>& cloud_obj)
    : scene_(scene), options_(options), tcp_depth_(gripper.tcp_depth) {
  options.Check();
  for (const OrientedBox& box : gripper.CollisionBoxes(gripper.max_opening)) {
    for (const Eigen::Vector3d& c : box.Corners()) corners_grasp_.push_back(c);
  }
  if (!options.clear_approach) return;
  for (const Eigen::Vector3f& p : cloud_obj) cloud_obj_.push_back(p.cast<double>());
  approach_boxes_.emplace(gripper, 0.0, options.pregrasp_distance);
}

bool SceneGraspFilter::BelowTable(const Eigen::Matrix4d& T_obj_grasp, double back) const {
  const TablePlane& table = *scene_.table_obj;
  // The lowest corner over the boxes, in the grasp frame: n_grasp·c + offset at the pose.
  const Eigen::Vector3d n_grasp = T_obj_grasp.topLeftCorner<3, 3>().transpose() * table.normal;
  const double origin = table.SignedDistance(T_obj_grasp.topRightCorner<3, 1>());
  double lowest = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& c : corners_grasp_) {
    lowest = std::min(lowest, n_grasp.dot(c) - back * n_grasp.z());
  }
  return origin + lowest < options_.table_clearance;
}

bool SceneGraspFilter::ApproachHitsCloud(const Eigen::Matrix4d& T_obj_grasp) const {
  const Eigen::Matrix3d Rt = T_obj_grasp.topLeftCorner<3, 3>().transpose();
  const Eigen::Vector3d t = T_obj_grasp.topRightCorner<3, 1>();
  for (const Eigen::Vector3d& p_obj : cloud_obj_) {
    const Eigen::Vector3d p_grasp = Rt * (p_obj - t);
    if (!approach_boxes_->OutsideBound(p_grasp) && approach_boxes_->Contains(p_grasp)) return true;
  }
  return false;
}

GraspRule SceneGraspFilter::Check(const Eigen::Matrix4d& T_obj_grasp) const {
  if (options_.table && scene_.table_obj) {
    if (BelowTable(T_obj_grasp, 0.0)) return GraspRule::kTable;
    if (BelowTable(T_obj_grasp, options_.pregrasp_distance)) return GraspRule::kPregraspTable;
  }
  if (options_.observed_side && !scene_.cameras_obj.empty()) {
    const Eigen::Vector3d approach = T_obj_grasp.block<3, 1>(0, 2);
    const Eigen::Vector3d tcp = T_obj_grasp.topRightCorner<3, 1>() + tcp_depth_ * approach;
    const double min_cos = std::cos(options_.view_angle);
    bool seen = false;
    for (const Eigen::Vector3d& camera : scene_.cameras_obj) {
      const Eigen::Vector3d to_camera = camera - tcp;
      const double distance = to_camera.norm();
      if (distance > 0.0 && -approach.dot(to_camera) >= min_cos * distance) seen = true;
    }
    if (!seen) return GraspRule::kUnobserved;
  }
  if (!cloud_obj_.empty() && ApproachHitsCloud(T_obj_grasp)) return GraspRule::kApproach;
  return GraspRule::kKept;
}

void SceneGraspFilter::Count(GraspRule rule, SamplerCounts* counts) const {
  switch (rule) {
    case GraspRule::kKept:
      ++counts->kept;
      break;
    case GraspRule::kTable:
      ++counts->table;
      break;
    case GraspRule::kPregraspTable:
      ++counts->pregrasp_table;
      break;
    case GraspRule::kUnobserved:
      ++counts->unobserved;
      break;
    case GraspRule::kApproach:
      ++counts->approach;
      break;
  }
}

Eigen::Matrix3d LevelClosingAxis(const Eigen::Matrix3d& R_obj_grasp,
                                 const TablePlane& table,
                                 double max_angle) {
  const Eigen::Vector3d x = R_obj_grasp.col(0);
  const double lean = std::asin(std::clamp(x.dot(table.normal), -1.0, 1.0));
  if (std::abs(lean) > max_angle || std::abs(lean) < 1e-12) return R_obj_grasp;
  const Eigen::Vector3d axis = x.cross(table.normal).normalized();
  // Rotating x about `axis` by −lean takes it into the plane.
  return Eigen::AngleAxisd(-lean, axis).toRotationMatrix() * R_obj_grasp;
}

void OrientNormalsToCameras(const std::vector<Eigen::Vector3f>& points,
                            const std::vector<Eigen::Vector3d>& cameras_obj,
                            std::vector<Eigen::Vector3f>* normals) {
  if (cameras_obj.empty()) return;
  for (size_t i = 0; i < points.size(); ++i) {
    Eigen::Vector3f& n = (*normals)[i];
    double best = -1.0, sign = 1.0;
    for (const Eigen::Vector3d& camera : cameras_obj) {
      const Eigen::Vector3d to_camera = (camera - points[i].cast<double>()).normalized();
      const double c = n.cast<double>().dot(to_camera);
      if (std::abs(c) > best) {
        best = std::abs(c);
        sign = c < 0.0 ? -1.0 : 1.0;
      }
    }
    if (sign < 0.0) n = -n;
  }
}

}  // namespace gf
