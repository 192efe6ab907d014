// Internals of GraspSimulator shared by grasp_sim.cc (setup) and grasp_sim_trial.cc (one trial).
// Includes Bullet; only those two files include it.
#pragma once

#include "core/gripper.h"
#include "core/transform.h"
#include "datagen/grasp_sim.h"

#include <Eigen/Geometry>
#include <btBulletDynamicsCommon.h>

#include <array>
#include <memory>
#include <vector>

namespace gf::grasp_sim_internal {

// Bullet works in centimetres (Bullet length units per metre). The float build's GJK treats two
// support points within sqrt(1e-4) = 1 unit of each other as equal (VORONOI_DEFAULT_EQUAL_VERTEX_
// THRESHOLD) and takes |v| < 1e-3 units as touching: in metres that stops GJK up to 3 mm away from
// the true distance between a finger box and a 48-sided cylinder hull (measured), so fingers sank 3
// mm into round objects before any contact appeared. At 100 units per metre the error is below 1e-5
// m. Masses stay in kg and time in s, so forces scale by kScale and inertias by kScale².
constexpr double kScale = 100.0;

inline btVector3 ToBtVector(const Eigen::Vector3d& v, double scale = 1.0) {
  return btVector3(btScalar(scale * v.x()), btScalar(scale * v.y()), btScalar(scale * v.z()));
}
// A point or displacement in metres → Bullet units.
inline btVector3 ToBtLength(const Eigen::Vector3d& v) { return ToBtVector(v, kScale); }
inline Eigen::Vector3d FromBtLength(const btVector3& v) {
  return Eigen::Vector3d(v.x(), v.y(), v.z()) / kScale;
}
btTransform ToBt(const Eigen::Isometry3d& T);
Eigen::Isometry3d FromBt(const btTransform& T);

// Convex child shapes and, when there is more than one (or one off the body origin), the compound
// that holds them. Owns everything `root` points to; read-only once built.
struct ShapeSet {
  std::vector<std::unique_ptr<btConvexShape>> children;
  std::vector<btTransform> poses;  // of the children in the body frame
  std::unique_ptr<btCompoundShape> compound;
  btCollisionShape* root = nullptr;

  void Finish(const std::vector<btTransform>& child_poses);
};

struct SimulatorImpl {
  GripperModel gripper;
  GraspSimOptions options;

  // Gripper shapes, built once. Finger 0 is the +x finger, 1 its mirror image. Each finger body's
  // origin is its pad centre with the hand's axes.
  ShapeSet palm;
  std::array<ShapeSet, 2> finger;
  std::array<Eigen::Vector3d, 2> finger_origin_open;  // hand frame, m, at full opening
  std::array<Eigen::Vector3d, 2> closing_direction;   // unit, hand frame
  std::array<OrientedBox, 2> pad_in_finger;           // pad box in its finger's body frame, m
  double finger_mass = 0.0;                           // kg
  double finger_inertia = 0.0;                        // kg·m², the same about every axis
  double closing_speed = 0.0;                         // m/s
  double travel = 0.0;                                // m per finger, fully open to fully closed
  std::unique_ptr<btBoxShape> closing_volume;

  // The object (SetObject).
  ShapeSet object;
  Eigen::Isometry3d T_obj_body = Eigen::Isometry3d::Identity();  // CoM, principal axes
  Eigen::Vector3d object_inertia = Eigen::Vector3d::Zero();      // principal moments, kg·m²
  double object_mass = 0.0;
  double object_friction = 0.0;

  SimulatorImpl(const GripperModel& gripper, const GraspSimOptions& options);
  GraspTrialResult Run(const Eigen::Isometry3d& T_obj_grasp) const;  // grasp_sim_trial.cc
};

}  // namespace gf::grasp_sim_internal
