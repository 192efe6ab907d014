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
  CheckOption(contact_points >= 0, "s_contact_points", "0 (no gate) or a positive count");
  CheckOption(contact_gain >= 0.0, "s_contact_gain", "a gain >= 0, logit per m");
  CheckOption(contact_offset >= 0.0, "s_contact_offset", "an offset >= 0, logit");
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
  r->Add("s_contact_points",
         &contact_points,
         "S contact gate: observed points the closing volume must hold, else S scores the grasp "
         "off the object (0: no gate)");
  r->Add("s_contact_gain", &contact_gain, "S contact gate: logit per m of gap to the object");
  r->Add("s_contact_offset", &contact_offset, "S contact gate: logit drop off the object");
}

void StabilityClassifier::GateByContact(const std::vector<Vector6d>& grasps,
                                        std::vector<double>* logits,
                                        std::vector<Vector6d>* gradients) const {
  if (contact_ == nullptr) return;
  for (size_t i = 0; i < grasps.size(); ++i) {
    Vector6d d_gap;
    const double gap = contact_->Gap(grasps[i], gradients != nullptr ? &d_gap : nullptr);
    if (gap <= 0.0) continue;
    const double network = (*logits)[i];
    // Off the object is off the object: the network's logit, if below 0, keeps its slope.
    (*logits)[i] = std::min(network, 0.0) - options_.contact_offset - options_.contact_gain * gap;
    if (gradients != nullptr) {
      if (network >= 0.0) (*gradients)[i].setZero();
      (*gradients)[i] -= options_.contact_gain * d_gap;
    }
  }
}

#ifdef GF_HAVE_TRAIN

bool StabilityClassifierAvailable() { return true; }

std::string StabilityModelGripper(const std::string& model_path) {
  return StabilityEvaluator::Load(model_path)->gripper_name();
}

StabilityClassifier::StabilityClassifier(const std::string& model_path,
                                         const GripperModel& gripper,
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
  if (evaluator_->gripper_name() != gripper.name) {
    throw InputError(model_path + ": the model was trained for gripper '" +
                     evaluator_->gripper_name() + "', but refine uses '" + gripper.name +
                     "' (pass --gripper " + evaluator_->gripper_name() + " or another model)");
  }
  if (options_.contact_points > 0) {
    contact_ = std::make_unique<const ClosingContact>(
        cloud_obj_, gripper.closing_volume, options_.contact_points);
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
  if (gradients == nullptr) {
    GateByContact(grasps, logits, nullptr);
    return;
  }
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
  GateByContact(grasps, logits, gradients);
}

#else  // no train stage in this build

bool StabilityClassifierAvailable() { return false; }

std::string StabilityModelGripper(const std::string& model_path) {
  throw std::runtime_error("classifier S (" + model_path +
                           "): this build has no train stage (gf_train); rebuild with train/");
}

StabilityClassifier::StabilityClassifier(const std::string& model_path,
                                         const GripperModel&,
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
