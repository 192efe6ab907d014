// One grasp trial: a fresh Bullet world from the simulator's cached shapes, closing, shaking.
#include "datagen/grasp_sim_internal.h"

#include <algorithm>
#include <cmath>
#include <optional>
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

double CloseTimeStep(const GraspSimOptions& options) {
  return options.close_time_step > 0.0 ? options.close_time_step : options.time_step;
}

// One trial under way: its world, the result it fills in, and the measurements and the stepping
// that all phases share. Measurements are all in metres in the hand frame.
struct Trial {
  const SimulatorImpl& sim;
  double dt;  // s, of the phase under way
  TrialWorld w;
  GraspTrialResult result;
  // The fingers' mimic gear, emulated: both motors push with finger_force, shifted by a critically
  // damped spring on the fingers' asymmetry. With both motors saturated against the object the
  // squeeze forces cancel and would leave the object and both fingers free to drift sideways
  // together.
  double centring_k = 0.0;
  double centring_c = 0.0;
  double previous_asymmetry = 0.0;  // m, at the last step

  explicit Trial(const SimulatorImpl& simulator)
      : sim(simulator), dt(CloseTimeStep(simulator.options)) {
    // 10 Hz for the chain the spring moves (two fingers and the object), slower if the step is so
    // long that the explicit spring would be unstable.
    const double chain_mass = 2.0 * sim.finger_mass + sim.object_mass;
    const double longest_step = std::max(dt, sim.options.time_step);
    const double omega = std::min(2.0 * kPi * 10.0, 0.3 / longest_step);
    centring_k = chain_mass * omega * omega;
    centring_c = 2.0 * chain_mass * omega;
  }

  // T_world_hand.
  Eigen::Isometry3d HandPose() const { return FromBt(w.hand->getWorldTransform()); }
  // T_hand_obj.
  Eigen::Isometry3d ObjectInHand() const {
    return Eigen::Isometry3d(HandPose().inverse() * FromBt(w.object->getWorldTransform()));
  }
  double ClosedBy(int f) const {  // finger travel from fully open
    const Eigen::Vector3d p =
        HandPose().inverse() * FromBtLength(w.fingers[f]->getWorldTransform().getOrigin());
    return (p - sim.finger_origin_open[f]).dot(sim.closing_direction[f]);
  }
  double Width() const { return sim.gripper.max_opening - ClosedBy(0) - ClosedBy(1); }
  int StepsOf(double seconds) const {
    return std::max(1, static_cast<int>(std::lround(seconds / dt)));
  }

