#include "datagen/grasp_sim.h"

#include <btBulletDynamicsCommon.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "datagen/convex_decomposition.h"

namespace gf {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Collision groups: gripper parts only collide with the object (the fingers pass through each other
// and the palm, as the real mechanism never lets them touch).
constexpr int kGripperGroup = 1 << 6;
constexpr int kObjectGroup = 1 << 7;

btVector3 ToBt(const Eigen::Vector3d& v) {
  return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z()));
}
Eigen::Vector3d FromBt(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }

btTransform ToBt(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d& R = T.linear();
  btMatrix3x3 basis(btScalar(R(0, 0)), btScalar(R(0, 1)), btScalar(R(0, 2)),
                    btScalar(R(1, 0)), btScalar(R(1, 1)), btScalar(R(1, 2)),
                    btScalar(R(2, 0)), btScalar(R(2, 1)), btScalar(R(2, 2)));
  return btTransform(basis, ToBt(T.translation()));
}

Eigen::Isometry3d FromBt(const btTransform& T) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  const btMatrix3x3& B = T.getBasis();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.linear()(r, c) = B[r][c];
  }
  out.translation() = FromBt(T.getOrigin());
  return out;
}

// 0 → +1 → 0 → −1 → 0 over u ∈ [0, 1]: two raised-cosine bumps, at rest at both ends and in the middle,
// so the hand never jumps in velocity.
double ShakeProfile(double u) {
  if (u <= 0.0 || u >= 1.0) return 0.0;
  const double bump = 0.5 * (1.0 - std::cos(4.0 * kPi * u));
  return u < 0.5 ? bump : -bump;
}

double RotationAngle(const Eigen::Matrix3d& R) {
  return std::abs(Eigen::AngleAxisd(R).angle());
}

// A convex child shape plus the shapes a compound of them needs. Owns everything it points to.
struct ShapeSet {
  std::vector<std::unique_ptr<btCollisionShape>> children;
  std::unique_ptr<btCompoundShape> compound;
  btCollisionShape* root = nullptr;

  // One child at the body origin needs no compound (cheaper narrowphase, and CCD would work).
  void Finish(const std::vector<btTransform>& child_poses) {
    if (children.size() == 1 && child_poses[0] == btTransform::getIdentity()) {
      root = children[0].get();
      return;
    }
    compound = std::make_unique<btCompoundShape>(true, static_cast<int>(children.size()));
    for (size_t i = 0; i < children.size(); ++i) {
      compound->addChildShape(child_poses[i], children[i].get());
    }
    root = compound.get();
  }
};

std::unique_ptr<btBoxShape> MakeBox(const OrientedBox& box, double margin) {
  auto shape = std::make_unique<btBoxShape>(ToBt(0.5 * box.size));
  shape->setMargin(btScalar(margin));  // box margins sit inside the box: the solid stays exact
  shape->initializePolyhedralFeatures();
  return shape;
}

// Boxes in the frame `T_frame_boxes⁻¹`: poses relative to a body origin at `origin` (axes unchanged).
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

struct ContactState {
  std::array<int, 2> pad_points = {0, 0};
  bool both() const { return pad_points[0] > 0 && pad_points[1] > 0; }
  bool any() const { return pad_points[0] > 0 || pad_points[1] > 0; }
};

}  // namespace

// ---------------------------------------------------------------------------------------------------
// Options and results.

