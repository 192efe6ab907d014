// A parallel-jaw gripper as data, loaded from configs/grippers/*.json.
//
// Grasp frame (every gripper): the ACRONYM / 6-DoF GraspNet convention — origin at the hand base,
// the approach direction is +z, the fingers close along ±x, symmetric about the y-z plane. Nothing
// in the toolchain hard-codes the Panda: geometry, limits and the arm-side frame all come from the
// file. The file format is documented field by field in docs/formats.md.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

namespace gf {

// A box in the grasp frame: centre, full side lengths and orientation.
struct OrientedBox {
  std::string name;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();

  bool Contains(const Eigen::Vector3d& point, double margin = 0.0) const;
  // The 8 corners, in the same frame as the box.
  std::vector<Eigen::Vector3d> Corners() const;
};

struct GripperModel {
  std::string name;
  std::string source_file;  // the JSON it was loaded from ("" when built in code)

  double max_opening = 0.0;      // m, distance between the pads' inner faces when fully open
  double min_opening = 0.0;      // m, when fully closed
  double fingertip_depth = 0.0;  // m, z of the fingertips
  double tcp_depth = 0.0;        // m, z of the tool centre point (pad centre)
  double finger_force = 0.0;     // N per finger, continuous
  double finger_speed = 0.0;     // m/s per finger
  double hand_mass = 0.0;        // kg
  double finger_mass = 0.0;      // kg, each
  double pad_friction = 1.0;     // Coulomb coefficient of the pads

  std::vector<OrientedBox> palm_boxes;  // collision boxes of the hand body (do not move)
  // Collision boxes of the +x finger at full opening; the −x finger is its mirror image (x → −x).
  std::vector<OrientedBox> finger_boxes;
  // The +x finger's contact pad at full opening (inside its finger boxes); its −x face is the inner
  // face.
  OrientedBox pad;
  // The region swept by the pads when closing from full opening (between the open fingers).
  OrientedBox closing_volume;
  // The 6 control points of 6-DoF GraspNet (grasp frame), fed to the evaluator network.
  std::vector<Eigen::Vector3d> control_points;
  // The arm's end-effector frame (e.g. franka_ros panda_hand) from the grasp frame:
  // T_armhand_grasp. The Panda's is a rotation of −π/2 about z (its fingers close along y).
  Eigen::Matrix4d T_armhand_grasp = Eigen::Matrix4d::Identity();

  // Collision boxes of palm and both fingers at `opening` (m, clamped to [min, max]), grasp frame.
  std::vector<OrientedBox> CollisionBoxes(double opening) const;
  // The two pads at `opening`: [0] the +x finger's, [1] the −x finger's.
  std::vector<OrientedBox> Pads(double opening) const;
  // Throws std::invalid_argument naming the inconsistent field (fingers overlapping the palm, the
  // closing volume outside the fingers, ...).
  void Check() const;
};

// Loads and checks a gripper file; throws InputError naming the file and field.
GripperModel LoadGripper(const std::string& path);

// Resolves "franka_panda" to the shipped configs/grippers/franka_panda.json (core/file_utils.h,
// ResolveConfigFile); a path ending in .json is used as is.
std::string ResolveGripperPath(const std::string& name_or_path);

// The grasp frame whose fingers close along `closing_axis` (object frame, any sign) around
// `center`, rolled by `roll` about that axis, with `center` at depth `depth` along the approach
// (+z).
Eigen::Matrix4d GraspFromClosingAxis(const Eigen::Vector3d& center,
                                     const Eigen::Vector3d& closing_axis,
                                     double roll,
                                     double depth);

}  // namespace gf
