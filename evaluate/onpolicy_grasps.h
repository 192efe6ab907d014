// On-policy training data (issue 16): the grasps that the base samplers and the flow actually
// produce, labelled by the judge, for the classifier to learn from. gf-evaluate --training_output
// writes, per object, every grasp it judged (Base and each method, in both protocols) as a grasp
// file in the ACRONYM layout:
// - object_in_gripper = the judge's stable vote (datagen's trial at 5 jitters, majority);
// - source = on_policy; parent_index = the index in the same file of the Base grasp it was refined
//   from (a Base grasp is its own parent), so a Base grasp and its refinements form a local set
//   (train/training_data.h) whose ranking pairs teach the classifier where its own gradient led
//   it wrong;
// - grasps/graspflow/on_policy/: method (index into `methods`), protocol (0 sim, 1 robot),
//   placement, initial_index (the sampler's index of the base grasp), round, hold_fraction and p
//   (the method's own score).
// gf-train --onpolicy DIR reads them for the train objects only.
#pragma once

#include "core/grasp_file.h"
#include "evaluate/evaluate.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace gf {

// Writes the rows of one object with their poses (T_obj_grasp, parallel to rows) to `path`,
// atomically, with `header`'s object and gripper (GraspJudge::Header). `round` numbers the data
// round (0: grasps of a model trained without on-policy data). Throws std::invalid_argument when
// rows and poses differ in size or rows hold several objects.
void WriteOnPolicyGrasps(const std::string& path,
                         const GraspSet& header,
                         const std::vector<OutcomeRow>& rows,
                         const std::vector<Eigen::Matrix4d>& poses,
                         int round,
                         const std::string& options_json);

}  // namespace gf
