// The 7-DoF Franka Emika Panda arm: modified DH kinematics (Craig), joint limits, forward
// kinematics, the geometric Jacobian, manipulability, and an analytic inverse kinematics after
// He & Liu (2021) with q7 as the free parameter.
//
// Frames: `base` is the robot's base (link0), `flange` is link8 (0.107 m beyond joint 7). The
// franka_ros `panda_hand` frame is the flange turned by −π/4 about z; the hand's TCP is 0.1034 m
// further along z. Grasps in the toolchain's grasp frame reach the hand through
// GripperModel::T_armhand_grasp (core/gripper.h). Values from docs/refine.md and the Franka
// documentation (DH table, limits).
#pragma once

#include <Eigen/Core>

#include <array>
#include <vector>

namespace gf {

using Vector7d = Eigen::Matrix<double, 7, 1>;
using Matrix67d = Eigen::Matrix<double, 6, 7>;

struct PandaDh {
  double a, d, alpha;  // m, m, rad: link transform RotX(alpha)·TransX(a)·RotZ(q)·TransZ(d)
};

struct PandaArm {
  // Modified DH rows of joints 1..7 (Franka documentation, "Denavit–Hartenberg parameters").
  static constexpr std::array<PandaDh, 7> kDh = {{{0.0, 0.333, 0.0},
                                                  {0.0, 0.0, -1.5707963267948966},
                                                  {0.0, 0.316, 1.5707963267948966},
                                                  {0.0825, 0.0, 1.5707963267948966},
                                                  {-0.0825, 0.384, -1.5707963267948966},
                                                  {0.0, 0.0, 1.5707963267948966},
                                                  {0.088, 0.0, 1.5707963267948966}}};
  static constexpr double kFlangeOffset = 0.107;           // m, joint 7 → flange along z7
  static constexpr double kHandYaw = -0.7853981633974483;  // rad, flange → panda_hand about z
  static constexpr double kHandTcp = 0.1034;               // m, panda_hand → TCP along z
  // Panda (not FR3) position limits, rad.
  static Vector7d LowerLimits();
  static Vector7d UpperLimits();
  // The "ready" pose [0, −π/4, 0, −3π/4, 0, π/2, π/4].
  static Vector7d ReadyPose();
};

// T_base_frame for frames 1..7 and the flange ([0] = frame 1, [7] = flange).
std::array<Eigen::Matrix4d, 8> PandaFrames(const Vector7d& q);
// T_base_flange.
Eigen::Matrix4d PandaForward(const Vector7d& q);
// The flange pose that puts the panda_hand frame at T_base_hand (and back).
Eigen::Matrix4d FlangeFromHand(const Eigen::Matrix4d& T_base_hand);
Eigen::Matrix4d HandFromFlange(const Eigen::Matrix4d& T_base_flange);

// Geometric Jacobian (base frame; rows: linear velocity of the flange origin, then angular).
Matrix67d PandaJacobian(const Vector7d& q);
// The same from the frames PandaFrames(q) returned (no second pass of forward kinematics).
Matrix67d PandaJacobian(const std::array<Eigen::Matrix4d, 8>& frames);
// Yoshikawa's manipulability √det(J Jᵀ), m³/rad³-like units; independent of the tool offset.
double Manipulability(const Vector7d& q);
double Manipulability(const Matrix67d& J);

// Sum of joint-limit excess, rad (0 inside the limits shrunk by `margin`).
double JointLimitViolation(const Vector7d& q, double margin = 0.0);

// One IK branch of He & Liu's construction: elbow case (q4 root), wrist case (q6 root) and
// shoulder case (q1/q2 sign). 8 combinations.
struct PandaIkSolution {
  Vector7d q = Vector7d::Zero();
  int branch = 0;             // 4·elbow + 2·wrist + shoulder
  double reach_excess = 0.0;  // m the wrist centre lies beyond the arm's reach (0 when reachable)
  double limit_excess = 0.0;  // rad beyond the joint limits (JointLimitViolation)
  double pose_error = 0.0;    // FK check: max |T_FK − T_target| entry (translations in m)
  // Manipulability(q) when PandaIkOptions::manipulability asked for it (else 0), from the frames
  // of the FK check.
  double manipulability = 0.0;
};

struct PandaIkOptions {
  double fk_tolerance = 1e-6;  // a solution whose FK misses the target by more is rejected
  // When true, branches that miss the reach or the joint limits are still returned, with q4
  // clamped to full stretch and the excess recorded (the execution classifier's smooth score).
  bool relaxed = false;
  // Also fill PandaIkSolution::manipulability (the execution classifier's ω), reusing the FK
  // check's frames: it halves the forward kinematics of E's search.
  bool manipulability = false;
};

// All IK solutions of T_base_flange at the given q7, verified by forward kinematics. q1_seed is
// used for q1 at the shoulder singularity (z3 vertical), where only q1 + q3 is determined.
// Without `relaxed`, only exact solutions within the joint limits are returned.
std::vector<PandaIkSolution> PandaInverse(const Eigen::Matrix4d& T_base_flange,
                                          double q7,
                                          const PandaIkOptions& options = {},
                                          double q1_seed = 0.0);

// The solution for one branch at one q7 (relaxed as above); false when the construction fails
// (e.g. the wrist on the shoulder axis) or, when not relaxed, when the branch is invalid.
bool PandaInverseBranch(const Eigen::Matrix4d& T_base_flange,
                        double q7,
                        int branch,
                        const PandaIkOptions& options,
                        double q1_seed,
                        PandaIkSolution* solution);

}  // namespace gf
