// The physics label of one grasp: a free-floating gripper closes on a free object and shakes it.
//
// Semantics follow ACRONYM (Eppner et al. 2021): no gravity, the object free (a compound of convex
// hulls with the given mass and friction, inertia from its mesh), the gripper free-floating (its hand
// moves on a prescribed path; two prismatic fingers are driven by force-limited motors with the
// gripper config's finger_force). The gripper starts fully open at the grasp pose (the caller only
// simulates grasps whose open gripper is collision-free), closes until the fingers stall, then shakes:
// forward and back along the approach (+z) by shake_distance, then ± shake_angle about the pitch axis
// (the grasp x axis, along which the fingers move) through the TCP. The grasp is positive iff the object
// is still between both pads at the end.
//
// Everything comes from the GripperModel boxes: palm boxes on the hand body, the +x finger's boxes
// (and its mirror image for −x) on two finger bodies; nothing is Panda-specific.
//
// Threads and determinism: one GraspSimulator per thread. Debian's Bullet has no BT_THREADSAFE, so
// each simulator owns all its Bullet state (shapes, and a fresh world per trial); nothing mutable is
// shared. Run() builds a new world for every trial from the cached shapes (a few µs with small pools),
// so its result depends only on (object, grasp, options, gripper), never on earlier trials.
// Bullet headers stay in grasp_sim.cc.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/gripper.h"
#include "core/mesh.h"
#include "core/options.h"

namespace gf {
namespace grasp_sim_internal {
struct SimulatorImpl;
}

struct GraspSimOptions {
  double time_step = 1.0 / 240.0;  // s, one Bullet step, no substeps
  int solver_iterations = 20;      // sequential-impulse iterations per step
  // Closing speed of each finger (m/s); 0 uses the gripper's finger_speed.
  double closing_speed = 0.0;
  // Longest closing phase (s); 0: long enough to close fully from max_opening, plus 20 %.
  double close_time = 0.0;
  // The fingers have stalled when, over the last stall_steps steps, they closed slower on average
  // than this fraction of the closing speed.
  double stall_speed_fraction = 0.05;
  int stall_steps = 4;
  // Steps after the stall with the motors still squeezing, before the hand moves.
  int settle_steps = 6;
  double shake_distance = 0.10;                    // m, forward and back along the approach
  double shake_angle = 30.0 * 3.14159265358979 / 180.0;  // rad, ± about the pitch axis through the TCP
  // Duration of the translation cycle (forward, back past the start, home) and of the rotation cycle
  // (+angle, −angle, home), s. Each is a smooth profile that starts and ends at rest.
  double shake_period = 0.40;
  double shake_rotation_period = 0.40;
  // Start of the rotation cycle after the start of the translation cycle, s. 0 runs both at once
  // (half the steps of running them one after the other, which shake_rotation_delay = shake_period
  // gives).
  double shake_rotation_delay = 0.0;
  // Held at the end: the opening stays above this (m) and both pads touched the object during the
  // last `held_contact_steps` steps.
  double min_width = 0.002;
  int held_contact_steps = 4;
  // Early exits while shaking: the object counts as lost once no pad has touched it for
  // `lost_contact_steps` steps, or its centre has moved more than `lost_distance` (m) from where it was
  // in the hand when the shake began.
  int lost_contact_steps = 12;
  double lost_distance = 0.05;
  double object_mass = 0.2;      // kg, used by SetObject(hulls, props)
  double object_friction = 1.0;  // Coulomb coefficient, used by SetObject(hulls, props)
  // Collision margin of hulls and gripper boxes (m). Bullet adds a hull's margin outside its points
  // and keeps a box's inside, so keep it small: the default 0.04 would inflate hulls by 4 cm.
  double collision_margin = 0.001;
  // Fingers lighter than this (kg) are simulated at this mass. The hand is kinematic, so the finger
  // mass only matters numerically: a 15 g finger squeezing a 200 g object is an ill-conditioned chain
  // for the iterative solver and lets the object creep.
  double min_finger_mass = 0.1;
  // Pad–pad spinning friction (m, Bullet's torsional coefficient times the combined friction): resists
  // the object turning about the closing axis beyond what the contact patch's own friction gives.
  double pad_spinning_friction = 0.0;

  void Check() const;
  void Register(OptionRegistry* registry);
};

enum GraspTrialReason : uint8_t {
  kHeld = 0,
  // 1 and 2 are the caller's (e.g. the open gripper collides): the trial is never simulated.
  kLostWhileClosing = 3,  // incl. nothing between the fingers after closing
  kLostWhileShaking = 4,
};

struct GraspTrialResult {
  bool held = false;
  uint8_t reason = kLostWhileClosing;  // GraspTrialReason
  // Object motion relative to the hand (position of its centre of mass in m, rotation angle in rad)
  // between the start and the end of each phase, as ACRONYM records it.
  double closing_linear = 0.0;
  double closing_angular = 0.0;
  double shaking_linear = 0.0;
  double shaking_angular = 0.0;
  double final_width = 0.0;  // opening between the pads' inner faces at the end, m
  int contact_count = 0;     // pad–object contact points at the end
  int steps = 0;             // Bullet steps simulated

  bool operator==(const GraspTrialResult& other) const;
  bool operator!=(const GraspTrialResult& other) const { return !(*this == other); }
};

std::string ToString(const GraspTrialResult& result);

class GraspSimulator {
 public:
  // Throws std::invalid_argument (gripper) or OptionError (options).
  GraspSimulator(const GripperModel& gripper, const GraspSimOptions& options);
  ~GraspSimulator();
  GraspSimulator(const GraspSimulator&) = delete;
  GraspSimulator& operator=(const GraspSimulator&) = delete;
  GraspSimulator(GraspSimulator&&) noexcept;
  GraspSimulator& operator=(GraspSimulator&&) noexcept;

  // Sets the object for the following trials; builds its Bullet shapes once. `hulls` are in the object
  // frame (DecomposeConvex), `props` from ComputeMassProperties of the object's watertight mesh gives
  // the centre of mass and the inertia (scaled to `mass`). Throws std::invalid_argument for no hulls,
  // a hull with fewer than 4 points, a non-positive volume, mass or friction.
  void SetObject(const std::vector<std::vector<Eigen::Vector3d>>& hulls,
                 const MassProperties& props,
                 double mass,
                 double friction);
  // Same with the options' object_mass and object_friction.
  void SetObject(const std::vector<std::vector<Eigen::Vector3d>>& hulls, const MassProperties& props);
  bool HasObject() const;

  // Simulates one trial with the grasp frame at T_obj_grasp (object frame). Requires SetObject.
  GraspTrialResult Run(const Eigen::Matrix4d& T_obj_grasp);

  const GraspSimOptions& options() const;
  const GripperModel& gripper() const;

 private:
  std::unique_ptr<grasp_sim_internal::SimulatorImpl> impl_;
};

}  // namespace gf
