// Is the object between the fingers? S's contact gate (StabilityOptions::contact_points).
//
// A grasp whose closing volume (the box the pads sweep as they close, core/gripper.h) holds none of
// the observed cloud closes on air, and no trial holds it. The trained network does not know that
// well: on the study's training hammers, 289 of the 600 samples of one placement closed on nothing,
// and S gave them a mean p of 0.49, about what it gave the handle grasps that failed (0.52; README,
// *Twelfth session*). The gate is geometry, exact and cheap (one pass over the cloud a grasp).
//
// gap(g) = the distance from the closing volume at g to its k-th nearest cloud point, k =
// min_points: 0 exactly when at least k points lie inside. Its gradient (for gap > 0) moves the
// volume towards that point, so a flow outside the set is pulled back onto the object.
#pragma once

#include "core/gripper.h"
#include "refine/classifier.h"

#include <Eigen/Core>

#include <vector>

namespace gf {

class ClosingContact {
 public:
  // cloud_obj: the observed cloud (object frame); closing_volume_grasp: the gripper's closing
  // volume in the grasp frame. Throws std::invalid_argument when min_points < 1.
  ClosingContact(std::vector<Eigen::Vector3f> cloud_obj,
                 const OrientedBox& closing_volume_grasp,
                 int min_points);
  // Cloud points inside the closing volume at g.
  int PointsInside(const Vector6d& g) const;
  // gap(g) in m (see the top of this file); with `gradient`, d gap / d g (zero when gap is 0).
  // A cloud of fewer than min_points points has no gap of 0: the gap is then to its farthest point.
  double Gap(const Vector6d& g, Vector6d* gradient = nullptr) const;
  int min_points() const { return min_points_; }

 private:
  std::vector<Eigen::Vector3d> cloud_obj_;
  OrientedBox volume_;
  int min_points_;
};

}  // namespace gf
