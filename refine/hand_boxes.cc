#include "refine/hand_boxes.h"

#include <cmath>
#include <limits>

namespace gf {

OpenHandBoxes::OpenHandBoxes(const GripperModel& gripper, double margin, double sweep)
    : boxes_(gripper.CollisionBoxes(gripper.max_opening)),
      margin_(margin),
      sweep_(sweep),
      sweep_steps_(static_cast<int>(std::ceil(sweep / 0.005))) {
  Eigen::Vector3d all_lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d all_hi = -all_lo;
  for (const OrientedBox& box : boxes_) {
    aligned_ = aligned_ && box.rotation.isIdentity(1e-12);
    Eigen::Vector3d lo = box.center - 0.5 * box.size, hi = box.center + 0.5 * box.size;
    for (const Eigen::Vector3d& c : box.Corners()) {
      lo = lo.cwiseMin(c);
      hi = hi.cwiseMax(c);
    }
    lo -= Eigen::Vector3d::Constant(margin);
    hi += Eigen::Vector3d::Constant(margin);
    lo.z() -= sweep;
    lo_.push_back(lo);
    hi_.push_back(hi);
    all_lo = all_lo.cwiseMin(lo);
    all_hi = all_hi.cwiseMax(hi);
  }
  if (boxes_.empty()) return;
  bound_centre_ = 0.5 * (all_lo + all_hi);
  bound_radius_ = 0.5 * (all_hi - all_lo).norm();
}

bool OpenHandBoxes::Contains(const Eigen::Vector3d& p_grasp) const {
  for (size_t b = 0; b < boxes_.size(); ++b) {
    if (aligned_) {
      if ((p_grasp.array() >= lo_[b].array()).all() && (p_grasp.array() <= hi_[b].array()).all())
        return true;
      continue;
    }
    // The hand s back along the approach holds the point where the box holds p + s·e_z.
    for (int k = 0; k <= sweep_steps_; ++k) {
      const double s = sweep_steps_ > 0 ? sweep_ * k / sweep_steps_ : 0.0;
      if (boxes_[b].Contains(p_grasp + s * Eigen::Vector3d::UnitZ(), margin_)) return true;
    }
  }
  return false;
}

}  // namespace gf
