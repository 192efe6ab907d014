#include "evaluate/grasp_judge.h"

#include "core/errors.h"
#include "core/mesh_query.h"
#include "core/parallel.h"
#include "datagen/geometric_labels.h"

namespace gf {

GraspJudge::GraspJudge(const ObjectRecord& record,
                       const std::string& objects_dir,
                       const GripperModel& gripper,
                       const ObjectLabelerOptions& labeler,
                       const Scene& scene,
                       const ExecutionOptions& execution,
                       const std::string& avoid_part)
    : gripper_(gripper) {
  labeler_ = std::make_unique<ObjectLabeler>(record, objects_dir, gripper, labeler);
  const TriangleMesh& mesh = labeler_->query().mesh();
  std::vector<Eigen::Vector3f> vertices;
  for (const Eigen::Vector3d& v : mesh.vertices) vertices.push_back(v.cast<float>());
  Scene placed = scene;
  PlaceOnTable(vertices, &placed);
  execution_ = std::make_unique<ExecutionClassifier>(placed, gripper, execution);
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

GraspJudge::~GraspJudge() = default;

std::vector<GraspOutcome> GraspJudge::Judge(const std::vector<Eigen::Matrix4d>& T_obj_grasp) {
  const GraspSet trials = labeler_->Label(T_obj_grasp, nullptr);
  std::vector<GraspOutcome> outcomes(T_obj_grasp.size());
  ParallelFor(T_obj_grasp.size(), labeler_->threads(), [&](size_t i, int) {
    GraspOutcome& o = outcomes[i];
    o.stable = trials.object_in_gripper[i] == 1;
    o.reason = trials.reason[i];
    const ExecutionDetail detail = execution_->Explain(GraspCoordinates(T_obj_grasp[i]));
    o.executable = detail.executable;
    o.manipulability = detail.reachable ? detail.manipulability : 0.0;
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
