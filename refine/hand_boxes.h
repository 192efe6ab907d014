// The open hand's collision boxes as a point test in the grasp frame, shared by the samplers' hand
// test at the grasp (refine/samplers.cc) and the approach rule (refine/sampler_scene.h), which
// sweeps the same boxes back along the approach to the pre-grasp.
#pragma once

#include "core/gripper.h"

#include <Eigen/Core>

#include <vector>

namespace gf {

class OpenHandBoxes {
 public:
  // The boxes of `gripper` fully open, each grown by `margin` (m) and swept `sweep` (m) back along
  // the approach: the grasp frame's −z, where the hand comes from.
  OpenHandBoxes(const GripperModel& gripper, double margin, double sweep);

  // Whether p_grasp lies in a box somewhere on the sweep. The shipped grippers' boxes are
  // axis-aligned in the grasp frame, so the test is six comparisons a box (the swept bounds);
  // other boxes are tested at 5 mm steps of the sweep.
  bool Contains(const Eigen::Vector3d& p_grasp) const;

  // Whether p_grasp is farther from every swept box than the bounding sphere: a cheap early out.
  bool OutsideBound(const Eigen::Vector3d& p_grasp) const {
    return (p_grasp - bound_centre_).squaredNorm() > bound_radius_ * bound_radius_;
  }

  // The swept bounds (grown by the margin) when every box is axis-aligned in the grasp frame.
  bool aligned() const { return aligned_; }
  const std::vector<Eigen::Vector3d>& lo() const { return lo_; }
  const std::vector<Eigen::Vector3d>& hi() const { return hi_; }
  const std::vector<OrientedBox>& boxes() const { return boxes_; }

 private:
  std::vector<OrientedBox> boxes_;
  double margin_ = 0.0;
  double sweep_ = 0.0;
  int sweep_steps_ = 0;
  bool aligned_ = true;
  std::vector<Eigen::Vector3d> lo_, hi_;
  Eigen::Vector3d bound_centre_ = Eigen::Vector3d::Zero();
  double bound_radius_ = 0.0;
};

}  // namespace gf
