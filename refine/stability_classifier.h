// S: the trained stability network (train/stability_evaluator.h) behind the classifier interface.
// Built only when the train stage is (GF_HAVE_TRAIN); the header stays torch-free.
//
// Two gradients. "autograd" differentiates the network through the gripper control points with
// the sampling and grouping held fixed. But farthest-point sampling and ball query regroup as the
// control points move, so the logit is only piecewise smooth: along a line it jumps by ~0.3–0.5
// every few millimetres, and the autograd slope at a point (a few logit/m on the demo model) says
// little about the centimetre-scale trend the flow should follow (e.g. −3 logit/m at a grasp whose
// logit falls from 1.1 to −1.6 two centimetres further along the approach). "smoothed" (the
// default) takes central differences of the full network, regrouping included, at ±h in each of
// the six coordinates: the slope of the logit averaged over a box of ±h, at 12 forward passes a
// grasp (about 4× the cost of autograd's forward and backward pass).
//
// Two scores. A central difference along coordinate k is exactly the derivative of the logit
// averaged over [g − h, g + h] along k, so the smoothed flow climbs a box-averaged logit. "box"
// (the default) scores a grasp by that function too — the mean logit of g and its 12 neighbours,
// the same 13 forward passes the gradient takes, so a flow step costs nothing more — and the flow,
// its best iterate and every ranking by S then agree on one function: how well the
// neighbourhood of ±5 mm and ±3° around the grasp holds, which is what a robot that places the
// hand a few millimetres off needs. "point" is the network at g alone (one pass).
//
// The contact gate (`contact_points` > 0, refine/closing_contact.h): a grasp whose closing volume
// holds fewer than that many cloud points closes on air, and S then scores
// min(l, 0) − K_u − K_c·gap (gap: how far the volume is from the object), as E scores a grasp the
// arm cannot reach: the ranking, the flow's best iterate and the product all see it, and the gap's
// gradient pulls a grasp back onto the object. It is not a feasible set of the flow
// (FlowOptions::constrain): the flow scales the gradient of a classifier whose set a grasp is in,
// and S is the classifier that steers (README, *Twelfth session*).
#pragma once

#include "core/gripper.h"
#include "refine/classifier.h"
#include "refine/closing_contact.h"

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace gf {

class StabilityEvaluator;
class OptionRegistry;

struct StabilityOptions {
  std::string gradient = "smoothed";     // smoothed | autograd
  double smoothing_translation = 0.005;  // h for the translation, m
  double smoothing_rotation = 0.05;      // h for the Euler angles, rad
  // box | point (see the top of this file); box needs the smoothed gradient. Chosen on training
  // objects (docs/refine.md, *The box score*).
  std::string score = "box";
  // The contact gate: cloud points the closing volume must hold (0: no gate); K_c, logit per m
  // of gap; K_u, the drop at the edge (E's default: p ≤ σ(−5) off the object).
  int contact_points = 1;
  double contact_gain = 100.0;
  double contact_offset = 5.0;
  // Workers over the network's micro-batches (0: all cores); RunRefine sets it from --threads and
  // keeps libtorch single-threaded, so the result does not depend on it.
  int threads = 1;
  // h of coordinate k of g = (t, rpy).
  double SmoothingStep(int k) const { return k < 3 ? smoothing_translation : smoothing_rotation; }
  // Cost of one gradient in forward passes of the network: the grasp and its 12 neighbours when
  // smoothed; a forward and a backward pass with autograd (the paper's 135 MH iterations against
  // 50 flow steps, 2.7×). Metropolis–Hastings at equal compute uses it.
  double ForwardPassesPerGradient() const { return gradient == "smoothed" ? 13.0 : 2.7; }
  void Check() const;
  void Register(OptionRegistry* registry);
};

// True when this build has the train stage (and so the S classifier).
bool StabilityClassifierAvailable();
// The name of the gripper the stability model at `model_path` was trained for (throws InputError
// naming the file when it is not a stability model; std::runtime_error without the train stage).
std::string StabilityModelGripper(const std::string& model_path);

class StabilityClassifier : public GraspClassifier {
 public:
  // Loads the model (throws InputError naming the file) and checks that it was built for
  // `gripper` (throws InputError otherwise); the gate uses its closing volume. Throws
  // std::runtime_error when the build has no train stage.
  StabilityClassifier(const std::string& model_path,
                      const GripperModel& gripper,
                      std::vector<Eigen::Vector3f> cloud_obj,
                      const StabilityOptions& options = {});
  ~StabilityClassifier() override;
  const std::string& name() const override { return name_; }
  // logit = log(p / (1 − p)), the network's own (never rebuilt from p) at g or averaged over its
  // box, gated by contact; gradient as chosen by the options (see the top of this file), with
  // respect to (t, rpy).
  void Evaluate(const std::vector<Vector6d>& grasps,
                std::vector<double>* logits,
                std::vector<Vector6d>* gradients) const override;

 private:
  // Applies the contact gate to the network's logits (and gradients, when not null).
  void GateByContact(const std::vector<Vector6d>& grasps,
                     std::vector<double>* logits,
                     std::vector<Vector6d>* gradients) const;

  std::string name_ = "S";
  std::shared_ptr<const StabilityEvaluator> evaluator_;  // shared_ptr: fine while incomplete
  std::vector<Eigen::Vector3f> cloud_obj_;
  StabilityOptions options_;
  std::unique_ptr<const ClosingContact> contact_;  // null: no gate
};

}  // namespace gf
