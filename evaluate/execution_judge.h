// ExecutionJudge: can the robot execute a grasp? The evaluation's ground truth for the robot
// errors of the paper's Fig. 4C, written without any of the execution classifier E's code
// (refine/execution_classifier.h, refine/panda_arm.h) so that S+E is not graded by its own model.
//
// The robot is a URDF (configs/robots/panda_judge.urdf: the Panda from its published DH table, with
// capsules for the links and boxes for the open hand), read by urdfdom into an Orocos KDL chain
// (evaluate/urdf_arm.h). A grasp is executable when one arm configuration path exists:
// - numerical IK (KDL's Levenberg–Marquardt) from several seeds reaches the grasp within the joint
//   limits, checked by forward kinematics to the tolerances below;
// - from that solution, the arm follows the straight approach back to the pre-grasp (`pregrasp_
//   distance` back along the grasp's z) through `approach_poses` poses between them, each solved
//   from the previous one and no joint moving more than `max_joint_step` between two of them;
// - at every pose, FCL finds no contact of any link or the hand with the table (the plane of the
//   scene, less `table_tolerance`) and none of the arm links with the object's mesh; the open hand
//   is checked against the object at the approach poses and the pre-grasp (at the grasp itself the
//   Bullet trial judges it).
// Manipulability is E's preference, not a failure of the judge: it is reported, never thresholded.
// Self-collision of the arm is not checked.
#pragma once

#include "core/mesh.h"
#include "refine/scene.h"

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <string>

namespace gf {

class OptionRegistry;
class UrdfArm;

struct ExecutionJudgeOptions {
  std::string robot = "panda_judge";  // configs/robots/<name>.urdf, or a path ending in .urdf
  std::string base_link = "panda_link0";
  std::string tip_link = "grasp";    // the grasp frame (fingers close along x, approach z)
  double pregrasp_distance = 0.10;   // m back along the approach
  int approach_poses = 4;            // between the pre-grasp and the grasp
  int ik_seeds = 16;                 // IK starts per grasp (6 fixed arm shapes, then random ones)
  double position_tolerance = 1e-4;  // m, FK of a solution vs the target
  double rotation_tolerance = 1e-3;  // rad
  double max_joint_step = 0.35;      // rad between consecutive approach poses
  double table_tolerance = 0.002;    // m: touching the table this deep is not hitting it
  void Check() const;
  void Register(OptionRegistry* registry);
};

// Why a grasp cannot be executed, in the order the judge gets further: the verdict of a grasp is
// that of the attempt (IK seed) that got furthest.
enum class JudgeVerdict : uint8_t {
  kExecutable = 0,
  kNoIk = 1,            // no seed reaches the grasp within the joint limits
  kGraspCollision = 2,  // at the grasp, an arm link hits the table or object, or the hand the table
  kNoApproach = 3,      // no straight approach back to the pre-grasp within the joint limits
  kApproachCollision = 4  // on the approach or at the pre-grasp, the arm or hand hits something
};
const char* JudgeVerdictName(JudgeVerdict verdict);

struct ExecutionJudgement {
  bool executable = false;
  JudgeVerdict verdict = JudgeVerdict::kNoIk;
  double manipulability = 0.0;  // √det(JJᵀ) at the grasp, of the attempt reported (0: no IK)
  std::string contact;          // a collision verdict's first contact: "<link>/<shape> vs table"
};

class ExecutionJudge {
 public:
  // `scene.T_world_obj` holds the object's resting pose; `mesh_obj` is its mesh in the object
  // frame. Throws InputError for an unreadable robot file.
  ExecutionJudge(const Scene& scene,
                 const TriangleMesh& mesh_obj,
                 const ExecutionJudgeOptions& options);
  ~ExecutionJudge();

  // Thread-safe; the IK seeds are keyed by the pose, so a grasp gets the same verdict wherever
  // it appears.
  ExecutionJudgement Judge(const Eigen::Matrix4d& T_obj_grasp) const;
  // The first of the open hand's shapes that reaches into the table (deeper than
  // `table_tolerance`) at the grasp or anywhere on the straight approach from the pre-grasp; ""
  // when none does. Whatever the arm, no hand takes such a grasp with the object on this table:
  // the paper's simulated evaluation fails it as a table collision. The Bullet trial has no table.
  std::string HandInTable(const Eigen::Matrix4d& T_obj_grasp) const;
  // True when the tip reaches p_world pointing down at any of 8 turns about the vertical, ignoring
  // collisions: false says the object lies out of the robot's reach.
  bool Reaches(const Eigen::Vector3d& p_world) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// "panda_judge" → <config dir>/robots/panda_judge.urdf; a path ending in .urdf is used as is.
std::string ResolveRobotPath(const std::string& name_or_path);

}  // namespace gf
