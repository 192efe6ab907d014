#include "evaluate/grasp_judge.h"

#include "core/errors.h"
#include "core/mesh_query.h"
#include "core/options.h"
#include "core/parallel.h"
#include "core/rng.h"
#include "core/transform.h"
#include "datagen/geometric_labels.h"
#include "datagen/label_votes.h"

#include <Eigen/Geometry>

#include <cmath>
#include <stdexcept>

namespace gf {

void GraspJudgeOptions::Check() const {
  CheckOption(votes >= 1 && votes % 2 == 1,
              "votes",
              "an odd count of trials per grasp (1, 3, 5, ...): stable is their majority");
  CheckOption(jitter_translation >= 0, "vote_jitter_m", "a distance >= 0");
  CheckOption(jitter_rotation_deg >= 0, "vote_jitter_deg", "an angle >= 0");
  execution.Check();
}

void GraspJudgeOptions::Register(OptionRegistry* r) {
  r->Add("votes", &votes, "judge: Bullet trials per grasp (odd); stable when most hold");
  r->Add("vote_jitter_m", &jitter_translation, "judge: each trial's grasp moved this far, m");
  r->Add("vote_jitter_deg", &jitter_rotation_deg, "judge: and turned this much about the TCP, deg");
  r->Add("self_agreement", &self_agreement, "judge: a second independent vote of every grasp");
  execution.Register(r);
}

Eigen::Matrix4d JitterGrasp(const Eigen::Matrix4d& T_obj_grasp,
                            double translation,
                            double rotation_rad,
                            double tcp_depth,
                            Rng* rng) {
  const Eigen::Vector3d shift = translation * rng->UnitVector();
  const Eigen::Matrix3d turn =
      Eigen::AngleAxisd(rotation_rad, rng->UnitVector()).toRotationMatrix();
  const Eigen::Matrix3d R = T_obj_grasp.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = T_obj_grasp.topRightCorner<3, 1>();
  const Eigen::Vector3d tcp = t + tcp_depth * R.col(2);
  // Turned about the TCP (object-frame axis), then shifted.
  return MakeTransform(turn * R, turn * (t - tcp) + tcp + shift);
}

GraspJudge::GraspJudge(const ObjectRecord& record,
                       const std::string& objects_dir,
                       const GripperModel& gripper,
                       const ObjectLabelerOptions& labeler,
                       const ExecutionOptions& e_options,
                       const GraspJudgeOptions& options,
                       const std::string& avoid_part)
    : gripper_(gripper), options_(options), e_options_(e_options), object_id_(record.id) {
  options.Check();
  labeler_ = std::make_unique<ObjectLabeler>(record, objects_dir, gripper, labeler);
  const TriangleMesh& mesh = labeler_->query().mesh();
  if (!avoid_part.empty()) {
    const int part = mesh.PartIndex(avoid_part);
    if (part < 0) {
      throw InputError(objects_dir + "/" + record.mesh + ": parts: no part '" + avoid_part +
                       "' to judge handovers by");
    }
    for (size_t f = 0; f < mesh.NumFaces(); ++f) {
      if (mesh.face_parts[f] != part) continue;
      Eigen::Matrix3d corners;
      for (int k = 0; k < 3; ++k) corners.col(k) = mesh.vertices[mesh.faces[f][k]];
      part_triangles_.push_back(corners);
    }
  }
}

GraspSet GraspJudge::Header() const { return labeler_->Header(); }

const TriangleMesh& GraspJudge::mesh() const { return labeler_->query().mesh(); }

void GraspJudge::Place(const Scene& scene, const std::vector<Eigen::Vector3f>& cloud_obj) {
  placed_ = scene;
  std::vector<Eigen::Vector3f> vertices;
  for (const Eigen::Vector3d& v : mesh().vertices) vertices.push_back(v.cast<float>());
  PlaceOnTable(vertices, &placed_);
  execution_judge_ = std::make_unique<ExecutionJudge>(placed_, mesh(), options_.execution);
  const Eigen::Vector3d above =
      placed_.T_world_obj.topRightCorner<3, 1>() + Eigen::Vector3d(0.0, 0.0, 0.15);
  if (!execution_judge_->Reaches(above)) {
    throw InputError(object_id_ + ": scene '" + scene.name +
                     "': the robot cannot reach the object's place on the table (" +
                     std::to_string(above.x()) + ", " + std::to_string(above.y()) + ") m");
  }
  execution_classifier_ =
      std::make_unique<ExecutionClassifier>(placed_, gripper_, e_options_, cloud_obj);
}

GraspJudge::~GraspJudge() = default;

std::vector<int> GraspJudge::Vote(const std::vector<Eigen::Matrix4d>& T_obj_grasp, int vote) {
  const int k = options_.votes;
  std::vector<Eigen::Matrix4d> jittered(T_obj_grasp.size() * k);
  for (size_t i = 0; i < T_obj_grasp.size(); ++i) {
    Rng rng(options_.seed, HashPose(T_obj_grasp[i]), static_cast<uint64_t>(vote));
    for (int j = 0; j < k; ++j) {
      jittered[i * k + j] = JitterGrasp(T_obj_grasp[i],
                                        options_.jitter_translation,
                                        options_.jitter_rotation_deg * kPi / 180.0,
                                        gripper_.tcp_depth,
                                        &rng);
    }
  }
  const GraspSet trials = labeler_->Label(jittered, nullptr);
  std::vector<int> held(T_obj_grasp.size(), 0);
  for (size_t i = 0; i < T_obj_grasp.size(); ++i) {
    for (int j = 0; j < k; ++j) held[i] += trials.object_in_gripper[i * k + j] == 1;
  }
  return held;
}

std::vector<GraspOutcome> GraspJudge::Judge(const std::vector<Eigen::Matrix4d>& T_obj_grasp) {
  if (!execution_judge_) throw std::logic_error("GraspJudge::Judge before Place");
  const int k = options_.votes;
  const std::vector<int> first = Vote(T_obj_grasp, 1);
  const std::vector<int> second = options_.self_agreement ? Vote(T_obj_grasp, 2) : first;
  std::vector<GraspOutcome> outcomes(T_obj_grasp.size());
  ParallelFor(T_obj_grasp.size(), labeler_->threads(), [&](size_t i, int) {
    GraspOutcome& o = outcomes[i];
    o.hold_fraction = static_cast<double>(first[i]) / k;
    o.held = MajorityHeld(first[i], k);
    o.hold_fraction_second = static_cast<double>(second[i]) / k;
    o.held_second = MajorityHeld(second[i], k);
    const ExecutionJudgement judged = execution_judge_->Judge(T_obj_grasp[i]);
    o.executable = judged.executable;
    o.verdict = judged.verdict;
    o.contact = judged.contact;
    o.manipulability = judged.manipulability;
    o.hand_in_table = !execution_judge_->HandInTable(T_obj_grasp[i]).empty();
    o.e_executable = execution_classifier_->Explain(GraspCoordinates(T_obj_grasp[i])).executable;
    const OrientedBox closing = TransformBox(gripper_.closing_volume, T_obj_grasp[i]);
    for (const Eigen::Matrix3d& t : part_triangles_) {
      if (BoxIntersectsTriangle(closing, t.col(0), t.col(1), t.col(2))) {
        o.away_from_part = false;
        break;
      }
    }
  });
  return outcomes;
}

}  // namespace gf
