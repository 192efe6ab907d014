// UrdfArm: a serial arm and its collision shapes, read from a URDF with urdfdom and turned into an
// Orocos KDL chain — the robot model of gf-evaluate's execution judge (evaluate/execution_judge.h).
//
// The chain runs from `base_link` to `tip_link` (for configs/robots/panda_judge.urdf: panda_link0
// to the grasp frame). Every <collision> of the base link and of the links on the chain becomes an
// FCL shape (box, cylinder or sphere; meshes are refused) fixed in its link's frame. Links after
// the last movable joint are the hand: the judge checks them against the object on the approach
// only, the arm links everywhere.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <memory>
#include <string>
#include <vector>

namespace KDL {
class Chain;
}
namespace fcl {
template <typename S>
class CollisionGeometry;
}

namespace gf {

struct ArmCollisionShape {
  std::string link;  // the URDF link it belongs to
  std::string name;  // the <collision> element's name ("" when it has none)
  // The frame the shape is fixed in: -1 for the base link, else the chain segment whose tip is the
  // link (0-based, in chain order).
  int segment = -1;
  bool hand = false;  // after the last movable joint
  Eigen::Isometry3d T_link_shape = Eigen::Isometry3d::Identity();
  std::shared_ptr<fcl::CollisionGeometry<double>> geometry;
};

class UrdfArm {
 public:
  // Throws InputError naming the file and what is wrong (unreadable URDF, a link not found, a
  // joint that is neither revolute nor fixed, a mesh collision, a joint without limits).
  UrdfArm(const std::string& path, const std::string& base_link, const std::string& tip_link);
  ~UrdfArm();
  // A copy owns its own KDL chain; the FCL shapes are shared (FCL only reads them). KDL's joints
  // memoise their last pose in mutable members (orocos_kinematics_dynamics issue #373), so one arm
  // must not be used by two threads at once, even through its const methods: a thread takes a copy.
  UrdfArm(const UrdfArm& other);
  UrdfArm& operator=(const UrdfArm&) = delete;

  int joints() const { return static_cast<int>(lower_.size()); }
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }
  const KDL::Chain& chain() const { return *chain_; }
  const std::vector<ArmCollisionShape>& shapes() const { return shapes_; }
  const std::string& source_file() const { return path_; }

  // T_base_<segment tip> of every chain segment for the joint angles q.
  std::vector<Eigen::Isometry3d> SegmentPoses(const Eigen::VectorXd& q) const;
  // T_base_tip.
  Eigen::Isometry3d TipPose(const Eigen::VectorXd& q) const;
  // Yoshikawa's manipulability √det(J Jᵀ) of the 6×n base-frame Jacobian at the tip.
  double Manipulability(const Eigen::VectorXd& q) const;
  bool WithinLimits(const Eigen::VectorXd& q) const;

 private:
  std::string path_;
  std::unique_ptr<KDL::Chain> chain_;
  Eigen::VectorXd lower_, upper_;
  std::vector<ArmCollisionShape> shapes_;
};

}  // namespace gf
