// GraspJudge: the ground truth of a grasp on one object, for evaluation — never a classifier.
//
// - stable: the datagen trial (datagen/grasp_labeler.h) holds the object through the shake;
// - executable: the Panda reaches the grasp and the pre-grasp with an exact, FK-checked IK solution
//   within joint limits, neither pose enters the table, and the manipulability of both is at least
//   the threshold (refine/execution_classifier.h, its Explain(), which is the classifier's exact
//   search, not its smooth score) — the analogue of the paper's robot errors;
// - away_from_part: the gripper's closing volume touches no face of the part a person takes (the
//   mesh's own part labels, e.g. a hammer's handle); true when the object has no such part.
// A handover succeeds when all three hold.
#pragma once

#include "core/gripper.h"
#include "datagen/grasp_labeler.h"
#include "refine/execution_classifier.h"
#include "refine/scene.h"

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace gf {

struct GraspOutcome {
  bool stable = false;
  uint8_t reason = 0;  // GraspReason of the trial
  bool executable = false;
  double manipulability = 0.0;  // of the better arm configuration (0 when unreachable)
  bool away_from_part = true;
  bool Success() const { return stable && executable; }
  bool HandoverSuccess() const { return stable && executable && away_from_part; }
};

class GraspJudge {
 public:
  // `scene` holds the object's pose on the table; with scene.place_on_table the judge rests the
  // mesh's lowest point on the table (refine rests the observed cloud's: a few mm apart).
  // `avoid_part` is the part name a person takes
  // ("" : none). Throws InputError for an unusable mesh (as ObjectLabeler).
  GraspJudge(const ObjectRecord& record,
             const std::string& objects_dir,
             const GripperModel& gripper,
             const ObjectLabelerOptions& labeler,
             const Scene& scene,
             const ExecutionOptions& execution,
             const std::string& avoid_part);
  ~GraspJudge();

  std::vector<GraspOutcome> Judge(const std::vector<Eigen::Matrix4d>& T_obj_grasp);
  bool has_avoid_part() const { return !part_triangles_.empty(); }

 private:
  GripperModel gripper_;
  std::unique_ptr<ObjectLabeler> labeler_;
  std::unique_ptr<ExecutionClassifier> execution_;
  std::vector<Eigen::Matrix3d> part_triangles_;  // columns: the corners, object frame
};

}  // namespace gf