  // A contact is on a pad when it lies on the pad's inner face (within the margins) and inside the
  // face's outline grown by kPadFaceTolerance.
  ContactState CountContacts() const {
    const double margin = sim.options.collision_margin;
    const double contact_distance = std::max(margin, 5e-4);
    const Eigen::Vector3d pad_tolerance(margin + 1e-3, kPadFaceTolerance, kPadFaceTolerance);
    ContactState state;
    for (int m = 0; m < w.dispatcher->getNumManifolds(); ++m) {
      const btPersistentManifold* manifold = w.dispatcher->getManifoldByIndexInternal(m);
      const bool object_is_1 = manifold->getBody1() == w.object.get();
      if (!object_is_1 && manifold->getBody0() != w.object.get()) continue;
      const btCollisionObject* other = object_is_1 ? manifold->getBody0() : manifold->getBody1();
      const int f = other == w.fingers[0].get() ? 0 : other == w.fingers[1].get() ? 1 : -1;
      if (f < 0) continue;
      const OrientedBox& pad = sim.pad_in_finger[f];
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
  }

  // The gear spring's shift of the two motor forces for the coming step.
  void Drive() {
    const double asymmetry = 0.5 * (ClosedBy(0) - ClosedBy(1));
    const double shift =
        centring_k * asymmetry + centring_c * (asymmetry - previous_asymmetry) / dt;
    previous_asymmetry = asymmetry;
    const double force = sim.gripper.finger_force;
    w.rails[0]->setMaxLinMotorForce(btScalar(std::clamp(force - shift, 0.0, 2.0 * force) * kScale));
    w.rails[1]->setMaxLinMotorForce(btScalar(std::clamp(force + shift, 0.0, 2.0 * force) * kScale));
  }
  void Step(const Eigen::Isometry3d& T_world_hand_next) {
    Drive();
    // A kinematic body takes its velocity from the pose change over the step.
    w.hand->setWorldTransform(ToBt(T_world_hand_next));
    w.world->stepSimulation(btScalar(dt), 0, btScalar(dt));
    ++result.steps;
  }

  // The result of a trial that ends before the gripper is built: nothing to close on.
  GraspTrialResult Missed() {
    result.reason = kLostWhileClosing;
    result.final_width = sim.gripper.min_opening;
    return result;
  }
  GraspTrialResult Finish(uint8_t reason, const ContactState& contacts) {
    result.reason = reason;
    result.held = reason == kHeld;
    result.final_width = Width();
    result.contact_count = contacts.pad_points[0] + contacts.pad_points[1];
    return result;
  }
};

// World set-up: the solver settings and the object, at rest where the grasp frame sees it. World
// frame = the grasp frame at the start, so coordinates stay small (Bullet is float).
void AddObject(Trial* trial, const Eigen::Isometry3d& T_obj_grasp) {
  const SimulatorImpl& sim = trial->sim;
  TrialWorld& w = trial->w;
  w.world->getSolverInfo().m_numIterations = sim.options.solver_iterations;
  // Bullet sums the squared velocity changes of the rows, in its units (kScale per metre).
  const double tolerance = sim.options.solver_tolerance * kScale;
  w.world->getSolverInfo().m_leastSquaresResidualThreshold = btScalar(tolerance * tolerance);
  // Bullet's default constrains friction only along the current sliding direction of each contact
  // point, so a held object creeps sideways: with it a box slipped 3 cm and turned 40° in the shake
  // that it now survives with < 1 mm and < 1°.
  w.world->getSolverInfo().m_solverMode |= SOLVER_USE_2_FRICTION_DIRECTIONS;
  w.object = w.AddBody(sim.object.root,
                       sim.object_mass,
                       sim.object_inertia,
                       T_obj_grasp.inverse() * sim.T_obj_body,
                       sim.object_friction,
                       kObjectGroup,
                       kGripperGroup,
                       false);
}

// Whether anything reaches into the pads' swept volume. When nothing does, the closing can find
// nothing (the commonest failure of random grasps), so it is skipped.
bool ObjectInClosingVolume(const Trial& trial) {
  const SimulatorImpl& sim = trial.sim;
  btCollisionObject probe;
  probe.setCollisionShape(sim.closing_volume.get());
  Eigen::Isometry3d T_world_volume = Eigen::Isometry3d::Identity();
  T_world_volume.linear() = sim.gripper.closing_volume.rotation;
  T_world_volume.translation() = sim.gripper.closing_volume.center;
  probe.setWorldTransform(ToBt(T_world_volume));
  OverlapCounter overlap;
  trial.w.world->contactPairTest(&probe, trial.w.object.get(), overlap);
  return overlap.count > 0;
}

// Fast-forward through free space: with the object at rest and no gravity, geared fingers just
// slide at the closing speed until something is near. Sweep every finger box from open to closed,
// and start both fingers (equally, as the gear would) kApproachGap short of the first hit. For a
// 4 cm object this skips ~45 of ~50 closing steps; with no hit at all, nothing is between the
// fingers. Returns the skipped travel per finger (m), or nothing when there is no hit.
std::optional<double> FastForward(const Trial& trial) {
  const SimulatorImpl& sim = trial.sim;
  const double travel = sim.travel;
  double free_travel = travel;
  for (int f = 0; f < 2; ++f) {
    for (size_t c = 0; c < sim.finger[f].children.size(); ++c) {
      Eigen::Isometry3d T_world_finger = Eigen::Isometry3d::Identity();
      T_world_finger.translation() = sim.finger_origin_open[f];
      const btTransform from = ToBt(T_world_finger) * sim.finger[f].poses[c];
      btTransform to = from;
      to.setOrigin(from.getOrigin() + ToBtLength(travel * sim.closing_direction[f]));
      btCollisionWorld::ClosestConvexResultCallback sweep(from.getOrigin(), to.getOrigin());
      sweep.m_collisionFilterGroup = kGripperGroup;
      sweep.m_collisionFilterMask = kObjectGroup;
      trial.w.world->convexSweepTest(sim.finger[f].children[c].get(), from, to, sweep);
      if (sweep.hasHit()) free_travel = std::min(free_travel, sweep.m_closestHitFraction * travel);
    }
  }
  if (free_travel >= travel) return std::nullopt;
  return std::max(0.0, free_travel - kApproachGap - 2.0 * sim.options.collision_margin);
}

// Gripper set-up: the kinematic hand at the world origin and the two fingers on their motorised
// rails, `skipped` (m) closed already and moving at the motor's speed.
void AddGripper(Trial* trial, double skipped) {
  const SimulatorImpl& sim = trial->sim;
  TrialWorld& w = trial->w;
  w.hand = w.AddBody(sim.palm.root,
                     0.0,
                     Eigen::Vector3d::Zero(),
                     Eigen::Isometry3d::Identity(),
                     sim.gripper.pad_friction,
                     kGripperGroup,
                     kObjectGroup,
                     true);
  for (int f = 0; f < 2; ++f) {
    Eigen::Isometry3d T_world_finger = Eigen::Isometry3d::Identity();
    T_world_finger.translation() = sim.finger_origin_open[f] + skipped * sim.closing_direction[f];
    w.fingers[f] = w.AddBody(sim.finger[f].root,
                             sim.finger_mass,
                             Eigen::Vector3d::Constant(sim.finger_inertia),
                             T_world_finger,
                             sim.gripper.pad_friction,
                             kGripperGroup,
                             kObjectGroup,
                             false);
    w.fingers[f]->setSpinningFriction(btScalar(sim.options.pad_spinning_friction * kScale));
    // Bullet adds the torsional friction row only to contacts with a positive rolling friction, so
    // without this the spinning coefficient would be ignored; 1e-9 resists rolling by nothing
    // measurable.
    if (sim.options.pad_spinning_friction > 0.0) w.fingers[f]->setRollingFriction(btScalar(1e-9));
    // Friction anchors hold a sticking contact at its first position instead of letting it creep.
    w.fingers[f]->setCollisionFlags(w.fingers[f]->getCollisionFlags() |
                                    btCollisionObject::CF_HAS_FRICTION_ANCHOR);
    // Starting at the motor's speed skips a start-up transient that would look like a stall.
    w.fingers[f]->setLinearVelocity(ToBtLength(sim.closing_speed * sim.closing_direction[f]));
    // The rail's x axis is the closing direction; the same rotation on both sides means no twist.
    Eigen::Isometry3d T_axis = Eigen::Isometry3d::Identity();
    if (f == 0)
      T_axis.linear() = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    Eigen::Isometry3d T_hand_rail = T_axis;
    T_hand_rail.translation() = sim.finger_origin_open[f];
    w.rails[f] = std::make_unique<btSliderConstraint>(
        *w.hand, *w.fingers[f], ToBt(T_hand_rail), ToBt(T_axis), true);
    btSliderConstraint& rail = *w.rails[f];
    rail.setLowerLinLimit(0);
    rail.setUpperLinLimit(btScalar(sim.travel * kScale));
    rail.setLowerAngLimit(0);
    rail.setUpperAngLimit(0);
    rail.setPoweredLinMotor(true);
    rail.setTargetLinMotorVelocity(btScalar(sim.closing_speed * kScale));
    rail.setMaxLinMotorForce(btScalar(sim.gripper.finger_force * kScale));
    for (int axis = 0; axis < 6; ++axis) rail.setParam(BT_CONSTRAINT_STOP_ERP, kRailErp, axis);
    w.world->addConstraint(&rail, true);
  }
}

// Closing: the motors push until the opening stops shrinking, or the fingers close on nothing.
// Returns whether the object was lost (fingers nearly closed, or the object pushed away by more
// than lost_distance from T_hand_obj_start).
bool Close(Trial* trial, const Eigen::Isometry3d& T_hand_obj_start) {
  const SimulatorImpl& sim = trial->sim;
  const GraspSimOptions& options = sim.options;
  const double dt = trial->dt;
  const double close_time =
      options.close_time > 0.0 ? options.close_time : 1.2 * sim.travel / sim.closing_speed;
  const int max_close_steps = std::max(1, static_cast<int>(std::ceil(close_time / dt)));
  // Stalled: the opening shrank by less than 2 × stall_speed over the last stall_time. The
  // opening's rate, not each finger's (a centring pair may still slide sideways together), and over
  // a window, because a squeezed contact jitters by a few 0.1 mm from step to step.
  const int stall_steps = trial->StepsOf(options.stall_time);
  const double stall_window =
      2.0 * options.stall_speed_fraction * sim.closing_speed * dt * stall_steps;
  const double nearly_closed = sim.gripper.min_opening + std::max(options.min_width, 1e-4);
  std::vector<double> widths = {trial->Width()};
  for (int i = 0; i < max_close_steps; ++i) {
    trial->Step(Eigen::Isometry3d::Identity());
    widths.push_back(trial->Width());
    if (widths.back() <= nearly_closed ||
        (trial->ObjectInHand().translation() - T_hand_obj_start.translation()).norm() >
            options.lost_distance) {
      return true;
    }
    const size_t n = widths.size();
    if (n > static_cast<size_t>(stall_steps) &&
        widths[n - 1 - stall_steps] - widths[n - 1] < stall_window) {
      break;
    }
  }
  return false;
}

// Squeezing after the stall: settle_time more steps with the motors still pushing, before the hand
// moves.
void Settle(Trial* trial) {
  const double settle_time = trial->sim.options.settle_time;
  const int settle_steps = settle_time > 0.0 ? trial->StepsOf(settle_time) : 0;
  for (int i = 0; i < settle_steps; ++i) trial->Step(Eigen::Isometry3d::Identity());
}

// What the shaking leaves for the verdict.
struct ShakeOutcome {
  bool lost = false;
  int without_both = 0;   // steps since both pads touched, at the end
  ContactState contacts;  // at the end
};

// Shaking: forward/back along the approach and ± about the pitch axis through the TCP (together,
// or one after the other, per shake_rotation_delay), on a path fixed in the world. Lost when no pad
// touches for lost_contact_time, the opening drops below min_width or the object moves by more than
// lost_distance from T_hand_obj_closed. `contacts_closed` are the contacts at the end of closing.
ShakeOutcome Shake(Trial* trial,
                   const Eigen::Isometry3d& T_hand_obj_closed,
                   const ContactState& contacts_closed) {
  const SimulatorImpl& sim = trial->sim;
  const GraspSimOptions& options = sim.options;
  const double dt = trial->dt;
  const Eigen::Vector3d tcp(0.0, 0.0, sim.gripper.tcp_depth);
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
  const int lost_contact_steps = trial->StepsOf(options.lost_contact_time);
  ShakeOutcome outcome;
  outcome.contacts = contacts_closed;
  int without_contact = 0;  // steps since any pad touched
  for (int i = 1; i <= shake_steps; ++i) {
    trial->Step(shake_pose(i));
    outcome.contacts = trial->CountContacts();
    without_contact = outcome.contacts.any() ? 0 : without_contact + 1;
    outcome.without_both = outcome.contacts.both() ? 0 : outcome.without_both + 1;
    if (without_contact >= lost_contact_steps || trial->Width() < options.min_width ||
        (trial->ObjectInHand().translation() - T_hand_obj_closed.translation()).norm() >
            options.lost_distance) {
      outcome.lost = true;
      break;
    }
  }
  return outcome;
}

}  // namespace

