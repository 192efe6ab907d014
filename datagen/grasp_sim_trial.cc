// One grasp trial: a fresh Bullet world from the simulator's cached shapes, closing, shaking.
#include "datagen/grasp_sim_internal.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace gf::grasp_sim_internal {
namespace {

// Collision groups: gripper parts only collide with the object (the fingers pass through each other
// and the palm; the real mechanism never lets them touch).
constexpr int kGripperGroup = 1 << 6;
constexpr int kObjectGroup = 1 << 7;
// Error reduction of the finger rails per step. Bullet's default (0.2) lets a finger tilt visibly
// under a 70 N squeeze.
constexpr btScalar kRailErp = 0.8f;
// How far outside the pad's face outline (m) a contact still counts as a pad contact: a
// face-to-face patch is clipped to the finger box, which is usually a little wider than the pad.
constexpr double kPadFaceTolerance = 0.003;
// Where the fast-forwarded fingers stop short of the object (m), so that contact starts in
// simulation.
constexpr double kApproachGap = 0.0005;

// 0 → +1 → 0 → −1 → 0 over u ∈ [0, 1]: two raised-cosine bumps, at rest at both ends and in the
// middle, so the hand never jumps in velocity.
double ShakeProfile(double u) {
  if (u <= 0.0 || u >= 1.0) return 0.0;
  const double bump = 0.5 * (1.0 - std::cos(4.0 * kPi * u));
  return u < 0.5 ? bump : -bump;
}

void RelativeMotion(const Eigen::Isometry3d& a,
                    const Eigen::Isometry3d& b,
                    double* linear,
                    double* angular) {
  *linear = (b.translation() - a.translation()).norm();
  *angular = std::abs(Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle());
}

// The world of one trial. Built fresh each time (small pools make that a few µs), so no solver warm
// start, pair cache, broadphase tree or pool free list survives from one trial into the next.
struct TrialWorld {
  std::unique_ptr<btDefaultCollisionConfiguration> configuration;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btBroadphaseInterface> broadphase;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver;
  std::unique_ptr<btRigidBody> object, hand;
  std::array<std::unique_ptr<btRigidBody>, 2> fingers;
  std::array<std::unique_ptr<btSliderConstraint>, 2> rails;
  std::unique_ptr<btDiscreteDynamicsWorld> world;  // last: destroyed first

  TrialWorld() {
    btDefaultCollisionConstructionInfo info;
    // 4 bodies: the default pools of 4096 cost 200 µs to build, these 8 µs.
    info.m_defaultMaxPersistentManifoldPoolSize = 32;
    info.m_defaultMaxCollisionAlgorithmPoolSize = 32;
    configuration = std::make_unique<btDefaultCollisionConfiguration>(info);
    dispatcher = std::make_unique<btCollisionDispatcher>(configuration.get());
    broadphase = std::make_unique<btDbvtBroadphase>();
    solver = std::make_unique<btSequentialImpulseConstraintSolver>();
    world = std::make_unique<btDiscreteDynamicsWorld>(
        dispatcher.get(), broadphase.get(), solver.get(), configuration.get());
    world->setGravity(btVector3(0, 0, 0));
    world->setSynchronizeAllMotionStates(false);
  }
  ~TrialWorld() {
    for (auto& rail : rails) {
      if (rail) world->removeConstraint(rail.get());
    }
    for (btRigidBody* body : {object.get(), hand.get(), fingers[0].get(), fingers[1].get()}) {
      if (body) world->removeRigidBody(body);
    }
  }
  TrialWorld(const TrialWorld&) = delete;
  TrialWorld& operator=(const TrialWorld&) = delete;

