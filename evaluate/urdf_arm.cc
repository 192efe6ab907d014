#include "evaluate/urdf_arm.h"

#include "core/errors.h"
#include "core/file_utils.h"

#include <Eigen/LU>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <kdl/chain.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>

namespace gf {
namespace {

Eigen::Isometry3d ToEigen(const urdf::Pose& pose) {
  double x, y, z, w;
  pose.rotation.getQuaternion(x, y, z, w);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return T;
}

KDL::Frame ToKdl(const Eigen::Isometry3d& T) {
  KDL::Frame f;
  for (int r = 0; r < 3; ++r) {
    f.p(r) = T.translation()(r);
    for (int c = 0; c < 3; ++c) f.M(r, c) = T.linear()(r, c);
  }
  return f;
}

Eigen::Isometry3d ToEigen(const KDL::Frame& f) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    T.translation()(r) = f.p(r);
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = f.M(r, c);
  }
  return T;
}

std::shared_ptr<fcl::CollisionGeometry<double>> ToFcl(const urdf::Geometry& geometry,
                                                      const std::string& where) {
  switch (geometry.type) {
    case urdf::Geometry::BOX: {
      const auto& box = static_cast<const urdf::Box&>(geometry);
      return std::make_shared<fcl::Boxd>(box.dim.x, box.dim.y, box.dim.z);
    }
    case urdf::Geometry::CYLINDER: {
      const auto& cylinder = static_cast<const urdf::Cylinder&>(geometry);
      return std::make_shared<fcl::Cylinderd>(cylinder.radius, cylinder.length);
    }
    case urdf::Geometry::SPHERE:
      return std::make_shared<fcl::Sphered>(static_cast<const urdf::Sphere&>(geometry).radius);
    default:
      throw InputError(where + ": a mesh collision; the judge takes boxes, cylinders and spheres");
  }
}

}  // namespace

UrdfArm::UrdfArm(const std::string& path, const std::string& base_link, const std::string& tip_link)
    : path_(path), chain_(std::make_unique<KDL::Chain>()) {
  if (!FileExists(path)) throw InputError(path + ": no such robot file (a URDF)");
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDFFile(path);
  if (!model) throw InputError(path + ": not a readable URDF");
  urdf::LinkConstSharedPtr base = model->getLink(base_link);
  urdf::LinkConstSharedPtr tip = model->getLink(tip_link);
  if (!base) throw InputError(path + ": no link '" + base_link + "' (the arm's base)");
  if (!tip) throw InputError(path + ": no link '" + tip_link + "' (the grasp frame)");

  // The links from the tip up to the base, then in chain order.
  std::vector<urdf::LinkConstSharedPtr> links;
  for (urdf::LinkConstSharedPtr link = tip; link != base; link = link->getParent()) {
    if (!link->getParent()) {
      throw InputError(path + ": link '" + tip_link + "' does not descend from '" + base_link +
                       "'");
    }
    links.push_back(link);
  }
  std::reverse(links.begin(), links.end());

  std::vector<double> lower, upper;
  int last_movable = -1;
  for (size_t s = 0; s < links.size(); ++s) {
    const urdf::Joint& joint = *links[s]->parent_joint;
    const std::string where = path + ": joint '" + joint.name + "'";
    const Eigen::Isometry3d T_parent_joint = ToEigen(joint.parent_to_joint_origin_transform);
    const KDL::Frame F = ToKdl(T_parent_joint);
    if (joint.type == urdf::Joint::FIXED) {
      chain_->addSegment(KDL::Segment(links[s]->name, KDL::Joint(joint.name, KDL::Joint::None), F));
      continue;
    }
    if (joint.type != urdf::Joint::REVOLUTE) {
      throw InputError(where + ": type must be revolute or fixed");
    }
    if (!joint.limits || !(joint.limits->lower < joint.limits->upper)) {
      throw InputError(where + ": limit: lower < upper expected");
    }
    const KDL::Vector axis(joint.axis.x, joint.axis.y, joint.axis.z);
    chain_->addSegment(KDL::Segment(
        links[s]->name, KDL::Joint(joint.name, F.p, F.M * axis, KDL::Joint::RotAxis), F));
    lower.push_back(joint.limits->lower);
    upper.push_back(joint.limits->upper);
    last_movable = static_cast<int>(s);
  }
  if (lower.empty()) throw InputError(path + ": no movable joint between the base and the tip");
  lower_ = Eigen::Map<Eigen::VectorXd>(lower.data(), lower.size());
  upper_ = Eigen::Map<Eigen::VectorXd>(upper.data(), upper.size());

  const auto add_shapes = [&](const urdf::Link& link, int segment) {
    for (const urdf::CollisionSharedPtr& c : link.collision_array) {
      if (!c || !c->geometry) continue;
      ArmCollisionShape shape;
      shape.link = link.name;
      shape.name = c->name;
      shape.segment = segment;
      shape.hand = segment > last_movable;
      shape.T_link_shape = ToEigen(c->origin);
      shape.geometry = ToFcl(*c->geometry, path + ": link '" + link.name + "' collision");
      shapes_.push_back(shape);
    }
  };
  add_shapes(*base, -1);
  for (size_t s = 0; s < links.size(); ++s) add_shapes(*links[s], static_cast<int>(s));
}

UrdfArm::~UrdfArm() = default;

UrdfArm::UrdfArm(const UrdfArm& other)
    : path_(other.path_),
      chain_(std::make_unique<KDL::Chain>(*other.chain_)),
      lower_(other.lower_),
      upper_(other.upper_),
      shapes_(other.shapes_) {}

std::vector<Eigen::Isometry3d> UrdfArm::SegmentPoses(const Eigen::VectorXd& q) const {
  std::vector<Eigen::Isometry3d> poses;
  poses.reserve(chain_->getNrOfSegments());
  KDL::Frame T_base_tip = KDL::Frame::Identity();
  int j = 0;
  for (unsigned s = 0; s < chain_->getNrOfSegments(); ++s) {
    const KDL::Segment& segment = chain_->getSegment(s);
    const bool movable = segment.getJoint().getType() != KDL::Joint::None;
    T_base_tip = T_base_tip * segment.pose(movable ? q(j++) : 0.0);
    poses.push_back(ToEigen(T_base_tip));
  }
  return poses;
}

Eigen::Isometry3d UrdfArm::TipPose(const Eigen::VectorXd& q) const {
  return SegmentPoses(q).back();
}

double UrdfArm::Manipulability(const Eigen::VectorXd& q) const {
  KDL::ChainJntToJacSolver solver(*chain_);
  KDL::JntArray angles(joints());
  angles.data = q;
  KDL::Jacobian jacobian(joints());
  if (solver.JntToJac(angles, jacobian) < 0) return 0.0;
  const Eigen::MatrixXd& J = jacobian.data;
  return std::sqrt(std::max(0.0, (J * J.transpose()).determinant()));
}

bool UrdfArm::WithinLimits(const Eigen::VectorXd& q) const {
  return (q.array() >= lower_.array()).all() && (q.array() <= upper_.array()).all();
}

}  // namespace gf
