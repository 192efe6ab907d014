#include "datagen/grasp_sim.h"

#include "datagen/convex_decomposition.h"
#include "datagen/grasp_sim_internal.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace gf {
namespace grasp_sim_internal {

btTransform ToBt(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d& R = T.linear();
  const btMatrix3x3 basis(btScalar(R(0, 0)),
                          btScalar(R(0, 1)),
                          btScalar(R(0, 2)),
                          btScalar(R(1, 0)),
                          btScalar(R(1, 1)),
                          btScalar(R(1, 2)),
                          btScalar(R(2, 0)),
                          btScalar(R(2, 1)),
                          btScalar(R(2, 2)));
  return btTransform(basis, ToBtLength(T.translation()));
}

Eigen::Isometry3d FromBt(const btTransform& T) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  const btMatrix3x3& B = T.getBasis();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.linear()(r, c) = B[r][c];
  }
  out.translation() = FromBtLength(T.getOrigin());
  return out;
}

void ShapeSet::Finish(const std::vector<btTransform>& child_poses) {
  poses = child_poses;
  // One child at the body origin needs no compound: a cheaper narrowphase.
  if (children.size() == 1 && child_poses[0] == btTransform::getIdentity()) {
    root = children[0].get();
    return;
  }
  compound = std::make_unique<btCompoundShape>(true, static_cast<int>(children.size()));
  for (size_t i = 0; i < children.size(); ++i)
    compound->addChildShape(child_poses[i], children[i].get());
  root = compound.get();
}

namespace {

std::unique_ptr<btBoxShape> MakeBox(const OrientedBox& box, double margin) {
  auto shape = std::make_unique<btBoxShape>(ToBtLength(0.5 * box.size));
  shape->setMargin(
      btScalar(margin * kScale));  // a box's margin lies inside it: the solid stays exact
  // Polyhedral features make Bullet clip face against face: a whole contact patch per pad instead
  // of one GJK point per step, around which the object could spin.
  shape->initializePolyhedralFeatures();
  return shape;
}

// Boxes (in a frame with the body's axes) as children of a body whose origin is `origin`.
void AddBoxes(const std::vector<OrientedBox>& boxes,
              const Eigen::Vector3d& origin,
              double margin,
              ShapeSet* set) {
  std::vector<btTransform> poses;
  for (const OrientedBox& box : boxes) {
    set->children.push_back(MakeBox(box, margin));
    Eigen::Isometry3d T_body_box = Eigen::Isometry3d::Identity();
    T_body_box.linear() = box.rotation;
    T_body_box.translation() = box.center - origin;
    poses.push_back(ToBt(T_body_box));
  }
  set->Finish(poses);
}

}  // namespace

SimulatorImpl::SimulatorImpl(const GripperModel& g, const GraspSimOptions& o)
    : gripper(g), options(o) {
  gripper.Check();
  options.Check();
  const double margin = options.collision_margin;
  AddBoxes(gripper.palm_boxes, Eigen::Vector3d::Zero(), margin, &palm);

  // CollisionBoxes(max_opening) lists the palm boxes, then each finger box as a (+x, −x) pair.
  const std::vector<OrientedBox> all = gripper.CollisionBoxes(gripper.max_opening);
  const std::vector<OrientedBox> pads = gripper.Pads(gripper.max_opening);
  for (int f = 0; f < 2; ++f) {
    std::vector<OrientedBox> boxes;
    for (size_t i = gripper.palm_boxes.size() + f; i < all.size(); i += 2) boxes.push_back(all[i]);
    // Body origin at the pad centre: the squeeze then acts through the centre of mass and does not
    // tilt the finger on its rail (a tilted pair of fingers is a wedge that pushes the object out
    // through the fingertips). The hand is kinematic, so the real mass distribution does not
    // matter.
    const Eigen::Vector3d origin = pads[f].center;
    finger_origin_open[f] = origin;
    closing_direction[f] = Eigen::Vector3d(f == 0 ? -1.0 : 1.0, 0.0, 0.0);
    // The pad normally lies inside the finger boxes; if it does not, it must collide too.
    bool pad_inside = false;
    for (const OrientedBox& box : boxes) {
      bool inside = true;
      for (const Eigen::Vector3d& c : pads[f].Corners()) inside = inside && box.Contains(c, 1e-6);
      pad_inside = pad_inside || inside;
    }
    if (!pad_inside) boxes.push_back(pads[f]);
    AddBoxes(boxes, origin, margin, &finger[f]);
    pad_in_finger[f] = pads[f];
    pad_in_finger[f].center -= origin;
  }
  finger_mass = std::max(gripper.finger_mass, options.min_finger_mass);
  // The mass spread over a 10 cm radius: far stiffer against contact torques than the real finger,
  // as the rail of a real gripper is.
  finger_inertia = finger_mass * 0.01;
  closing_speed = options.closing_speed > 0.0 ? options.closing_speed : gripper.finger_speed;
  travel = 0.5 * (gripper.max_opening - gripper.min_opening);
  closing_volume = MakeBox(gripper.closing_volume, margin);
}

}  // namespace grasp_sim_internal

