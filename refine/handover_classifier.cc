#include "refine/handover_classifier.h"

#include "core/errors.h"
#include "core/options.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace gf {

void HandoverOptions::Check() const {
  CheckOption(gain > 0.0, "h_gain", "a positive number (1/m)");
  CheckOption(threshold >= 0.0, "h_threshold", "a distance >= 0 m");
  CheckOption(
      reference == "centroid" || reference == "nearest", "h_reference", "centroid or nearest");
  CheckOption(softness > 0.0, "h_softness", "a distance > 0 m");
  for (const std::string& entry : category_parts) {
    const size_t colon = entry.find(':');
    CheckOption(colon != std::string::npos && colon > 0 && colon + 1 < entry.size(),
                "handover_parts",
                "category:part pairs, e.g. hammer:handle");
  }
}

void HandoverOptions::Register(OptionRegistry* r) {
  r->Add("h_gain", &gain, "H: C in p = sigmoid(C (|c_part - t_g| - p_th)), 1/m");
  r->Add("h_threshold", &threshold, "H: p_th, m");
  r->Add("h_reference",
         &reference,
         "H: distance to the part's centroid (the paper's) or to its nearest points");
  r->Add("h_softness", &softness, "H: temperature of the nearest points' soft minimum, m");
  r->Add("handover_part", &part, "H: the part the person takes (overrides handover_parts)");
  r->Add("handover_parts", &category_parts, "H: category:part pairs");
}

std::string HandoverOptions::PartFor(const std::string& category) const {
  if (!part.empty()) return part;
  for (const std::string& entry : category_parts) {
    const size_t colon = entry.find(':');
    if (entry.substr(0, colon) == category) return entry.substr(colon + 1);
  }
  return "";
}

HandoverClassifier::HandoverClassifier(const std::vector<Eigen::Vector3f>& points_obj,
                                       const std::vector<int32_t>& labels,
                                       const std::vector<std::string>& part_names,
                                       const std::string& part,
                                       double tcp_depth,
                                       const HandoverOptions& options)
    : tcp_depth_(tcp_depth), options_(options) {
  options_.Check();
  const auto it = std::find(part_names.begin(), part_names.end(), part);
  if (it == part_names.end()) {
    std::string known;
    for (const std::string& name : part_names) known += (known.empty() ? "" : ", ") + name;
    throw InputError("handover classifier: part '" + part + "' is not among the cloud's parts (" +
                     (known.empty() ? "none: the cloud has no part labels" : known) + ")");
  }
  const int label = static_cast<int>(it - part_names.begin());
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < points_obj.size() && i < labels.size(); ++i) {
    if (labels[i] != label) continue;
    sum += points_obj[i].cast<double>();
    if (options_.reference == "nearest") part_obj_.push_back(points_obj[i].cast<double>());
    ++part_points_;
  }
  if (part_points_ == 0) {
    throw InputError("handover classifier: no point of the cloud is labelled '" + part + "'");
  }
  centroid_ = sum / part_points_;
}

double HandoverClassifier::PartDistance(const Eigen::Vector3d& c_obj,
                                        Eigen::Vector3d* gradient) const {
  const auto unit = [](const Eigen::Vector3d& v, double norm) {
    return norm > 1e-12 ? Eigen::Vector3d(v / norm) : Eigen::Vector3d::Zero();
  };
  if (options_.reference == "centroid") {
    const Eigen::Vector3d offset = c_obj - centroid_;
    const double distance = offset.norm();
    *gradient = unit(offset, distance);
    return distance;
  }
  // Soft minimum d = −τ log Σ exp(−dᵢ/τ), shifted by the hard minimum so no term underflows all at
  // once; ∂d/∂c = Σ wᵢ ∂dᵢ/∂c with wᵢ the softmax of −dᵢ/τ. Two passes over the part's points
  // (the minimum, then the sums), so the flow's inner loop allocates nothing.
  const double tau = options_.softness;
  double nearest = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& p : part_obj_) nearest = std::min(nearest, (c_obj - p).norm());
  double total = 0.0;
  Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : part_obj_) {
    const double distance = (c_obj - p).norm();
    const double w = std::exp(-(distance - nearest) / tau);
    total += w;
    weighted += w * unit(c_obj - p, distance);
  }
  *gradient = weighted / total;
  return nearest - tau * std::log(total);
}

void HandoverClassifier::Evaluate(const std::vector<Vector6d>& grasps,
                                  std::vector<double>* logits,
                                  std::vector<Vector6d>* gradients) const {
  logits->resize(grasps.size());
  if (gradients != nullptr) gradients->resize(grasps.size());
  for (size_t i = 0; i < grasps.size(); ++i) {
    Eigen::Matrix<double, 3, 6> dc_dg;
    Eigen::Vector3d dd_dc;
    const double distance = PartDistance(GraspCentre(grasps[i], tcp_depth_, &dc_dg), &dd_dc);
    (*logits)[i] = options_.gain * (distance - options_.threshold);
    if (gradients != nullptr) (*gradients)[i] = options_.gain * dc_dg.transpose() * dd_dc;
  }
}

}  // namespace gf
