// S: the trained stability network (train/stability_evaluator.h) behind the classifier interface.
// Built only when the train stage is (GF_HAVE_TRAIN); the header stays torch-free.
#pragma once

#include "refine/classifier.h"

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace gf {

class StabilityEvaluator;

// True when this build has the train stage (and so the S classifier).
bool StabilityClassifierAvailable();

class StabilityClassifier : public GraspClassifier {
 public:
  // Loads the model (throws InputError naming the file) and checks that it was built for
  // `gripper_name` (throws InputError otherwise). Throws std::runtime_error when the build has no
  // train stage.
  StabilityClassifier(const std::string& model_path,
                      const std::string& gripper_name,
                      std::vector<Eigen::Vector3f> cloud_obj);
  ~StabilityClassifier() override;
  const std::string& name() const override { return name_; }
  // logit = log(p / (1 − p)) (clamped to ±36 where p rounds to 0 or 1); gradient by autograd
  // through the gripper's control points, chained to (t, rpy).
  void Evaluate(const std::vector<Vector6d>& grasps,
                std::vector<double>* logits,
                std::vector<Vector6d>* gradients) const override;

 private:
  std::string name_ = "S";
  std::shared_ptr<const StabilityEvaluator> evaluator_;  // shared_ptr: fine while incomplete
  std::vector<Eigen::Vector3f> cloud_obj_;
};

}  // namespace gf
