// The physics label of one grasp: a free-floating gripper closes on a free object and shakes it.
//
// Semantics follow ACRONYM (Eppner et al. 2021): no gravity; the object free (a compound of convex
// hulls with the given mass and friction, inertia from its mesh); the gripper free-floating: its
// hand is kinematic on a prescribed path, its two fingers slide on rails (Bullet slider
// constraints) driven by force-limited motors with the config's finger_force, their asymmetry
// spring-centred as by the real gripper's mimic gear. The gripper starts fully open at the grasp
// pose (the caller only simulates grasps whose open gripper is collision-free), closes until the
// opening stalls, squeezes for settle_time, then shakes: forward/back along the approach (+z) by
// shake_distance and ± shake_angle about the pitch axis (the grasp x axis, along which the fingers
// move) through the TCP. Held iff the opening stays above min_width and both pads still touch the
// object at the end. Object motions (closing_*, shaking_*) are relative to the hand, as ACRONYM
// records them.
//
// Speed (~2-3 ms per trial on one core, see bench/grasp_sim_bench.cc): a new world per trial with
// small pools (~10 µs); no simulation at all when nothing reaches into the pads' swept volume or
// the fingers' sweep hits nothing; the free part of the closing is fast-forwarded (both fingers
// moved to just short of the first contact a sweep finds); early exit once the object is lost (no
// pad contact for lost_contact_time, or lost_distance away from where it sat in the hand).
//
// Everything comes from the GripperModel boxes: palm boxes on the hand body, the +x finger's boxes
// (and its mirror image for −x) on two finger bodies; nothing is Panda-specific.
//
// Threads and determinism: one GraspSimulator per thread. Debian's Bullet has no BT_THREADSAFE, so
// each simulator owns all its Bullet state (its shapes, and a fresh world per trial); nothing
// mutable is shared, the two-body constraint constructors avoid Bullet's shared static fixed body.
// Since every trial builds its world anew from read-only shapes, a result depends only on (object,
// grasp, options, gripper), never on earlier trials or threads: bitwise, on one machine and build.
// Bullet headers stay in the .cc files (grasp_sim_internal.h).
#pragma once

#include "core/gripper.h"
#include "core/mesh.h"
#include "core/options.h"

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace gf {
namespace grasp_sim_internal {
struct SimulatorImpl;
}

struct GraspSimOptions {
  double time_step = 1.0 / 240.0;  // s, one Bullet step, no substeps
  // Step of the closing and the squeeze before the shake (s); 0: time_step.
  double close_time_step = 0.0;
  // Sequential-impulse iterations per step. 40, not 20: with 20 the friction at the pads is under-
  // resolved (held rate 57 % vs 63 % at 40 or more) and labels agree with a dt/4, 80-iteration
  // reference on 81 % of grasps, with 40 on 88 % (gf-bench-sim-convergence), at ~25 % more time.
  int solver_iterations = 40;
  // The solver stops a step's iterations early once an iteration changed the constraint rows'
  // velocities by less than this (m/s, root of the sum of squares; Bullet's least-squares residual
  // threshold); 0: always all solver_iterations.
  double solver_tolerance = 0.0;
  // Closing speed of each finger (m/s); 0 uses the gripper's finger_speed.
  double closing_speed = 0.0;
  // Longest closing phase (s); 0: long enough to close fully from max_opening, plus 20 %.
  double close_time = 0.0;
  // The fingers have stalled when, over the last stall_time (s), they closed slower on average than
  // this fraction of the closing speed.
  double stall_speed_fraction = 0.05;
  double stall_time = 0.016;
  // Time after the stall with the motors still squeezing, before the hand moves, s.
  double settle_time = 0.025;
  double shake_distance = 0.10;                          // m, forward and back along the approach
  double shake_angle = 30.0 * 3.14159265358979 / 180.0;  // rad, ± about the pitch axis, TCP centred
  // Duration of the translation cycle (forward, back past the start, home) and of the rotation
  // cycle (+angle, −angle, home), s. Each is two raised-cosine bumps that start and end at rest;
  // peak accelerations with the defaults: 49 m/s² and 260 rad/s².
  double shake_period = 0.40;
  double shake_rotation_period = 0.40;
  // Start of the rotation cycle after the start of the translation cycle, s. 0 runs both at once
  // (half the steps of running them one after the other, which shake_rotation_delay = shake_period
  // gives).
  double shake_rotation_delay = 0.0;
  // Held at the end: the opening stays above this (m) and both pads touched the object during the
  // last held_contact_time (s).
  double min_width = 0.002;
  double held_contact_time = 0.016;
  // Early exits: the object counts as lost once no pad has touched it for lost_contact_time (s)
  // while shaking, or its centre has moved more than lost_distance (m) in the hand since the phase
  // began.
  double lost_contact_time = 0.05;
  double lost_distance = 0.05;
  double object_mass = 0.2;      // kg, used by SetObject(hulls, props)
  double object_friction = 1.0;  // Coulomb coefficient, used by SetObject(hulls, props)
  // Collision margin of hulls and gripper boxes (m). Bullet adds a hull's margin outside its points
  // and keeps a box's inside, so keep it small: the default 0.04 would inflate hulls by 4 cm.
  double collision_margin = 0.001;
  // Fingers lighter than this (kg) are simulated at this mass. The hand is kinematic, so the finger
  // mass only matters numerically: a 15 g finger squeezing a 200 g object is an ill-conditioned
  // chain for the iterative solver and lets the object creep.
  double min_finger_mass = 0.1;
  // Torsional friction of the pads (m, Bullet's spinning coefficient; times the object's friction):
  // resists the object turning about the closing axis beyond what the contact patch's own friction
  // gives. 0: only the patch, which is what tells a corner grasp from a face grasp. Not monotone in
  // Bullet: on the end of a stick 0.005 and 0.01 hold less than 0 or 0.02 (gf-bench-sim-convergence
  // on the demo set: 0.01 raises the fidelity from 87 % to 90 %, docs/datagen.md).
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

  // Sets the object for the following trials; builds its Bullet shapes once. `hulls` are in the
  // object frame (DecomposeConvex), `props` from ComputeMassProperties of the object's watertight
  // mesh gives the centre of mass and the inertia (scaled to `mass`). Throws std::invalid_argument
  // for no hulls, a hull with fewer than 4 points, a non-positive volume, mass or friction.
  void SetObject(const std::vector<std::vector<Eigen::Vector3d>>& hulls,
                 const MassProperties& props,
                 double mass,
                 double friction);
  // Same with the options' object_mass and object_friction.
  void SetObject(const std::vector<std::vector<Eigen::Vector3d>>& hulls,
                 const MassProperties& props);
  bool HasObject() const;

  // Simulates one trial with the grasp frame at T_obj_grasp (object frame). Requires SetObject.
  GraspTrialResult Run(const Eigen::Matrix4d& T_obj_grasp);

  const GraspSimOptions& options() const;
  const GripperModel& gripper() const;

 private:
  std::unique_ptr<grasp_sim_internal::SimulatorImpl> impl_;
};

}  // namespace gf