using grasp_sim_internal::SimulatorImpl;

void GraspSimOptions::Check() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  CheckOption(positive(time_step) && time_step <= 0.02, "sim_time_step", "a step in (0, 0.02] s");
  CheckOption(close_time_step == 0.0 || (positive(close_time_step) && close_time_step <= 0.02),
              "sim_close_time_step",
              "0 (time_step) or a step in (0, 0.02] s");
  CheckOption(solver_iterations >= 1 && solver_iterations <= 1000,
              "sim_solver_iterations",
              "an integer in [1, 1000]");
  CheckOption(std::isfinite(solver_tolerance) && solver_tolerance >= 0.0 && solver_tolerance < 10.0,
              "sim_solver_tolerance",
              "a speed in [0, 10) m/s (0: every iteration)");
  CheckOption(closing_speed >= 0.0 && closing_speed < 10.0,
              "sim_closing_speed",
              "a speed in [0, 10) m/s (0: the gripper's finger_speed)");
  CheckOption(close_time >= 0.0 && close_time < 60.0,
              "sim_close_time",
              "a duration in [0, 60) s (0: automatic)");
  CheckOption(stall_speed_fraction > 0.0 && stall_speed_fraction < 1.0,
              "sim_stall_speed_fraction",
              "a fraction in (0, 1)");
  CheckOption(stall_time > 0.0 && stall_time < 10.0, "sim_stall_time", "a duration in (0, 10) s");
  CheckOption(
      settle_time >= 0.0 && settle_time < 10.0, "sim_settle_time", "a duration in [0, 10) s");
  CheckOption(shake_distance >= 0.0 && shake_distance < 1.0,
              "sim_shake_distance",
              "a distance in [0, 1) m");
  CheckOption(shake_angle >= 0.0 && shake_angle <= kPi, "sim_shake_angle", "an angle in [0, pi]");
  CheckOption(
      positive(shake_period) && shake_period < 60.0, "sim_shake_period", "a duration in (0, 60) s");
  CheckOption(positive(shake_rotation_period) && shake_rotation_period < 60.0,
              "sim_shake_rotation_period",
              "a duration in (0, 60) s");
  CheckOption(shake_rotation_delay >= 0.0 && shake_rotation_delay < 60.0,
              "sim_shake_rotation_delay",
              "a delay in [0, 60) s");
  CheckOption(min_width >= 0.0 && min_width < 0.1, "sim_min_width", "a width in [0, 0.1) m");
  CheckOption(held_contact_time > 0.0 && held_contact_time < 10.0,
              "sim_held_contact_time",
              "a duration in (0, 10) s");
  CheckOption(lost_contact_time > 0.0 && lost_contact_time < 60.0,
              "sim_lost_contact_time",
              "a duration in (0, 60) s");
  CheckOption(positive(lost_distance), "sim_lost_distance", "a positive distance in m");
  CheckOption(
      positive(object_mass) && object_mass < 1000.0, "sim_object_mass", "a mass in (0, 1000) kg");
  CheckOption(object_friction >= 0.0 && object_friction <= 10.0,
              "sim_object_friction",
              "a coefficient in [0, 10]");
  CheckOption(positive(collision_margin) && collision_margin <= 0.01,
              "sim_collision_margin",
              "a margin in (0, 0.01] m");
  CheckOption(min_finger_mass >= 0.0 && min_finger_mass < 100.0,
              "sim_min_finger_mass",
              "a mass in [0, 100) kg");
  CheckOption(pad_spinning_friction >= 0.0 && pad_spinning_friction <= 1.0,
              "sim_pad_spinning_friction",
              "a coefficient in [0, 1] m");
}

