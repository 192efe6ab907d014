// What a base sampler knows of the scene around an observed cloud, in the cloud's (object) frame:
// the table plane and the cameras that saw the points. With it every sampler
//  - orients each estimated normal towards the camera that faces the point's surface most squarely
//    (a point a camera saw faces that camera, so of the normal's two signs the one facing it is
//    right; away-from-the-centroid, the rule without cameras, is wrong on a bowl's inner wall);
//  - drops a grasp whose open gripper, or the gripper at the pre-grasp `pregrasp_distance` back
//    along the approach, reaches below the table plane (+ `table_clearance`): the table rule;
//  - drops a grasp approaching from a side no camera observed: the direction from the TCP back to
//    the pre-grasp more than `view_angle` off the direction to every camera (the view rule). The
//    cameras are the robot's, above the table, so this keeps the hand on the seen, reachable side;
//  - drops a grasp whose open hand, moving in from the pre-grasp along its approach, passes through
//    a point of the observed cloud (the approach rule): a finger that would strike the object on
//    the way in (a box wider than the opening, a finger landing inside a mug's wall) cannot be
//    executed, whatever the arm can reach.
// Each rule's drops are counted (SamplerCounts), so a user sees why a sampler found few grasps.
#pragma once

#include "core/gripper.h"
#include "refine/hand_boxes.h"

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace gf {

class OptionRegistry;
struct Scene;

struct SceneRuleOptions {
  bool table = true;               // the table rule (when the scene has a table)
  double pregrasp_distance = 0.1;  // m back along the approach (the judge's and E's pre-grasp)
  double table_clearance = 0.0;    // m the gripper's boxes keep above the table plane
  bool observed_side = true;       // the view rule (when the cloud has camera poses)
  double view_angle = 1.5707963267948966;  // rad (90°)
  bool clear_approach = true;              // the approach rule (when the filter has the cloud)
  void Check() const;
  void Register(OptionRegistry* registry);
};

// The plane normal·p + offset = 0; `normal` is a unit vector pointing up, out of the table.
struct TablePlane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0.0;
  double SignedDistance(const Eigen::Vector3d& p) const { return normal.dot(p) + offset; }
};

struct SamplerScene {
  std::optional<TablePlane> table_obj;       // the table in the object frame
  std::vector<Eigen::Vector3d> cameras_obj;  // camera centres in the object frame
};

// The table of `scene` (the world plane z = table_height, the object at T_world_obj) in the object
// frame.
TablePlane TableInObjectFrame(const Scene& scene);

// What the samplers know: the table of `scene` (with the object placed) when `with_table`, and the
// camera centres of the views T_obj_camera.
SamplerScene MakeSamplerScene(const Scene& scene,
                              const std::vector<Eigen::Matrix4d>& T_obj_camera,
                              bool with_table);

// What the sampler's attempts gave. An attempt tries several hand orientations; one whose every
// candidate a rule dropped is counted under the rule that dropped its last candidate.
struct SamplerCounts {
  int64_t attempts = 0;
  int64_t no_grasp = 0;        // the sampler's own search found no candidate
  int64_t table = 0;           // the gripper at the grasp reaches below the table
  int64_t pregrasp_table = 0;  // ... at the pre-grasp
  int64_t unobserved = 0;      // approaches from a side no camera saw
  int64_t approach = 0;        // the open hand passes through the cloud on the way in
  int64_t kept = 0;
  int64_t non_antipodal = 0;  // kept GPD hands without antipodal contacts
  SamplerCounts& operator+=(const SamplerCounts& other);
  // "812 attempts: 402 found nothing, 150 below the table, ..." (the non-zero counts).
  std::string Summary() const;
};

enum class GraspRule { kKept, kTable, kPregraspTable, kUnobserved, kApproach };

// Applies the table, view and approach rules to T_obj_grasp. Thread-safe (const).
class SceneGraspFilter {
 public:
  // `cloud_obj`: the observed points the approach rule tests (none: no approach rule).
  SceneGraspFilter(const SamplerScene& scene,
                   const GripperModel& gripper,
                   const SceneRuleOptions& options,
                   const std::vector<Eigen::Vector3f>& cloud_obj = {});
  GraspRule Check(const Eigen::Matrix4d& T_obj_grasp) const;
  void Count(GraspRule rule, SamplerCounts* counts) const;
  // Whether the open gripper at T_obj_grasp reaches below the table (false without the table rule).
  bool IntoTable(const Eigen::Matrix4d& T_obj_grasp) const {
    return table() != nullptr && BelowTable(T_obj_grasp, 0.0);
  }
  // The table when the table rule applies (samplers shape their candidates to it).
  const TablePlane* table() const {
    return options_.table && scene_.table_obj ? &*scene_.table_obj : nullptr;
  }

 private:
  bool BelowTable(const Eigen::Matrix4d& T_obj_grasp, double back) const;
  // Whether a cloud point lies in a collision box of the open hand swept from the pre-grasp to
  // the grasp.
  bool ApproachHitsCloud(const Eigen::Matrix4d& T_obj_grasp) const;

  SamplerScene scene_;
  SceneRuleOptions options_;
  double tcp_depth_ = 0.0;
  std::vector<Eigen::Vector3d> corners_grasp_;  // the open gripper's box corners, grasp frame
  std::vector<Eigen::Vector3d> cloud_obj_;
  std::optional<OpenHandBoxes> approach_boxes_;  // swept from the pre-grasp (the approach rule)
};

// Turns R_obj_grasp (closing axis x, approach z) by the smallest rotation that makes the closing
// axis parallel to the table, when it is within `max_angle` of it; else returns it unchanged. Used
// with max_angle = the friction angle, so the fingers still close inside both contacts' cones: open
// fingers 8 cm apart whose axis leans 7° put one fingertip 5 mm lower, often into the table.
Eigen::Matrix3d LevelClosingAxis(const Eigen::Matrix3d& R_obj_grasp,
                                 const TablePlane& table,
                                 double max_angle);

// Flips each normal to face the camera with the largest |cos| between the normal and the direction
// from its point to the camera. No cameras: leaves the normals as they are.
void OrientNormalsToCameras(const std::vector<Eigen::Vector3f>& points,
                            const std::vector<Eigen::Vector3d>& cameras_obj,
                            std::vector<Eigen::Vector3f>* normals);

}  // namespace gf
