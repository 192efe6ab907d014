// H: is the grasp suitable for handing the object over? Part-aware: the robot should hold the
// object away from the part a person takes (the handle of a hammer or a spatula).
//
// p = σ(C·(d − p_th)), with d the distance from t_g, the grasp centre (the TCP between the pads,
// grasp frame z = tcp_depth), to the cloud points labelled with the person's part, in metres;
// C = 100 /m by default, so the logit moves by 1 per centimetre.
// - reference "centroid": d = ‖c_part − t_g‖ to the part's centroid, with the paper's p_th =
//   0.04 m (p = 0.018 on the centroid, 0.5 at 4 cm, 0.98 at 8 cm). On a long handle a grasp 5 cm
//   along it from the centroid is still on it, yet H calls it away.
// - reference "nearest": d = a soft minimum over the part's points (temperature `softness`), so H
//   rises only off the part, whatever its length; its gradient points away from the nearest points.
#pragma once

#include "refine/classifier.h"

#include <Eigen/Core>

#include <map>
#include <string>
#include <vector>

namespace gf {

class OptionRegistry;

struct HandoverOptions {
  double gain = 100.0;                 // C, 1/m
  double threshold = 0.04;             // p_th, m
  std::string reference = "centroid";  // "centroid" (the paper's) or "nearest"
  double softness = 0.005;             // m, the soft minimum's temperature (reference nearest)
  // The part the person takes; empty: by category from `category_parts`.
  std::string part;
  // "category:part" pairs; the default names the handle for hammer and spatula.
  std::vector<std::string> category_parts = {"hammer:handle", "spatula:handle"};
  void Check() const;
  void Register(OptionRegistry* registry);
  // The part for a category: `part` when set, else the category's entry; "" when none.
  std::string PartFor(const std::string& category) const;
};

class HandoverClassifier : public GraspClassifier {
 public:
  // points_obj / labels / part_names as in core/observation_file.h. Throws InputError when the part
  // is unknown or no point carries its label.
  HandoverClassifier(const std::vector<Eigen::Vector3f>& points_obj,
                     const std::vector<int32_t>& labels,
                     const std::vector<std::string>& part_names,
                     const std::string& part,
                     double tcp_depth,
                     const HandoverOptions& options);
  const std::string& name() const override { return name_; }
  void Evaluate(const std::vector<Vector6d>& grasps,
                std::vector<double>* logits,
                std::vector<Vector6d>* gradients) const override;
  const Eigen::Vector3d& part_centroid() const { return centroid_; }
  // d (see the header comment) at the grasp centre c_obj, and ∂d/∂c.
  double PartDistance(const Eigen::Vector3d& c_obj, Eigen::Vector3d* gradient) const;
  int part_points() const { return part_points_; }

 private:
  std::string name_ = "H";
  Eigen::Vector3d centroid_ = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> part_obj_;  // the part's points (reference nearest)
  int part_points_ = 0;
  double tcp_depth_;
  HandoverOptions options_;
};

}  // namespace gf