void GraspSimOptions::Register(OptionRegistry* r) {
  r->Add("sim_time_step", &time_step, "physics step, s");
  r->Add("sim_close_time_step",
         &close_time_step,
         "physics step of the closing and squeeze, s (0: sim_time_step)");
  r->Add("sim_solver_iterations", &solver_iterations, "constraint solver iterations per step");
  r->Add("sim_solver_tolerance",
         &solver_tolerance,
         "stop a step's solver iterations once one changes the velocities by less, m/s (0: never)");
  r->Add("sim_closing_speed", &closing_speed, "finger closing speed, m/s (0: the gripper's)");
  r->Add("sim_close_time", &close_time, "longest closing phase, s (0: automatic)");
  r->Add("sim_stall_speed_fraction",
         &stall_speed_fraction,
         "fingers stalled below this fraction of the closing speed");
  r->Add("sim_stall_time", &stall_time, "window over which slow closing counts as a stall, s");
  r->Add("sim_settle_time", &settle_time, "squeezing time after the stall before shaking, s");
  r->Add("sim_shake_distance", &shake_distance, "shake amplitude along the approach, m");
  r->Add("sim_shake_angle", &shake_angle, "shake amplitude about the pitch (finger) axis, rad");
  r->Add("sim_shake_period", &shake_period, "duration of the translation shake cycle, s");
  r->Add("sim_shake_rotation_period",
         &shake_rotation_period,
         "duration of the rotation shake cycle, s");
  r->Add("sim_shake_rotation_delay",
         &shake_rotation_delay,
         "start of the rotation cycle after the translation's, s (0: together)");
  r->Add("sim_min_width", &min_width, "opening below which nothing is held, m");
  r->Add("sim_held_contact_time",
         &held_contact_time,
         "held: both pads touched within this final time, s");
  r->Add("sim_lost_contact_time",
         &lost_contact_time,
         "lost: no pad contact for this long while shaking, s");
  r->Add("sim_lost_distance", &lost_distance, "lost: the object moved this far in the hand, m");
  r->Add("sim_object_mass", &object_mass, "default object mass, kg");
  r->Add("sim_object_friction", &object_friction, "default object friction coefficient");
  r->Add("sim_collision_margin", &collision_margin, "Bullet collision margin, m");
  r->Add("sim_min_finger_mass", &min_finger_mass, "lower bound of the simulated finger mass, kg");
  r->Add("sim_pad_spinning_friction",
         &pad_spinning_friction,
         "torsional friction of the pads about the contact normal, m");
}

bool GraspTrialResult::operator==(const GraspTrialResult& o) const {
  return held == o.held && reason == o.reason && closing_linear == o.closing_linear &&
         closing_angular == o.closing_angular && shaking_linear == o.shaking_linear &&
         shaking_angular == o.shaking_angular && final_width == o.final_width &&
         contact_count == o.contact_count && steps == o.steps;
}

std::string ToString(const GraspTrialResult& r) {
  char text[256];
  std::snprintf(text,
                sizeof text,
                "held=%d reason=%d closing=(%.5f m, %.4f rad) shaking=(%.5f m, %.4f rad) "
                "width=%.5f contacts=%d steps=%d",
                r.held ? 1 : 0,
                static_cast<int>(r.reason),
                r.closing_linear,
                r.closing_angular,
                r.shaking_linear,
                r.shaking_angular,
                r.final_width,
                r.contact_count,
                r.steps);
  return text;
}

