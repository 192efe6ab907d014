#include "train/rigid_augmentation.h"

#include "core/rng.h"
#include "core/transform.h"

#include <Eigen/Geometry>

#include <cmath>

namespace gf {

void RigidAugmentationOptions::Check() const {
  CheckOption(std::isfinite(max_translation) && max_translation >= 0.0,
              "augment_max_translation",
              "a length >= 0 in metres");
}

void RigidAugmentationOptions::Register(OptionRegistry* r) {
  r->Add("augment", &enabled, "random rigid motions of cloud and grasp together (robust training)");
  r->Add("augment_full_rotation", &full_rotation, "uniform SO(3) rotations (false: about z only)");
  r->Add("augment_max_translation", &max_translation, "translation per axis up to this, m");
}

Eigen::Matrix4d DrawRigidAugmentation(const RigidAugmentationOptions& options, Rng& rng) {
  Eigen::Matrix4d T_aug = Eigen::Matrix4d::Identity();
  if (!options.enabled) return T_aug;
  if (options.full_rotation) {
    T_aug.topLeftCorner<3, 3>() = rng.UniformRotation().toRotationMatrix();
  } else {
    const double yaw = rng.Uniform(-kPi, kPi);
    T_aug.topLeftCorner<3, 3>() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).matrix();
  }
  for (int i = 0; i < 3; ++i) {
    T_aug(i, 3) = rng.Uniform(-options.max_translation, options.max_translation);
  }
  return T_aug;
}

void ApplyRigidAugmentation(const Eigen::Matrix4d& T_aug,
                            std::vector<Eigen::Vector3f>* points,
                            std::vector<Eigen::Matrix4d>* T_grasps) {
  if (points != nullptr) {
    // Rotate in double so that float rounding does not depend on the rotation's magnitude.
    const Eigen::Matrix3d R = T_aug.topLeftCorner<3, 3>();
    const Eigen::Vector3d t = T_aug.topRightCorner<3, 1>();
    for (Eigen::Vector3f& p : *points) p = (R * p.cast<double>() + t).cast<float>();
  }
  if (T_grasps != nullptr) {
    for (Eigen::Matrix4d& T : *T_grasps) T = T_aug * T;
  }
}

}  // namespace gf
