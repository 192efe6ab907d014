// T: is the open hand clear of the table? The support plane of the scene and the gripper alone,
// with no arm: what E's table term says, for S on an object on a table when no robot model
// applies (another arm, a mobile base), or to keep S's gradient out of the table.
//
// The open gripper's collision boxes (core/gripper.h) are placed at the grasp and at the pre-grasp
// `pregrasp_distance` back along the approach; their penetration is how far the lowest corner lies
// below the table top raised by `margin`. The boxes are convex and the table a half-space, so the
// two ends bound the whole straight approach.
//
// logit = +20 (p within 2e-9 of 1: T says nothing more of a clear grasp), and for a grasp in the
// table −K_u − K_t·penetration, with E's K_u and K_t. Its gradient there is exact (the lowest
// corner moves with g; ties between corners have a one-sided derivative). The clear grasps are
// T's feasible set: with FlowOptions::constrain the flow keeps a grasp that is clear from stepping
// into the table, whatever the other classifiers' gradients say.
#pragma once

#include "core/gripper.h"
#include "refine/classifier.h"
#include "refine/scene.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace gf {

struct ExecutionOptions;

// The open gripper's depth in a scene's table, shared by E and T.
class TableClearance {
 public:
  TableClearance(const Scene& scene,
                 const GripperModel& gripper,
                 double pregrasp_distance,
                 double margin);
  // m the open gripper's boxes reach below the table top (+ margin) at the grasp g or its
  // pre-grasp; 0 when clear. With `gradient`, d penetration / d g (zero when clear).
  double Penetration(const Vector6d& g, Vector6d* gradient = nullptr) const;

 private:
  Eigen::Matrix4d T_world_obj_;
  double table_height_ = 0.0;
  double pregrasp_distance_ = 0.0;
  double margin_ = 0.0;
  std::vector<Eigen::Vector3d> corners_grasp_;  // the boxes' corners in the grasp frame
};

class TableClassifier : public GraspClassifier {
 public:
  // The logit constant of a grasp clear of the table.
  static constexpr double kClearLogit = 20.0;

  // scene.T_world_obj must hold the object's pose on the table (PlaceOnTable). Of `options`, T
  // uses E's pregrasp_distance, table_margin, table_gain (K_t) and unexecutable_offset (K_u).
  TableClassifier(const Scene& scene, const GripperModel& gripper, const ExecutionOptions& options);
  const std::string& name() const override { return name_; }
  void Evaluate(const std::vector<Vector6d>& grasps,
                std::vector<double>* logits,
                std::vector<Vector6d>* gradients) const override;
  bool HasFeasibleSet() const override { return true; }
  void Feasible(const std::vector<Vector6d>& grasps, std::vector<char>* inside) const override;
  void ExitGradients(const std::vector<Vector6d>& grasps,
                     std::vector<Vector6d>* gradients) const override;
  const TableClearance& clearance() const { return clearance_; }

 private:
  std::string name_ = "T";
  TableClearance clearance_;
  double gain_ = 0.0;
  double offset_ = 0.0;
};

}  // namespace gf