GraspSimulator::GraspSimulator(const GripperModel& gripper, const GraspSimOptions& options)
    : impl_(std::make_unique<SimulatorImpl>(gripper, options)) {}
GraspSimulator::~GraspSimulator() = default;
GraspSimulator::GraspSimulator(GraspSimulator&&) noexcept = default;
GraspSimulator& GraspSimulator::operator=(GraspSimulator&&) noexcept = default;

const GraspSimOptions& GraspSimulator::options() const { return impl_->options; }
const GripperModel& GraspSimulator::gripper() const { return impl_->gripper; }
bool GraspSimulator::HasObject() const { return impl_->object.root != nullptr; }

void GraspSimulator::SetObject(const std::vector<std::vector<Eigen::Vector3d>>& hulls,
                               const MassProperties& props) {
  SetObject(hulls, props, impl_->options.object_mass, impl_->options.object_friction);
}

void GraspSimulator::SetObject(const std::vector<std::vector<Eigen::Vector3d>>& hulls,
                               const MassProperties& props,
                               double mass,
                               double friction) {
  using namespace grasp_sim_internal;
  if (hulls.empty()) throw std::invalid_argument("SetObject: no convex hulls");
  for (const HullPoints& hull : hulls) {
    if (hull.size() < 4) throw std::invalid_argument("SetObject: a hull has fewer than 4 points");
  }
  if (!(props.volume > 0.0)) {
    throw std::invalid_argument("SetObject: the mesh volume is not positive (not watertight?)");
  }
  if (!(mass > 0.0 && std::isfinite(mass)))
    throw std::invalid_argument("SetObject: mass must be > 0");
  if (!(friction >= 0.0 && std::isfinite(friction))) {
    throw std::invalid_argument("SetObject: friction must be >= 0");
  }
  SimulatorImpl& s = *impl_;
  // Bullet wants the body frame at the centre of mass along the principal axes.
  const Eigen::Matrix3d inertia = props.inertia_unit_density * (mass / props.volume);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(inertia);
  Eigen::Matrix3d axes = eigen.eigenvectors();
  if (axes.determinant() < 0.0) axes.col(2) = -axes.col(2);
  // A needle-thin object has a near-zero moment, which makes the solver unstable; floor it.
  const Eigen::Vector3d moments = eigen.eigenvalues();
  s.object_inertia = moments.cwiseMax(1e-3 * moments.maxCoeff()).cwiseMax(1e-12);
  s.T_obj_body = Eigen::Isometry3d::Identity();
  s.T_obj_body.linear() = axes;
  s.T_obj_body.translation() = props.centroid;
  s.object_mass = mass;
  s.object_friction = friction;

  s.object = ShapeSet();
  const Eigen::Isometry3d T_body_obj = s.T_obj_body.inverse();
  std::vector<btTransform> poses;
  for (const HullPoints& hull : hulls) {
    auto shape = std::make_unique<btConvexHullShape>();
    for (const Eigen::Vector3d& p : hull) shape->addPoint(ToBtLength(T_body_obj * p), false);
    // A hull's margin is added outside its points and inflates the object: keep it small. Set it
    // before the cached bounding box is computed, which includes it.
    shape->setMargin(btScalar(s.options.collision_margin * kScale));
    shape->recalcLocalAabb();
    shape->initializePolyhedralFeatures();
    s.object.children.push_back(std::move(shape));
    poses.push_back(btTransform::getIdentity());
  }
  s.object.Finish(poses);
}

GraspTrialResult GraspSimulator::Run(const Eigen::Matrix4d& T_obj_grasp) {
  if (!HasObject()) throw std::logic_error("GraspSimulator::Run: SetObject first");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.matrix() = T_obj_grasp;
  return impl_->Run(T);
}

}  // namespace gf
