// H: is the grasp suitable for handing the object over? Part-aware: the robot should hold the
// object away from the part a person takes (the handle of a hammer or a spatula).
//
// p = σ(C·(‖c_part − t_g‖ − p_th)), with c_part the centroid of the cloud points labelled with
// the person's part and t_g the grasp centre (the TCP between the pads, grasp frame z =
// tcp_depth), both in metres; the paper's p_th = 0.04 m; C = 100 /m by default, so the logit moves
// by 1 per centimetre (p = 0.018 on the part's centroid, 0.5 at 4 cm, 0.98 at 8 cm).
#pragma once

#include "refine/classifier.h"

#include <Eigen/Core>

#include <map>
#include <string>
#include <vector>

namespace gf {

class OptionRegistry;

struct HandoverOptions {
  double gain = 100.0;      // C, 1/m
  double threshold = 0.04;  // p_th, m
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
  int part_points() const { return part_points_; }

 private:
  std::string name_ = "H";
  Eigen::Vector3d centroid_ = Eigen::Vector3d::Zero();
  int part_points_ = 0;
  double tcp_depth_;
  HandoverOptions options_;
};

}  // namespace gf
