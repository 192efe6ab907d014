// Rigid augmentation of a training sample: one random rigid motion applied to the whole cloud and
// to its grasps alike, so the grasp keeps its place on the object while the net sees the object in
// a new pose. The paper's "robust" classifier is trained with it; turning it off (enabled = false)
// gives the "standard" one of the ablation.
//
// Called on the fly by the training loader, one draw per sample, keyed by the sample's Rng.
#pragma once

#include "core/options.h"

#include <Eigen/Core>

#include <vector>

namespace gf {

class Rng;

struct RigidAugmentationOptions {
  bool enabled = true;
  // Uniform SO(3) rotations when true; rotations about the object's z axis only when false (for
  // data whose up direction is known, e.g. objects resting on a table).
  bool full_rotation = true;
  double max_translation = 0.05;  // m; each axis uniform in [-max, max]
  void Check() const;
  void Register(OptionRegistry* registry);
};

// T_aug: the identity when disabled, otherwise a random rotation and translation drawn from rng.
Eigen::Matrix4d DrawRigidAugmentation(const RigidAugmentationOptions& options, Rng& rng);

// points ← T_aug·p and T_grasp ← T_aug·T_grasp for every grasp, in place (either may be null).
void ApplyRigidAugmentation(const Eigen::Matrix4d& T_aug,
                            std::vector<Eigen::Vector3f>* points,
                            std::vector<Eigen::Matrix4d>* T_grasps);

}  // namespace gf