void GraspSimOptions::Check() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  CheckOption(positive(time_step) && time_step <= 0.02, "sim_time_step", "a step in (0, 0.02] s");
  CheckOption(solver_iterations >= 1 && solver_iterations <= 1000, "sim_solver_iterations",
              "an integer in [1, 1000]");
  CheckOption(closing_speed >= 0.0 && closing_speed < 10.0, "sim_closing_speed",
              "a speed in [0, 10) m/s (0: the gripper's finger_speed)");
  CheckOption(close_time >= 0.0 && close_time < 60.0, "sim_close_time",
              "a duration in [0, 60) s (0: automatic)");
  CheckOption(stall_speed_fraction > 0.0 && stall_speed_fraction < 1.0, "sim_stall_speed_fraction",
              "a fraction in (0, 1)");
  CheckOption(stall_steps >= 1 && stall_steps <= 1000, "sim_stall_steps", "an integer in [1, 1000]");
  CheckOption(settle_steps >= 0 && settle_steps <= 10000, "sim_settle_steps",
              "an integer in [0, 10000]");
  CheckOption(shake_distance >= 0.0 && shake_distance < 1.0, "sim_shake_distance",
              "a distance in [0, 1) m");
  CheckOption(shake_angle >= 0.0 && shake_angle <= kPi, "sim_shake_angle", "an angle in [0, pi]");
  CheckOption(positive(shake_period) && shake_period < 60.0, "sim_shake_period",
              "a duration in (0, 60) s");
  CheckOption(positive(shake_rotation_period) && shake_rotation_period < 60.0,
              "sim_shake_rotation_period", "a duration in (0, 60) s");
  CheckOption(shake_rotation_delay >= 0.0 && shake_rotation_delay < 60.0, "sim_shake_rotation_delay",
              "a delay in [0, 60) s");
  CheckOption(min_width >= 0.0 && min_width < 0.1, "sim_min_width", "a width in [0, 0.1) m");
  CheckOption(held_contact_steps >= 1 && held_contact_steps <= 1000, "sim_held_contact_steps",
              "an integer in [1, 1000]");
  CheckOption(lost_contact_steps >= 1 && lost_contact_steps <= 100000, "sim_lost_contact_steps",
              "an integer in [1, 100000]");
  CheckOption(positive(lost_distance), "sim_lost_distance", "a positive distance in m");
  CheckOption(positive(object_mass) && object_mass < 1000.0, "sim_object_mass",
              "a mass in (0, 1000) kg");
  CheckOption(object_friction >= 0.0 && object_friction <= 10.0, "sim_object_friction",
              "a coefficient in [0, 10]");
  CheckOption(positive(collision_margin) && collision_margin <= 0.01, "sim_collision_margin",
              "a margin in (0, 0.01] m");
  CheckOption(min_finger_mass >= 0.0 && min_finger_mass < 100.0, "sim_min_finger_mass",
              "a mass in [0, 100) kg");
  CheckOption(pad_spinning_friction >= 0.0 && pad_spinning_friction <= 1.0,
              "sim_pad_spinning_friction", "a coefficient in [0, 1] m");
}

