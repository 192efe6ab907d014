// GraspJudge: the ground truth of a grasp on one object, for evaluation — never a classifier.
//
// - stable, by a vote: the datagen trial (datagen/grasp_labeler.h) is run at `votes` small jitters
//   of the grasp (each moved `jitter_translation` m in a random direction and turned
//   `jitter_rotation_deg` about a random axis through the TCP); stable when most of them hold
//   (datagen's MajorityHeld; `votes` is odd, so there is no tie). One trial reproduces only ~95 %
//   of its own labels under a 0.1 mm move, a vote of five ~99
//   %. With `self_agreement`, a second, independent vote (other jitters) is taken too, so the
//   report can say how often the judge agrees with itself;
// - executable: evaluate/execution_judge.h (KDL IK and FCL collisions along the approach), which
//   shares no code with the execution classifier E. E's own verdict (its exact search with its
//   manipulability threshold) is recorded beside it only to count where the two disagree;
// - away_from_part: the gripper's closing volume touches no face of the part a person takes (the
//   mesh's own part labels, e.g. a hammer's handle); true when the object has no such part.
// A handover succeeds when all three hold.
#pragma once

#include "core/gripper.h"
#include "datagen/grasp_labeler.h"
#include "evaluate/execution_judge.h"
#include "refine/execution_classifier.h"
#include "refine/scene.h"

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace gf {

class OptionRegistry;
class Rng;

struct GraspJudgeOptions {
  int votes = 5;                       // Bullet trials per grasp and vote (odd)
  double jitter_translation = 0.0005;  // m
  double jitter_rotation_deg = 0.5;
  bool self_agreement = true;  // a second, independent vote of every grasp
  uint64_t seed = 0;           // keys the jitters (with the pose)
  ExecutionJudgeOptions execution;
  void Check() const;
  void Register(OptionRegistry* registry);
};

struct GraspOutcome {
  bool held = false;           // the vote: most of its Bullet trials held the object
  double hold_fraction = 0.0;  // of the vote's trials
  bool held_second = false;    // the second vote (== held without self_agreement)
  double hold_fraction_second = 0.0;
  bool executable = false;  // the execution judge
  JudgeVerdict verdict = JudgeVerdict::kNoIk;
  std::string contact;          // the first contact of a collision verdict
  double manipulability = 0.0;  // at the grasp, the judge's arm configuration (0: no IK)
  bool e_executable = false;    // E's verdict, for the disagreement count only
  bool away_from_part = true;
  // The open hand reaches into the table at the grasp or on its approach
  // (ExecutionJudge::HandInTable): whatever the arm, no hand takes this grasp with the object on
  // the table. The Bullet trial has no table.
  bool hand_in_table = false;
  // Held, with the hand clear of the table: the paper's simulated evaluation fails a grasp that
  // collides with the table whatever its trial would do.
  bool Stable() const { return held && !hand_in_table; }
  bool Success() const { return Stable() && executable; }
  bool HandoverSuccess() const { return Success() && away_from_part; }
};

class GraspJudge {
 public:
  // `avoid_part` is the part name a person takes ("" : none). Throws InputError for an unusable
  // mesh (as ObjectLabeler).
  GraspJudge(const ObjectRecord& record,
             const std::string& objects_dir,
             const GripperModel& gripper,
             const ObjectLabelerOptions& labeler,
             const ExecutionOptions& e_options,
             const GraspJudgeOptions& options,
             const std::string& avoid_part);
  ~GraspJudge();

  // Puts the object on the table of `scene` for the judgements that follow (with
  // scene.place_on_table, the mesh's lowest point on the table; gf-evaluate's placements are
  // already so placed and say place_on_table false, so refine's E sees the same scene).
  // `cloud_obj` is the observed cloud refine's E sees: with it, the E verdict kept beside the
  // judge's (outcomes.csv e_executable) includes E's approach rule, as in the flow.
  // Throws InputError for an unreadable robot file or when the robot cannot reach the object.
  void Place(const Scene& scene, const std::vector<Eigen::Vector3f>& cloud_obj = {});

  // Requires Place().
  std::vector<GraspOutcome> Judge(const std::vector<Eigen::Matrix4d>& T_obj_grasp);
  bool has_avoid_part() const { return !part_triangles_.empty(); }
  const Scene& placed_scene() const { return placed_; }
  const TriangleMesh& mesh() const;
  // The object and gripper part of the grasp files of this object (datagen's
  // ObjectLabeler::Header).
  GraspSet Header() const;

 private:
  // How many of `votes` jittered trials of vote `vote` held, for every pose.
  std::vector<int> Vote(const std::vector<Eigen::Matrix4d>& T_obj_grasp, int vote);

  GripperModel gripper_;
  GraspJudgeOptions options_;
  ExecutionOptions e_options_;
  std::string object_id_;
  Scene placed_;
  std::unique_ptr<ObjectLabeler> labeler_;
  std::unique_ptr<ExecutionJudge> execution_judge_;
  std::unique_ptr<ExecutionClassifier> execution_classifier_;
  std::vector<Eigen::Matrix3d> part_triangles_;  // columns: the corners, object frame
};

// The grasp moved by `translation` m along a random direction and turned by `rotation_rad` about a
// random axis through the point `tcp_depth` along its approach (the fingers' centre).
Eigen::Matrix4d JitterGrasp(const Eigen::Matrix4d& T_obj_grasp,
                            double translation,
                            double rotation_rad,
                            double tcp_depth,
                            Rng* rng);

}  // namespace gf
