#include "evaluate/execution_judge.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/options.h"
#include "core/rng.h"
#include "core/transform.h"
#include "evaluate/urdf_arm.h"

#include <Eigen/Geometry>
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/halfspace.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/frames.hpp>
#include <kdl/jntarray.hpp>

#include <cmath>

namespace gf {
namespace {

// Fixed IK starts before the random ones: the Panda's "ready" shape with the first joint turned
// toward the target, elbow and wrist variants of it (a numerical solver finds the solution nearest
// its start, so differently shaped starts find differently shaped arms).
std::vector<Eigen::VectorXd> FixedSeeds(double yaw_to_target, int joints) {
  const double shapes[6][7] = {{0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785},
                               {0.0, -0.3, 0.0, -1.8, 0.0, 1.5, 0.785},
                               {0.0, 0.3, 0.0, -2.0, 0.0, 2.4, 0.785},
                               {0.0, -0.785, 0.0, -2.356, 0.0, 1.571, -0.785},
                               {0.0, 0.2, 0.0, -1.2, 0.0, 1.4, 2.356},
                               {0.0, -0.5, 0.0, -2.8, 0.0, 2.8, -2.356}};
  std::vector<Eigen::VectorXd> seeds;
  if (joints != 7) return {Eigen::VectorXd::Zero(joints)};  // the shapes are the Panda's
  for (const auto& shape : shapes) {
    Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(shape, 7);
    q(0) = yaw_to_target;
    seeds.push_back(q);
  }
  return seeds;
}

fcl::Transform3d ToFcl(const Eigen::Isometry3d& T) {
  fcl::Transform3d t = fcl::Transform3d::Identity();
  t.linear() = T.linear();
  t.translation() = T.translation();
  return t;
}

}  // namespace

const char* JudgeVerdictName(JudgeVerdict verdict) {
  switch (verdict) {
    case JudgeVerdict::kExecutable:
      return "executable";
    case JudgeVerdict::kNoIk:
      return "no_ik";
    case JudgeVerdict::kGraspCollision:
      return "grasp_collision";
    case JudgeVerdict::kNoApproach:
      return "no_approach";
    case JudgeVerdict::kApproachCollision:
      return "approach_collision";
  }
  return "unknown";
}

std::string ResolveRobotPath(const std::string& name_or_path) {
  return ResolveConfigFile("robots", name_or_path, ".urdf");
}

void ExecutionJudgeOptions::Check() const {
  CheckOption(!robot.empty(), "judge_robot", "a robot URDF (name or path)");
  CheckOption(pregrasp_distance > 0, "judge_pregrasp_distance", "a distance > 0 m");
  CheckOption(approach_poses >= 0, "judge_approach_poses", "a count >= 0");
  CheckOption(ik_seeds >= 1, "judge_ik_seeds", "at least 1 IK start");
  CheckOption(position_tolerance > 0 && rotation_tolerance > 0,
              "judge_position_tolerance",
              "tolerances > 0");
  CheckOption(max_joint_step > 0, "judge_max_joint_step", "an angle > 0 rad");
  CheckOption(table_tolerance >= 0, "judge_table_tolerance", "a depth >= 0 m");
}

void ExecutionJudgeOptions::Register(OptionRegistry* r) {
  r->Add("judge_robot", &robot, "judge: robot URDF (configs/robots/<name>.urdf or a .urdf path)");
  r->Add("judge_base_link", &base_link, "judge: the URDF's base link");
  r->Add("judge_tip_link", &tip_link, "judge: the URDF link of the grasp frame");
  r->Add("judge_pregrasp_distance", &pregrasp_distance, "judge: pre-grasp distance back, m");
  r->Add(
      "judge_approach_poses", &approach_poses, "judge: poses checked between pre-grasp and grasp");
  r->Add("judge_ik_seeds", &ik_seeds, "judge: IK starts per grasp");
  r->Add("judge_position_tolerance", &position_tolerance, "judge: IK position tolerance, m");
  r->Add("judge_rotation_tolerance", &rotation_tolerance, "judge: IK rotation tolerance, rad");
  r->Add("judge_max_joint_step",
         &max_joint_step,
         "judge: largest joint move between approach poses, rad");
  r->Add("judge_table_tolerance", &table_tolerance, "judge: table contact allowed this deep, m");
}

struct ExecutionJudge::Impl {
  ExecutionJudgeOptions options;
  Scene scene;
  std::unique_ptr<UrdfArm> arm;  // the model; a judging thread works on its own copy (urdf_arm.h)
  Eigen::Isometry3d T_world_base = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_world_obj = Eigen::Isometry3d::Identity();
  std::shared_ptr<fcl::Halfspaced> table;
  std::shared_ptr<fcl::BVHModel<fcl::OBBRSSd>> object;
  // The hand's shapes (index into arm->shapes()) in the tip (grasp) frame: fixed, since they are
  // after the last movable joint.
  std::vector<std::pair<size_t, Eigen::Isometry3d>> T_tip_hand_shapes;