void GraspSimOptions::Register(OptionRegistry* r) {
  r->Add("sim_time_step", &time_step, "physics step, s");
  r->Add("sim_solver_iterations", &solver_iterations, "constraint solver iterations per step");
  r->Add("sim_closing_speed", &closing_speed, "finger closing speed, m/s (0: the gripper's)");
  r->Add("sim_close_time", &close_time, "longest closing phase, s (0: automatic)");
  r->Add("sim_stall_speed_fraction", &stall_speed_fraction,
         "fingers stalled below this fraction of the closing speed");
  r->Add("sim_stall_steps", &stall_steps, "consecutive slow steps that count as a stall");
  r->Add("sim_settle_steps", &settle_steps, "squeezing steps after the stall before shaking");
  r->Add("sim_shake_distance", &shake_distance, "shake amplitude along the approach, m");
  r->Add("sim_shake_angle", &shake_angle, "shake amplitude about the pitch (finger) axis, rad");
  r->Add("sim_shake_period", &shake_period, "duration of the translation shake cycle, s");
  r->Add("sim_shake_rotation_period", &shake_rotation_period,
         "duration of the rotation shake cycle, s");
  r->Add("sim_shake_rotation_delay", &shake_rotation_delay,
         "start of the rotation cycle after the translation's, s (0: together)");
  r->Add("sim_min_width", &min_width, "opening below which nothing is held, m");
  r->Add("sim_held_contact_steps", &held_contact_steps,
         "held: both pads touched within this many final steps");
  r->Add("sim_lost_contact_steps", &lost_contact_steps,
         "lost: no pad contact for this many steps while shaking");
  r->Add("sim_lost_distance", &lost_distance, "lost: the object moved this far in the hand, m");
  r->Add("sim_object_mass", &object_mass, "default object mass, kg");
  r->Add("sim_object_friction", &object_friction, "default object friction coefficient");
  r->Add("sim_collision_margin", &collision_margin, "Bullet collision margin, m");
  r->Add("sim_min_finger_mass", &min_finger_mass, "lower bound of the simulated finger mass, kg");
  r->Add("sim_pad_spinning_friction", &pad_spinning_friction,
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
  std::snprintf(text, sizeof text,
                "held=%d reason=%d closing=(%.5f m, %.4f rad) shaking=(%.5f m, %.4f rad) "
                "width=%.5f contacts=%d steps=%d",
                r.held ? 1 : 0, static_cast<int>(r.reason), r.closing_linear, r.closing_angular,
                r.shaking_linear, r.shaking_angular, r.final_width, r.contact_count, r.steps);
  return text;
}

// ---------------------------------------------------------------------------------------------------
// The simulator.

struct GraspSimulator::Impl {
  GripperModel gripper;
  GraspSimOptions options;

  // Gripper shapes, built once. Finger 0 is the +x finger, 1 its mirror image.
  ShapeSet palm;
  std::array<ShapeSet, 2> finger;
  std::array<Eigen::Vector3d, 2> finger_origin_open;  // body origin at full opening, hand frame
  std::array<Eigen::Vector3d, 2> closing_direction;   // unit, hand frame
  std::array<OrientedBox, 2> pad_in_finger;           // pad box in the finger body frame
  btVector3 finger_inertia;
  double finger_mass = 0.0;
  double closing_speed = 0.0;
  double travel = 0.0;  // per finger, from fully open to fully closed
  std::unique_ptr<btBoxShape> closing_volume;

  // The object, built by SetObject.
  ShapeSet object;
  Eigen::Isometry3d T_obj_body = Eigen::Isometry3d::Identity();  // principal frame at the CoM
  btVector3 object_inertia;
  double object_mass = 0.0;
  double object_friction = 0.0;

  Impl(const GripperModel& g, const GraspSimOptions& o);
  GraspTrialResult Run(const Eigen::Isometry3d& T_obj_grasp) const;
};

GraspSimulator::Impl::Impl(const GripperModel& g, const GraspSimOptions& o)
    : gripper(g), options(o) {
  gripper.Check();
  options.Check();
  const double margin = options.collision_margin;
  AddBoxes(gripper.palm_boxes, Eigen::Vector3d::Zero(), margin, &palm);

  // CollisionBoxes(max_opening) lists the palm boxes, then each finger box as (+x, −x) pairs.
  const std::vector<OrientedBox> all = gripper.CollisionBoxes(gripper.max_opening);
  const std::vector<OrientedBox> pads = gripper.Pads(gripper.max_opening);
  Eigen::Vector3d extent_lo, extent_hi;
  for (int f = 0; f < 2; ++f) {
    std::vector<OrientedBox> boxes;
    for (size_t i = gripper.palm_boxes.size() + f; i < all.size(); i += 2) boxes.push_back(all[i]);
    // Body origin at the boxes' centroid: the finger's inertia is taken about it.
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    double volume = 0.0;
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
    for (const OrientedBox& box : boxes) {
      const double v = box.size.prod();
      centroid += v * box.center;
      volume += v;
      for (const Eigen::Vector3d& c : box.Corners()) {
        lo = lo.cwiseMin(c);
        hi = hi.cwiseMax(c);
      }
    }
    centroid /= volume;
    finger_origin_open[f] = centroid;
    closing_direction[f] = Eigen::Vector3d(f == 0 ? -1.0 : 1.0, 0.0, 0.0);
    if (f == 0) extent_lo = lo - centroid, extent_hi = hi - centroid;
    std::vector<OrientedBox> collision = boxes;
    // The pad normally lies inside the finger boxes; if it does not, it must collide too.
    bool pad_inside = false;
    for (const OrientedBox& box : boxes) {
      bool inside = true;
      for (const Eigen::Vector3d& c : pads[f].Corners()) inside = inside && box.Contains(c, 1e-6);
      pad_inside = pad_inside || inside;
    }
    if (!pad_inside) collision.push_back(pads[f]);
    AddBoxes(collision, centroid, margin, &finger[f]);
    pad_in_finger[f] = pads[f];
    pad_in_finger[f].center -= centroid;
  }
  finger_mass = std::max(gripper.finger_mass, options.min_finger_mass);
  // A box of the finger's extent: the fingers only slide, so their inertia barely matters.
  const Eigen::Vector3d e = extent_hi - extent_lo;
  finger_inertia = btVector3(btScalar(finger_mass / 12.0 * (e.y() * e.y() + e.z() * e.z())),
                             btScalar(finger_mass / 12.0 * (e.x() * e.x() + e.z() * e.z())),
                             btScalar(finger_mass / 12.0 * (e.x() * e.x() + e.y() * e.y())));
  closing_speed = options.closing_speed > 0.0 ? options.closing_speed : gripper.finger_speed;
  travel = 0.5 * (gripper.max_opening - gripper.min_opening);
  closing_volume = MakeBox(gripper.closing_volume, margin);
}

GraspSimulator::GraspSimulator(const GripperModel& gripper, const GraspSimOptions& options)
    : impl_(std::make_unique<Impl>(gripper, options)) {}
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
  if (hulls.empty()) throw std::invalid_argument("SetObject: no convex hulls");
  for (const HullPoints& hull : hulls) {
    if (hull.size() < 4) throw std::invalid_argument("SetObject: a hull has fewer than 4 points");
  }
  if (!(props.volume > 0.0)) {
    throw std::invalid_argument("SetObject: the mesh volume is not positive (not watertight?)");
  }
  if (!(mass > 0.0) || !std::isfinite(mass)) throw std::invalid_argument("SetObject: mass must be > 0");
  if (!(friction >= 0.0) || !std::isfinite(friction)) {
    throw std::invalid_argument("SetObject: friction must be >= 0");
  }
  Impl& s = *impl_;
  // Bullet wants the body frame at the centre of mass along the principal axes.
  const Eigen::Matrix3d inertia = props.inertia_unit_density * (mass / props.volume);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(inertia);
  Eigen::Matrix3d axes = eigen.eigenvectors();
  if (axes.determinant() < 0.0) axes.col(2) = -axes.col(2);
  Eigen::Vector3d moments = eigen.eigenvalues();
  // A needle-thin object has a near-zero moment, which makes the solver unstable; floor it.
  moments = moments.cwiseMax(1e-3 * moments.maxCoeff()).cwiseMax(1e-12);
  s.T_obj_body = Eigen::Isometry3d::Identity();
  s.T_obj_body.linear() = axes;
  s.T_obj_body.translation() = props.centroid;
  s.object_inertia = ToBt(moments);
  s.object_mass = mass;
  s.object_friction = friction;

  s.object = ShapeSet();
  const Eigen::Isometry3d T_body_obj = s.T_obj_body.inverse();
  std::vector<btTransform> poses;
  for (const HullPoints& hull : hulls) {
    auto shape = std::make_unique<btConvexHullShape>();
    for (const Eigen::Vector3d& p : hull) shape->addPoint(ToBt(T_body_obj * p), false);
    shape->recalcLocalAabb();
    // A hull's margin is added outside its points, so it inflates the object: keep it small.
    shape->setMargin(btScalar(s.options.collision_margin));
    // Polyhedral features make Bullet clip faces against faces, giving a full contact patch per pad
    // instead of one GJK point per step; a single point lets the object spin about the grasp axis.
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

namespace {

// One trial's Bullet world. Built fresh for every trial (small pools make that a few µs), so no solver
// warm start, pair cache, broadphase tree or pool free list survives from one trial to the next.
struct TrialWorld {
  std::unique_ptr<btDefaultCollisionConfiguration> configuration;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btBroadphaseInterface> broadphase;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver;
  std::unique_ptr<btRigidBody> hand, object;
  std::array<std::unique_ptr<btRigidBody>, 2> fingers;
  std::array<std::unique_ptr<btSliderConstraint>, 2> sliders;
  std::unique_ptr<btDiscreteDynamicsWorld> world;

  TrialWorld() {
    btDefaultCollisionConstructionInfo info;
    info.m_defaultMaxPersistentManifoldPoolSize = 32;
    info.m_defaultMaxCollisionAlgorithmPoolSize = 32;
    configuration = std::make_unique<btDefaultCollisionConfiguration>(info);
    dispatcher = std::make_unique<btCollisionDispatcher>(configuration.get());
    broadphase = std::make_unique<btDbvtBroadphase>();
    solver = std::make_unique<btSequentialImpulseConstraintSolver>();
    world = std::make_unique<btDiscreteDynamicsWorld>(dispatcher.get(), broadphase.get(),
                                                      solver.get(), configuration.get());
    world->setGravity(btVector3(0, 0, 0));
    world->setSynchronizeAllMotionStates(false);
  }
  ~TrialWorld() {
    for (auto& slider : sliders) {
      if (slider) world->removeConstraint(slider.get());
    }
    for (btRigidBody* body : {hand.get(), object.get(), fingers[0].get(), fingers[1].get()}) {
      if (body) world->removeRigidBody(body);
    }
    world.reset();  // before the bodies, constraints and the rest it refers to
  }
  TrialWorld(const TrialWorld&) = delete;
  TrialWorld& operator=(const TrialWorld&) = delete;

  std::unique_ptr<btRigidBody> AddBody(btCollisionShape* shape,
                                       double mass,
                                       const btVector3& inertia,
                                       const btTransform& pose,
                                       double friction,
                                       int group,
                                       int mask,
                                       bool kinematic = false) {
    btRigidBody::btRigidBodyConstructionInfo info(btScalar(mass), nullptr, shape, inertia);
    info.m_startWorldTransform = pose;
    info.m_friction = btScalar(friction);
    info.m_restitution = 0;
    auto body = std::make_unique<btRigidBody>(info);
    // Before addRigidBody: the world files a body as static (and asleep, so it would never take a
    // velocity from its pose changes) when it is static at that moment.
    if (kinematic) {
      body->setCollisionFlags((body->getCollisionFlags() & ~btCollisionObject::CF_STATIC_OBJECT) |
                              btCollisionObject::CF_KINEMATIC_OBJECT);
    }
    body->setActivationState(DISABLE_DEACTIVATION);
    world->addRigidBody(body.get(), group, mask);
    return body;
  }
};

struct ContactCounter : btCollisionWorld::ContactResultCallback {
  int count = 0;
  btScalar addSingleResult(btManifoldPoint& point,
                           const btCollisionObjectWrapper*,
                           int,
                           int,
                           const btCollisionObjectWrapper*,
                           int,
                           int) override {
    if (point.getDistance() <= 0) ++count;
    return 0;
  }
};

}  // namespace

GraspTrialResult GraspSimulator::Impl::Run(const Eigen::Isometry3d& T_obj_grasp) const {
  const double dt = options.time_step;
  const double margin = options.collision_margin;
  GraspTrialResult result;

  // World frame = the grasp frame at the start, so every coordinate stays small (Bullet is float).
  TrialWorld w;
  w.world->getSolverInfo().m_numIterations = options.solver_iterations;
  const Eigen::Isometry3d T_world_body0 = T_obj_grasp.inverse() * T_obj_body;
  w.object = w.AddBody(object.root, object_mass, object_inertia, ToBt(T_world_body0),
                       object_friction, kObjectGroup, kGripperGroup);

  // The closing found nothing when the object does not reach into the pads' swept volume: skip the
  // whole closing (the most common failure of random grasps).
  {
    btCollisionObject probe;
    probe.setCollisionShape(closing_volume.get());
    Eigen::Isometry3d T_world_volume = Eigen::Isometry3d::Identity();
    T_world_volume.linear() = gripper.closing_volume.rotation;
    T_world_volume.translation() = gripper.closing_volume.center;
    probe.setWorldTransform(ToBt(T_world_volume));
    ContactCounter counter;
    w.world->contactPairTest(&probe, w.object.get(), counter);
    if (counter.count == 0) {
      result.reason = kLostWhileClosing;
      result.final_width = gripper.min_opening;
      return result;
    }
  }

  w.hand = w.AddBody(palm.root, 0.0, btVector3(0, 0, 0), btTransform::getIdentity(),
                     gripper.pad_friction, kGripperGroup, kObjectGroup, /*kinematic=*/true);
  for (int f = 0; f < 2; ++f) {
    Eigen::Isometry3d T_world_finger = Eigen::Isometry3d::Identity();
    T_world_finger.translation() = finger_origin_open[f];
    w.fingers[f] = w.AddBody(finger[f].root, finger_mass, finger_inertia, ToBt(T_world_finger),
                             gripper.pad_friction, kGripperGroup, kObjectGroup);
    w.fingers[f]->setSpinningFriction(btScalar(options.pad_spinning_friction));
    // Starting at the motor's speed skips the start-up transient, which would look like a stall.
    w.fingers[f]->setLinearVelocity(ToBt(closing_speed * closing_direction[f]));
    // The slider's x axis is the closing direction; the same rotation on both sides means no twist.
    Eigen::Isometry3d T_axis = Eigen::Isometry3d::Identity();
    if (f == 0) T_axis.linear() = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    Eigen::Isometry3d T_hand_slider = T_axis;
    T_hand_slider.translation() = finger_origin_open[f];
    w.sliders[f] = std::make_unique<btSliderConstraint>(*w.hand, *w.fingers[f], ToBt(T_hand_slider),
                                                        ToBt(T_axis), true);
    btSliderConstraint& slider = *w.sliders[f];
    slider.setLowerLinLimit(0);
    slider.setUpperLinLimit(btScalar(travel));
    slider.setLowerAngLimit(0);
    slider.setUpperAngLimit(0);
    slider.setPoweredLinMotor(true);
    slider.setTargetLinMotorVelocity(btScalar(closing_speed));
    slider.setMaxLinMotorForce(btScalar(gripper.finger_force));
    w.world->addConstraint(&slider, true);
  }

  // Per-step measurements.
  const double contact_distance = std::max(margin, 5e-4);
  const double pad_tolerance = margin + 5e-4;
  auto count_contacts = [&]() {
    ContactState state;
    btCollisionDispatcher& dispatcher = *w.dispatcher;
    for (int m = 0; m < dispatcher.getNumManifolds(); ++m) {
      const btPersistentManifold* manifold = dispatcher.getManifoldByIndexInternal(m);
      const bool object_is_1 = manifold->getBody1() == w.object.get();
      const btCollisionObject* other = object_is_1 ? manifold->getBody0() : manifold->getBody1();
      if (!object_is_1 && manifold->getBody0() != w.object.get()) continue;
      const int f = other == w.fingers[0].get() ? 0 : other == w.fingers[1].get() ? 1 : -1;
      if (f < 0) continue;
      for (int p = 0; p < manifold->getNumContacts(); ++p) {
        const btManifoldPoint& point = manifold->getContactPoint(p);
        if (point.getDistance() > contact_distance) continue;
        const btVector3& local = object_is_1 ? point.m_localPointA : point.m_localPointB;
        if (pad_in_finger[f].Contains(FromBt(local), pad_tolerance)) ++state.pad_points[f];
      }
    }
    return state;
  };
  auto hand_pose = [&]() { return FromBt(w.hand->getWorldTransform()); };
  auto object_in_hand = [&]() {
    return Eigen::Isometry3d(hand_pose().inverse() * FromBt(w.object->getWorldTransform()));
  };
  auto closed_by = [&](int f) {  // finger travel from fully open, m
    const Eigen::Vector3d p = hand_pose().inverse() * FromBt(w.fingers[f]->getWorldTransform().getOrigin());
    return (p - finger_origin_open[f]).dot(closing_direction[f]);
  };
  auto width = [&]() { return gripper.max_opening - closed_by(0) - closed_by(1); };
  auto relative_motion = [](const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                            double* linear, double* angular) {
    *linear = (b.translation() - a.translation()).norm();
    *angular = RotationAngle(a.linear().transpose() * b.linear());
  };
  auto step = [&](const Eigen::Isometry3d& T_world_hand_next) {
    // A kinematic body takes its velocity from the pose change over the step.
    w.hand->setWorldTransform(ToBt(T_world_hand_next));
    w.world->stepSimulation(btScalar(dt), 0, btScalar(dt));
    ++result.steps;
  };
  auto finish = [&](uint8_t reason, const ContactState& contacts) {
    result.reason = reason;
    result.held = reason == kHeld;
    result.final_width = width();
    result.contact_count = contacts.pad_points[0] + contacts.pad_points[1];
    return result;
  };

  // Closing: the motors push until both fingers stall (or close fully on nothing).
  const Eigen::Isometry3d start_in_hand = object_in_hand();
  const double close_time = options.close_time > 0.0 ? options.close_time
                                                       : 1.2 * travel / closing_speed;
  const int max_close_steps = std::max(1, static_cast<int>(std::ceil(close_time / dt)));
  const double stall_speed = options.stall_speed_fraction * closing_speed;
  const double nearly_closed = gripper.min_opening + std::max(options.min_width, 1e-4);
  std::array<double, 2> previous = {0.0, 0.0};
  int slow_steps = 0;
  ContactState contacts;
  bool lost = false;
  for (int i = 0; i < max_close_steps; ++i) {
    step(Eigen::Isometry3d::Identity());
    bool stalled = true;
    for (int f = 0; f < 2; ++f) {
      const double now = closed_by(f);
      stalled = stalled && std::abs(now - previous[f]) < stall_speed * dt;
      previous[f] = now;
    }
    slow_steps = stalled ? slow_steps + 1 : 0;
    if (width() <= nearly_closed ||
        (object_in_hand().translation() - start_in_hand.translation()).norm() >
            options.lost_distance) {
      lost = true;
      break;
    }
    if (slow_steps >= options.stall_steps) break;
  }
  for (int i = 0; i < options.settle_steps && !lost; ++i) step(Eigen::Isometry3d::Identity());
  contacts = count_contacts();
  const Eigen::Isometry3d closed_in_hand = object_in_hand();
  relative_motion(start_in_hand, closed_in_hand, &result.closing_linear, &result.closing_angular);
  if (lost || !contacts.both() || width() < options.min_width) {
    return finish(kLostWhileClosing, contacts);
  }

  // Shaking: translate forward/back along the approach and rotate ± about the pitch axis through the
  // TCP (at once, or one after the other, per shake_rotation_delay). The path is fixed in the world.
  const Eigen::Vector3d tcp(0.0, 0.0, gripper.tcp_depth);
  const int translate_steps = static_cast<int>(std::ceil(options.shake_period / dt));
  const int rotate_steps = static_cast<int>(std::ceil(options.shake_rotation_period / dt));
  const int rotate_delay = static_cast<int>(std::lround(options.shake_rotation_delay / dt));
  auto shake_pose = [&](int i) {
    const double u_translate = static_cast<double>(i) / translate_steps;
    const double u_rotate = static_cast<double>(i - rotate_delay) / rotate_steps;
    const double angle = options.shake_angle * ShakeProfile(u_rotate);
    Eigen::Isometry3d T_world_hand = Eigen::Isometry3d::Identity();
    T_world_hand.translate(Eigen::Vector3d(0, 0, options.shake_distance * ShakeProfile(u_translate)));
    T_world_hand.translate(tcp);
    T_world_hand.rotate(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitX()));
    T_world_hand.translate(-tcp);
    return T_world_hand;
  };
  const int shake_steps = std::max(translate_steps, rotate_delay + rotate_steps);
  int steps_without_contact = 0;
  int last_both = 0;  // shake steps since both pads last touched
  for (int i = 1; i <= shake_steps; ++i) {
    step(shake_pose(i));
    contacts = count_contacts();
    steps_without_contact = contacts.any() ? 0 : steps_without_contact + 1;
    last_both = contacts.both() ? 0 : last_both + 1;
    const Eigen::Isometry3d now_in_hand = object_in_hand();
    if (steps_without_contact >= options.lost_contact_steps || width() < options.min_width ||
        (now_in_hand.translation() - closed_in_hand.translation()).norm() > options.lost_distance) {
      lost = true;
      break;
    }
  }
  relative_motion(closed_in_hand, object_in_hand(), &result.shaking_linear, &result.shaking_angular);
  const bool held = !lost && width() >= options.min_width && last_both < options.held_contact_steps;
  return finish(held ? kHeld : kLostWhileShaking, contacts);
}

}  // namespace gf
