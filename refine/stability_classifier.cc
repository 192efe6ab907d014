#include "refine/stability_classifier.h"

#include "core/errors.h"
#include "core/options.h"
#include "core/parallel.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#ifdef GF_HAVE_TRAIN
#include "train/stability_evaluator.h"
#endif

namespace gf {

void StabilityOptions::Check() const {
  CheckOption(
      gradient == "smoothed" || gradient == "autograd", "s_gradient", "smoothed or autograd");
  CheckOption(smoothing_translation > 0.0 && smoothing_translation < 0.1,
              "s_smoothing_translation",
              "a distance in (0, 0.1) m");
  CheckOption(smoothing_rotation > 0.0 && smoothing_rotation < 1.0,
              "s_smoothing_rotation",
              "an angle in (0, 1) rad");
  CheckOption(score == "box" || score == "point", "s_score", "box or point");
  CheckOption(score == "point" || gradient == "smoothed",
              "s_score",
              "point with --s_gradient autograd (box is the smoothed gradient's neighbourhood)");
  CheckOption(threads >= 0, "threads", "0 (all cores) or a positive count");
}

void StabilityOptions::Register(OptionRegistry* r) {
  r->Add("s_gradient",
         &gradient,
         "S gradient: smoothed (central differences of the full network, regrouping included) | "
         "autograd (fixed grouping)");
  r->Add("s_score",
         &score,
         "S score: box (the mean logit of the grasp and its 12 neighbours at +-h, the function the "
         "smoothed gradient climbs) | point (the network at the grasp alone)");
  r->Add("s_smoothing_translation", &smoothing_translation, "S smoothed gradient: h, m");
  r->Add("s_smoothing_rotation", &smoothing_rotation, "S smoothed gradient: h, rad");
}

#ifdef GF_HAVE_TRAIN

bool StabilityClassifierAvailable() { return true; }

std::string StabilityModelGripper(const std::string& model_path) {
  return StabilityEvaluator::Load(model_path)->gripper_name();
}

StabilityClassifier::StabilityClassifier(const std::string& model_path,
                                         const std::string& gripper_name,
                                         std::vector<Eigen::Vector3f> cloud_obj,
                                         const StabilityOptions& options)
    : evaluator_([&] {
        std::shared_ptr<StabilityEvaluator> loaded = StabilityEvaluator::Load(model_path);
        loaded->set_threads(ResolveThreadCount(options.threads));
        return loaded;
      }()),
      cloud_obj_(std::move(cloud_obj)),
      options_(options) {
  options_.Check();
  if (evaluator_->gripper_name() != gripper_name) {
    throw InputError(model_path + ": the model was trained for gripper '" +
                     evaluator_->gripper_name() + "', but refine uses '" + gripper_name +
                     "' (pass --gripper " + evaluator_->gripper_name() + " or another model)");
  }
}

void StabilityClassifier::Evaluate(const std::vector<Vector6d>& grasps,
                                   std::vector<double>* logits,
                                   std::vector<Vector6d>* gradients) const {
  const bool box = options_.score == "box";
  const bool smoothed = box || (gradients != nullptr && options_.gradient == "smoothed");
  // Smoothed or box: grasp i at index 13·i, then its ±h neighbours along each coordinate, in one
  // batch.
  const size_t stride = smoothed ? 13 : 1;
  std::vector<Eigen::Matrix4d> poses;
  poses.reserve(grasps.size() * stride);
  for (const Vector6d& g : grasps) {
    poses.push_back(GraspPose(g));
    if (!smoothed) continue;
    for (int k = 0; k < 6; ++k) {
      for (const double sign : {1.0, -1.0}) {
        Vector6d moved = g;
        moved[k] += sign * options_.SmoothingStep(k);
        poses.push_back(GraspPose(moved));
      }
    }
  }
  const bool autograd = gradients != nullptr && !smoothed;
  std::vector<Matrix34d> dlogit_dT;
  const std::vector<double> l =
      evaluator_->EvaluateLogits(cloud_obj_, poses, autograd ? &dlogit_dT : nullptr);
  logits->resize(grasps.size());
  for (size_t i = 0; i < grasps.size(); ++i) {
    if (!box) {
      (*logits)[i] = l[stride * i];
      continue;
    }
    double sum = 0.0;
    for (size_t j = 0; j < stride; ++j) sum += l[stride * i + j];
    (*logits)[i] = sum / static_cast<double>(stride);
  }
  if (gradients == nullptr) return;
  gradients->resize(grasps.size());
  for (size_t i = 0; i < grasps.size(); ++i) {
    if (autograd) {
      (*gradients)[i] = ChainToCoordinates(dlogit_dT[i], grasps[i]);
      continue;
    }
    for (int k = 0; k < 6; ++k) {
      (*gradients)[i][k] = (l[stride * i + 1 + 2 * k] - l[stride * i + 2 + 2 * k]) /
                           (2.0 * options_.SmoothingStep(k));
    }
  }
}

#else  // no train stage in this build

bool StabilityClassifierAvailable() { return false; }

std::string StabilityModelGripper(const std::string& model_path) {
  throw std::runtime_error("classifier S (" + model_path +
                           "): this build has no train stage (gf_train); rebuild with train/");
}

StabilityClassifier::StabilityClassifier(const std::string& model_path,
                                         const std::string&,
                                         std::vector<Eigen::Vector3f>,
                                         const StabilityOptions&) {
  throw std::runtime_error("classifier S (" + model_path +
                           "): this build has no train stage (gf_train); rebuild with train/");
}

void StabilityClassifier::Evaluate(const std::vector<Vector6d>&,
                                   std::vector<double>*,
                                   std::vector<Vector6d>*) const {}

#endif

StabilityClassifier::~StabilityClassifier() = default;

}  // namespace gf