  // Solves T_base_tip from `seed`; false unless FK confirms it within the limits.
  bool Solve(const UrdfArm& arm,
             const Eigen::Isometry3d& T_base_tip,
             const Eigen::VectorXd& seed,
             Eigen::VectorXd* q) const;
  // Collisions of the configuration: arm links with table and object, the hand with the table and,
  // when `hand_vs_object`, with the object.
  // Returns the first contact found as "<link>/<shape> vs table|object", "" when there is none.
  std::string Contact(const UrdfArm& arm, const Eigen::VectorXd& q, bool hand_vs_object) const;
  // The shape, placed at T_world_shape, reaches into the table (deeper than the tolerance).
  bool InTable(const ArmCollisionShape& shape, const Eigen::Isometry3d& T_world_shape) const;
};

bool ExecutionJudge::Impl::Solve(const UrdfArm& arm,
                                 const Eigen::Isometry3d& T_base_tip,
                                 const Eigen::VectorXd& seed,
                                 Eigen::VectorXd* q) const {
  KDL::ChainIkSolverPos_LMA solver(arm.chain(), 1e-6, 300);
  KDL::JntArray start(arm.joints()), out(arm.joints());
  start.data = seed;
  KDL::Frame goal;
  for (int r = 0; r < 3; ++r) {
    goal.p(r) = T_base_tip.translation()(r);
    for (int c = 0; c < 3; ++c) goal.M(r, c) = T_base_tip.linear()(r, c);
  }
  solver.CartToJnt(start, goal, out);
  Eigen::VectorXd solution = out.data;
  // A revolute joint's angle is known modulo 2π: bring it into its limits when a turn does.
  for (int j = 0; j < solution.size(); ++j) {
    while (solution(j) > arm.upper()(j) && solution(j) - 2 * kPi >= arm.lower()(j))
      solution(j) -= 2 * kPi;
    while (solution(j) < arm.lower()(j) && solution(j) + 2 * kPi <= arm.upper()(j))
      solution(j) += 2 * kPi;
  }
  if (!solution.allFinite() || !arm.WithinLimits(solution)) return false;
  const Eigen::Isometry3d reached = arm.TipPose(solution);
  const double position_error = (reached.translation() - T_base_tip.translation()).norm();
  const double rotation_error =
      Eigen::AngleAxisd(reached.linear().transpose() * T_base_tip.linear()).angle();
  if (position_error > options.position_tolerance || rotation_error > options.rotation_tolerance) {
    return false;
  }
  *q = solution;
  return true;
}

std::string ExecutionJudge::Impl::Contact(const UrdfArm& arm,
                                          const Eigen::VectorXd& q,
                                          bool hand_vs_object) const {
  const std::vector<Eigen::Isometry3d> T_base_segment = arm.SegmentPoses(q);
  const fcl::Transform3d T_obj = ToFcl(T_world_obj);
  fcl::CollisionRequestd request;
  for (const ArmCollisionShape& shape : arm.shapes()) {
    const Eigen::Isometry3d T_base_link =
        shape.segment < 0 ? Eigen::Isometry3d::Identity() : T_base_segment[shape.segment];
    const Eigen::Isometry3d T_world_shape = T_world_base * T_base_link * shape.T_link_shape;
    // The base link stands on the table.
    if (shape.segment >= 0 && InTable(shape, T_world_shape)) {
      return shape.link + "/" + shape.name + " vs table";
    }
    if (shape.hand && !hand_vs_object) continue;
    fcl::CollisionResultd result;
    if (fcl::collide(
            shape.geometry.get(), ToFcl(T_world_shape), object.get(), T_obj, request, result) > 0) {
      return shape.link + "/" + shape.name + " vs object";
    }
  }
  return "";
}

bool ExecutionJudge::Impl::InTable(const ArmCollisionShape& shape,
                                   const Eigen::Isometry3d& T_world_shape) const {
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  return fcl::collide(shape.geometry.get(),
                      ToFcl(T_world_shape),
                      table.get(),
                      fcl::Transform3d::Identity(),
                      request,
                      result) > 0;
}

ExecutionJudge::ExecutionJudge(const Scene& scene,
                               const TriangleMesh& mesh_obj,
                               const ExecutionJudgeOptions& options)
    : impl_(std::make_unique<Impl>()) {
  options.Check();
  Impl& m = *impl_;
  m.options = options;
  m.scene = scene;
  m.arm = std::make_unique<UrdfArm>(
      ResolveRobotPath(options.robot), options.base_link, options.tip_link);
  m.T_world_base.matrix() = scene.T_world_base;
  m.T_world_obj.matrix() = scene.T_world_obj;
  // FCL's half-space is the side n·x <= d: the volume under the table top.
  m.table = std::make_shared<fcl::Halfspaced>(Eigen::Vector3d::UnitZ(),
                                              scene.table_height - options.table_tolerance);
  std::vector<fcl::Vector3d> points(mesh_obj.vertices.begin(), mesh_obj.vertices.end());
  std::vector<fcl::Triangle> triangles;
  triangles.reserve(mesh_obj.faces.size());
  for (const Eigen::Vector3i& f : mesh_obj.faces) triangles.emplace_back(f[0], f[1], f[2]);
  m.object = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  m.object->beginModel(static_cast<int>(triangles.size()), static_cast<int>(points.size()));
  m.object->addSubModel(points, triangles);
  m.object->endModel();
  const Eigen::VectorXd q_mid = 0.5 * (m.arm->lower() + m.arm->upper());
  const std::vector<Eigen::Isometry3d> T_base_segment = m.arm->SegmentPoses(q_mid);
  const Eigen::Isometry3d T_tip_base = m.arm->TipPose(q_mid).inverse();
  for (size_t i = 0; i < m.arm->shapes().size(); ++i) {
    const ArmCollisionShape& shape = m.arm->shapes()[i];
    if (!shape.hand) continue;
    m.T_tip_hand_shapes.emplace_back(
        i, T_tip_base * T_base_segment[shape.segment] * shape.T_link_shape);
  }
}

ExecutionJudge::~ExecutionJudge() = default;

ExecutionJudgement ExecutionJudge::Judge(const Eigen::Matrix4d& T_obj_grasp) const {
  const Impl& m = *impl_;
  const Eigen::Isometry3d T_base_world = m.T_world_base.inverse();
  Eigen::Isometry3d T_obj_g;
  T_obj_g.matrix() = T_obj_grasp;
  const Eigen::Isometry3d T_base_grasp = T_base_world * m.T_world_obj * T_obj_g;
  const Eigen::Vector3d approach = T_base_grasp.linear().col(2);
  const UrdfArm arm(*m.arm);

  std::vector<Eigen::VectorXd> seeds = FixedSeeds(
      std::atan2(T_base_grasp.translation().y(), T_base_grasp.translation().x()), arm.joints());
  Rng rng(HashPose(T_obj_grasp), HashString("judge/ik_seeds"));
  while (static_cast<int>(seeds.size()) < m.options.ik_seeds) {
    Eigen::VectorXd q(arm.joints());
    for (int j = 0; j < q.size(); ++j) q(j) = rng.Uniform(arm.lower()(j), arm.upper()(j));
    seeds.push_back(q);
  }
  seeds.resize(m.options.ik_seeds);

  ExecutionJudgement best;
  // The attempt that got furthest is reported (the better-conditioned one among equals).
  const auto note = [&](JudgeVerdict verdict, double manipulability, const std::string& contact) {
    if (verdict > best.verdict ||
        (verdict == best.verdict && manipulability > best.manipulability)) {
      best.verdict = verdict;
      best.manipulability = manipulability;
      best.contact = contact;
    }
  };
  const int steps = m.options.approach_poses + 1;
  for (const Eigen::VectorXd& seed : seeds) {
    Eigen::VectorXd q;
    if (!m.Solve(arm, T_base_grasp, seed, &q)) continue;
    const double manipulability = arm.Manipulability(q);
    std::string contact = m.Contact(arm, q, false);
    if (!contact.empty()) {
      note(JudgeVerdict::kGraspCollision, manipulability, contact);
      continue;
    }
    // Back along the approach to the pre-grasp, each pose solved from the previous one.
    JudgeVerdict failure = JudgeVerdict::kExecutable;
    for (int k = 1; k <= steps && failure == JudgeVerdict::kExecutable; ++k) {
      Eigen::Isometry3d T_base_pose = T_base_grasp;
      T_base_pose.translation() -= (m.options.pregrasp_distance * k / steps) * approach;
      Eigen::VectorXd next;
      if (!m.Solve(arm, T_base_pose, q, &next) ||
          (next - q).cwiseAbs().maxCoeff() > m.options.max_joint_step) {
        failure = JudgeVerdict::kNoApproach;
      } else if (!(contact = m.Contact(arm, next, true)).empty()) {
        failure = JudgeVerdict::kApproachCollision;
      }
      q = next;
    }
    if (failure == JudgeVerdict::kExecutable) {
      best.executable = true;
      best.verdict = JudgeVerdict::kExecutable;
      best.manipulability = manipulability;
      best.contact.clear();  // an earlier attempt's
      return best;
    }
    note(failure, manipulability, contact);
  }
  return best;
}

std::string ExecutionJudge::HandInTable(const Eigen::Matrix4d& T_obj_grasp) const {
  const Impl& m = *impl_;
  Eigen::Isometry3d T_obj_g;
  T_obj_g.matrix() = T_obj_grasp;
  const Eigen::Isometry3d T_world_tip = m.T_world_obj * T_obj_g;
  Eigen::Isometry3d T_world_pregrasp = T_world_tip;
  T_world_pregrasp.translation() -= m.options.pregrasp_distance * T_world_tip.linear().col(2);
  // The hand's shapes are convex and the table a half-space, so the depth of a shape along the
  // straight approach is deepest at one of its ends: checking both checks the whole approach.
  for (const Eigen::Isometry3d& T_world_pose : {T_world_tip, T_world_pregrasp}) {
    for (const auto& [index, T_tip_shape] : m.T_tip_hand_shapes) {
      const ArmCollisionShape& shape = m.arm->shapes()[index];
      if (m.InTable(shape, T_world_pose * T_tip_shape)) return shape.link + "/" + shape.name;
    }
  }
  return "";
}

bool ExecutionJudge::Reaches(const Eigen::Vector3d& p_world) const {
  const Impl& m = *impl_;
  const Eigen::Isometry3d T_base_world = m.T_world_base.inverse();
  const UrdfArm arm(*m.arm);
  for (int turn = 0; turn < 8; ++turn) {
    Eigen::Isometry3d T_world_tip = Eigen::Isometry3d::Identity();
    // Pointing down: the approach axis z along −z of the world.
    T_world_tip.linear() =
        Eigen::AngleAxisd(kPi * turn / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
        Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
    T_world_tip.translation() = p_world;
    const Eigen::Isometry3d T_base_tip = T_base_world * T_world_tip;
    for (const Eigen::VectorXd& seed :
         FixedSeeds(std::atan2(T_base_tip.translation().y(), T_base_tip.translation().x()),
                    arm.joints())) {
      Eigen::VectorXd q;
      if (m.Solve(arm, T_base_tip, seed, &q)) return true;
    }
  }
  return false;
}

}  // namespace gf