GraspTrialResult SimulatorImpl::Run(const Eigen::Isometry3d& T_obj_grasp) const {
  Trial trial(*this);
  GraspTrialResult& result = trial.result;
  // Set up the world, stop early when there is nothing to close on, add the gripper fast-forwarded.
  AddObject(&trial, T_obj_grasp);
  if (!ObjectInClosingVolume(trial)) return trial.Missed();
  const std::optional<double> skipped = FastForward(trial);
  if (!skipped) return trial.Missed();
  AddGripper(&trial, *skipped);

  // Close, let the squeeze settle, and measure what the closing did to the object.
  const Eigen::Isometry3d T_hand_obj_start = trial.ObjectInHand();
  const bool lost = Close(&trial, T_hand_obj_start);
  if (!lost) Settle(&trial);
  const ContactState contacts = trial.CountContacts();
  const Eigen::Isometry3d T_hand_obj_closed = trial.ObjectInHand();
  RelativeMotion(
      T_hand_obj_start, T_hand_obj_closed, &result.closing_linear, &result.closing_angular);
  if (lost || !contacts.both() || trial.Width() < options.min_width) {
    return trial.Finish(kLostWhileClosing, contacts);
  }

  // Shake, and measure what the shaking did. Held: not lost, the opening still above min_width, and
  // both pads touched the object during the last held_contact_time.
  trial.dt = options.time_step;
  const ShakeOutcome shaken = Shake(&trial, T_hand_obj_closed, contacts);
  RelativeMotion(
      T_hand_obj_closed, trial.ObjectInHand(), &result.shaking_linear, &result.shaking_angular);
  const bool held = !shaken.lost && trial.Width() >= options.min_width &&
                    shaken.without_both < trial.StepsOf(options.held_contact_time);
  return trial.Finish(held ? kHeld : kLostWhileShaking, shaken.contacts);
}

}  // namespace gf::grasp_sim_internal
