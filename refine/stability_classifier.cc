#include "refine/stability_classifier.h"

#include "core/errors.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#ifdef GF_HAVE_TRAIN
#include "train/stability_evaluator.h"
#endif

namespace gf {

#ifdef GF_HAVE_TRAIN

bool StabilityClassifierAvailable() { return true; }

StabilityClassifier::StabilityClassifier(const std::string& model_path,
                                         const std::string& gripper_name,
                                         std::vector<Eigen::Vector3f> cloud_obj)
    : evaluator_(StabilityEvaluator::Load(model_path)), cloud_obj_(std::move(cloud_obj)) {
  if (evaluator_->gripper_name() != gripper_name) {
    throw InputError(model_path + ": the model was trained for gripper '" +
                     evaluator_->gripper_name() + "', but refine uses '" + gripper_name +
                     "' (pass --gripper " + evaluator_->gripper_name() + " or another model)");
  }
}

void StabilityClassifier::Evaluate(const std::vector<Vector6d>& grasps,
                                   std::vector<double>* logits,
                                   std::vector<Vector6d>* gradients) const {
  std::vector<Eigen::Matrix4d> poses;
  poses.reserve(grasps.size());
  for (const Vector6d& g : grasps) poses.push_back(GraspPose(g));
  std::vector<Matrix34d> dlogit_dT;
  const std::vector<double> p =
      evaluator_->Evaluate(cloud_obj_, poses, gradients != nullptr ? &dlogit_dT : nullptr);
  logits->resize(grasps.size());
  for (size_t i = 0; i < grasps.size(); ++i) {
    const double clamped = std::clamp(p[i], 1e-16, 1.0 - 1e-16);
    (*logits)[i] = std::log(clamped) - std::log1p(-clamped);
  }
  if (gradients != nullptr) {
    gradients->resize(grasps.size());
    for (size_t i = 0; i < grasps.size(); ++i) {
      (*gradients)[i] = ChainToCoordinates(dlogit_dT[i], grasps[i]);
    }
  }
}

#else  // no train stage in this build

bool StabilityClassifierAvailable() { return false; }

StabilityClassifier::StabilityClassifier(const std::string& model_path,
                                         const std::string&,
                                         std::vector<Eigen::Vector3f>) {
  throw std::runtime_error("classifier S (" + model_path +
                           "): this build has no train stage (gf_train); rebuild with train/");
}

void StabilityClassifier::Evaluate(const std::vector<Vector6d>&,
                                   std::vector<double>*,
                                   std::vector<Vector6d>*) const {}

#endif

StabilityClassifier::~StabilityClassifier() = default;

}  // namespace gf