  std::unique_ptr<btRigidBody> AddBody(btCollisionShape* shape,
                                       double mass,
                                       const Eigen::Vector3d& inertia,  // kg·m²
                                       const Eigen::Isometry3d& T_world_body,
                                       double friction,
                                       int group,
                                       int mask,
                                       bool kinematic) {
    btRigidBody::btRigidBodyConstructionInfo info(
        btScalar(mass), nullptr, shape, ToBtVector(inertia, kScale * kScale));
    info.m_startWorldTransform = ToBt(T_world_body);
    info.m_friction = btScalar(friction);
    info.m_restitution = 0;
    auto body = std::make_unique<btRigidBody>(info);
    // Before addRigidBody: a body that is static when added is filed as static and put to sleep,
    // and a sleeping body never takes a velocity from its pose changes.
    if (kinematic) {
      body->setCollisionFlags((body->getCollisionFlags() & ~btCollisionObject::CF_STATIC_OBJECT) |
                              btCollisionObject::CF_KINEMATIC_OBJECT);
    }
    body->setActivationState(DISABLE_DEACTIVATION);
    world->addRigidBody(body.get(), group, mask);
    return body;
  }
};

struct ContactState {
  std::array<int, 2> pad_points = {0, 0};
  bool both() const { return pad_points[0] > 0 && pad_points[1] > 0; }
  bool any() const { return pad_points[0] > 0 || pad_points[1] > 0; }
};

struct OverlapCounter : btCollisionWorld::ContactResultCallback {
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

GraspTrialResult SimulatorImpl::Run(const Eigen::Isometry3d& T_obj_grasp) const {
  const double dt = options.time_step;
  const double margin = options.collision_margin;
  GraspTrialResult result;

  // World frame = the grasp frame at the start, so coordinates stay small (Bullet is float).
  TrialWorld w;
  w.world->getSolverInfo().m_numIterations = options.solver_iterations;
  // Bullet's default constrains friction only along the current sliding direction of each contact
  // point, so a held object creeps sideways: with it a box slipped 3 cm and turned 40° in the shake
  // that it now survives with < 1 mm and < 1°.
  w.world->getSolverInfo().m_solverMode |= SOLVER_USE_2_FRICTION_DIRECTIONS;
  w.object = w.AddBody(object.root,
                       object_mass,
                       object_inertia,
                       T_obj_grasp.inverse() * T_obj_body,
                       object_friction,
                       kObjectGroup,
                       kGripperGroup,
                       false);

  // Nothing reaches into the pads' swept volume: the closing can find nothing (the commonest
  // failure of random grasps), so skip it.
  {
    btCollisionObject probe;
    probe.setCollisionShape(closing_volume.get());
    Eigen::Isometry3d T_world_volume = Eigen::Isometry3d::Identity();
    T_world_volume.linear() = gripper.closing_volume.rotation;
    T_world_volume.translation() = gripper.closing_volume.center;
    probe.setWorldTransform(ToBt(T_world_volume));
    OverlapCounter overlap;
    w.world->contactPairTest(&probe, w.object.get(), overlap);
    if (overlap.count == 0) {
      result.reason = kLostWhileClosing;
      result.final_width = gripper.min_opening;
      return result;
    }
  }

  // Fast-forward through free space: with the object at rest and no gravity, geared fingers just
  // slide at the closing speed until something is near. Sweep every finger box from open to closed,
  // and start both fingers (equally, as the gear would) kApproachGap short of the first hit. For a
  // 4 cm object this skips ~45 of ~50 closing steps; with no hit at all, nothing is between the
  // fingers.
  double free_travel = travel;
  for (int f = 0; f < 2; ++f) {
    for (size_t c = 0; c < finger[f].children.size(); ++c) {
      Eigen::Isometry3d T_world_finger = Eigen::Isometry3d::Identity();
      T_world_finger.translation() = finger_origin_open[f];
      const btTransform from = ToBt(T_world_finger) * finger[f].poses[c];
      btTransform to = from;
      to.setOrigin(from.getOrigin() + ToBtLength(travel * closing_direction[f]));
      btCollisionWorld::ClosestConvexResultCallback sweep(from.getOrigin(), to.getOrigin());
      sweep.m_collisionFilterGroup = kGripperGroup;
      sweep.m_collisionFilterMask = kObjectGroup;
      w.world->convexSweepTest(finger[f].children[c].get(), from, to, sweep);
      if (sweep.hasHit()) free_travel = std::min(free_travel, sweep.m_closestHitFraction * travel);
    }
  }
  if (free_travel >= travel) {
    result.reason = kLostWhileClosing;
    result.final_width = gripper.min_opening;
    return result;
  }
  const double skipped = std::max(0.0, free_travel - kApproachGap - 2.0 * margin);

  w.hand = w.AddBody(palm.root,
                     0.0,
                     Eigen::Vector3d::Zero(),
                     Eigen::Isometry3d::Identity(),
                     gripper.pad_friction,
                     kGripperGroup,
                     kObjectGroup,
                     true);
  for (int f = 0; f < 2; ++f) {
    Eigen::Isometry3d T_world_finger = Eigen::Isometry3d::Identity();
    T_world_finger.translation() = finger_origin_open[f] + skipped * closing_direction[f];
    w.fingers[f] = w.AddBody(finger[f].root,
                             finger_mass,
                             Eigen::Vector3d::Constant(finger_inertia),
                             T_world_finger,
                             gripper.pad_friction,
                             kGripperGroup,
                             kObjectGroup,
                             false);
    w.fingers[f]->setSpinningFriction(btScalar(options.pad_spinning_friction * kScale));
    // Bullet adds the torsional friction row only to contacts with a positive rolling friction, so
    // without this the spinning coefficient would be ignored; 1e-9 resists rolling by nothing
    // measurable.
    if (options.pad_spinning_friction > 0.0) w.fingers[f]->setRollingFriction(btScalar(1e-9));
    // Friction anchors hold a sticking contact at its first position instead of letting it creep.
    w.fingers[f]->setCollisionFlags(w.fingers[f]->getCollisionFlags() |
                                    btCollisionObject::CF_HAS_FRICTION_ANCHOR);
    // Starting at the motor's speed skips a start-up transient that would look like a stall.
    w.fingers[f]->setLinearVelocity(ToBtLength(closing_speed * closing_direction[f]));
    // The rail's x axis is the closing direction; the same rotation on both sides means no twist.
    Eigen::Isometry3d T_axis = Eigen::Isometry3d::Identity();
    if (f == 0)
      T_axis.linear() = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    Eigen::Isometry3d T_hand_rail = T_axis;
    T_hand_rail.translation() = finger_origin_open[f];
    w.rails[f] = std::make_unique<btSliderConstraint>(
        *w.hand, *w.fingers[f], ToBt(T_hand_rail), ToBt(T_axis), true);
    btSliderConstraint& rail = *w.rails[f];
    rail.setLowerLinLimit(0);
    rail.setUpperLinLimit(btScalar(travel * kScale));
    rail.setLowerAngLimit(0);
    rail.setUpperAngLimit(0);
    rail.setPoweredLinMotor(true);
    rail.setTargetLinMotorVelocity(btScalar(closing_speed * kScale));
    rail.setMaxLinMotorForce(btScalar(gripper.finger_force * kScale));
    for (int axis = 0; axis < 6; ++axis) rail.setParam(BT_CONSTRAINT_STOP_ERP, kRailErp, axis);
    w.world->addConstraint(&rail, true);
  }

  // Measurements, all in metres in the hand frame.
  auto hand_pose = [&]() { return FromBt(w.hand->getWorldTransform()); };
  auto object_in_hand = [&]() {
    return Eigen::Isometry3d(hand_pose().inverse() * FromBt(w.object->getWorldTransform()));
  };
  auto closed_by = [&](int f) {  // finger travel from fully open
    const Eigen::Vector3d p =
        hand_pose().inverse() * FromBtLength(w.fingers[f]->getWorldTransform().getOrigin());
    return (p - finger_origin_open[f]).dot(closing_direction[f]);
  };
  auto width = [&]() { return gripper.max_opening - closed_by(0) - closed_by(1); };
  // A contact is on a pad when it lies on the pad's inner face (within the margins) and inside the
  // face's outline grown by kPadFaceTolerance.
  const double contact_distance = std::max(margin, 5e-4);
  const Eigen::Vector3d pad_tolerance(margin + 1e-3, kPadFaceTolerance, kPadFaceTolerance);
  auto count_contacts = [&]() {
    ContactState state;
    for (int m = 0; m < w.dispatcher->getNumManifolds(); ++m) {
      const btPersistentManifold* manifold = w.dispatcher->getManifoldByIndexInternal(m);
      const bool object_is_1 = manifold->getBody1() == w.object.get();
      if (!object_is_1 && manifold->getBody0() != w.object.get()) continue;
      const btCollisionObject* other = object_is_1 ? manifold->getBody0() : manifold->getBody1();
      const int f = other == w.fingers[0].get() ? 0 : other == w.fingers[1].get() ? 1 : -1;
      if (f < 0) continue;
      const OrientedBox& pad = pad_in_finger[f];
      for (int p = 0; p < manifold->getNumContacts(); ++p) {
        const btManifoldPoint& point = manifold->getContactPoint(p);
        if (point.getDistance() > contact_distance * kScale) continue;
        const Eigen::Vector3d local =
            FromBtLength(object_is_1 ? point.m_localPointA : point.m_localPointB);
        const Eigen::Vector3d offset = pad.rotation.transpose() * (local - pad.center);
        if ((offset.cwiseAbs().array() <= 0.5 * pad.size.array() + pad_tolerance.array()).all()) {
          ++state.pad_points[f];
        }
      }
    }
    return state;
  };

  // The fingers' mimic gear, emulated: both motors push with finger_force, shifted by a critically
  // damped spring on the fingers' asymmetry. With both motors saturated against the object the
  // squeeze forces cancel and would leave the object and both fingers free to drift sideways
  // together. 10 Hz for the chain it moves (two fingers and the object), slower if the step is so
  // long that the explicit spring would be unstable.
  const double chain_mass = 2.0 * finger_mass + object_mass;
  const double omega = std::min(2.0 * kPi * 10.0, 0.3 / dt);
  const double centring_k = chain_mass * omega * omega;
  const double centring_c = 2.0 * chain_mass * omega;
  double previous_asymmetry = 0.0;
  auto drive = [&]() {
    const double asymmetry = 0.5 * (closed_by(0) - closed_by(1));
    const double shift =
        centring_k * asymmetry + centring_c * (asymmetry - previous_asymmetry) / dt;
    previous_asymmetry = asymmetry;
    const double force = gripper.finger_force;
    w.rails[0]->setMaxLinMotorForce(btScalar(std::clamp(force - shift, 0.0, 2.0 * force) * kScale));
    w.rails[1]->setMaxLinMotorForce(btScalar(std::clamp(force + shift, 0.0, 2.0 * force) * kScale));
  };
  auto step = [&](const Eigen::Isometry3d& T_world_hand_next) {
    drive();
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

  // Closing: the motors push until the opening stops shrinking, or the fingers close on nothing.
  const Eigen::Isometry3d start_in_hand = object_in_hand();
  const double close_time =
      options.close_time > 0.0 ? options.close_time : 1.2 * travel / closing_speed;
  const int max_close_steps = std::max(1, static_cast<int>(std::ceil(close_time / dt)));
  // Stalled: the opening shrank by less than 2 × stall_speed over the last stall_time. The
  // opening's rate, not each finger's (a centring pair may still slide sideways together), and over
  // a window, because a squeezed contact jitters by a few 0.1 mm from step to step.
  auto steps_of = [&](double seconds) {
    return std::max(1, static_cast<int>(std::lround(seconds / dt)));
  };
  const int stall_steps = steps_of(options.stall_time);
  const double stall_window = 2.0 * options.stall_speed_fraction * closing_speed * dt * stall_steps;
  const double nearly_closed = gripper.min_opening + std::max(options.min_width, 1e-4);
  std::vector<double> widths = {width()};
  bool lost = false;
  for (int i = 0; i < max_close_steps; ++i) {
    step(Eigen::Isometry3d::Identity());
    widths.push_back(width());
    if (widths.back() <= nearly_closed ||
        (object_in_hand().translation() - start_in_hand.translation()).norm() >
            options.lost_distance) {
      lost = true;
      break;
    }
    const size_t n = widths.size();
    if (n > static_cast<size_t>(stall_steps) &&
        widths[n - 1 - stall_steps] - widths[n - 1] < stall_window) {
      break;
    }
  }
  const int settle_steps = options.settle_time > 0.0 ? steps_of(options.settle_time) : 0;
  for (int i = 0; i < settle_steps && !lost; ++i) step(Eigen::Isometry3d::Identity());
  ContactState contacts = count_contacts();
  const Eigen::Isometry3d closed_in_hand = object_in_hand();
  RelativeMotion(start_in_hand, closed_in_hand, &result.closing_linear, &result.closing_angular);
  if (lost || !contacts.both() || width() < options.min_width) {
    return finish(kLostWhileClosing, contacts);
  }

  // Shaking: forward/back along the approach and ± about the pitch axis through the TCP (together,
  // or one after the other, per shake_rotation_delay), on a path fixed in the world.
  const Eigen::Vector3d tcp(0.0, 0.0, gripper.tcp_depth);
  const int translate_steps = static_cast<int>(std::ceil(options.shake_period / dt));
  const int rotate_steps = static_cast<int>(std::ceil(options.shake_rotation_period / dt));
  const int rotate_delay = static_cast<int>(std::lround(options.shake_rotation_delay / dt));
  auto shake_pose = [&](int i) {
    const double offset = options.shake_distance * ShakeProfile(double(i) / translate_steps);
    const double angle =
        options.shake_angle * ShakeProfile(double(i - rotate_delay) / rotate_steps);
    Eigen::Isometry3d T_world_hand = Eigen::Isometry3d::Identity();
    T_world_hand.translate(Eigen::Vector3d(0.0, 0.0, offset) + tcp);
    T_world_hand.rotate(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitX()));
    T_world_hand.translate(-tcp);
    return T_world_hand;
  };
  const int shake_steps = std::max(translate_steps, rotate_delay + rotate_steps);
  const int lost_contact_steps = steps_of(options.lost_contact_time);
  const int held_contact_steps = steps_of(options.held_contact_time);
  int without_contact = 0;  // steps since any pad touched
  int without_both = 0;     // steps since both pads touched
  for (int i = 1; i <= shake_steps; ++i) {
    step(shake_pose(i));
    contacts = count_contacts();
    without_contact = contacts.any() ? 0 : without_contact + 1;
    without_both = contacts.both() ? 0 : without_both + 1;
    if (without_contact >= lost_contact_steps || width() < options.min_width ||
        (object_in_hand().translation() - closed_in_hand.translation()).norm() >
            options.lost_distance) {
      lost = true;
      break;
    }
  }
  RelativeMotion(closed_in_hand, object_in_hand(), &result.shaking_linear, &result.shaking_angular);
  const bool held = !lost && width() >= options.min_width && without_both < held_contact_steps;
  return finish(held ? kHeld : kLostWhileShaking, contacts);
}

}  // namespace gf::grasp_sim_internal
