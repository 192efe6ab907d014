// The interface every GraspFlow classifier implements: the logit of p(c = 1 | g, o) and its
// gradient with respect to the grasp.
//
// Grasp coordinates g = (t, rpy): the translation of T_obj_grasp (m) and its roll-pitch-yaw angles
// (rad, R = Rz·Ry·Rx, core/transform.h) — the paper's "Euler" parameterisation. The flow keeps
// the angles unwrapped while it moves them; any g maps to a valid pose.
#pragma once

#include <Eigen/Core>

#include <array>
#include <string>
#include <vector>

namespace gf {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix34d = Eigen::Matrix<double, 3, 4>;

Vector6d GraspCoordinates(const Eigen::Matrix4d& T_obj_grasp);
Eigen::Matrix4d GraspPose(const Vector6d& g);
// dR/d(roll), dR/d(pitch), dR/d(yaw) at rpy.
std::array<Eigen::Matrix3d, 3> RpyDerivatives(const Eigen::Vector3d& rpy);
// d f / d g from d f / d (top 3×4 block of T, as a matrix) at g.
Vector6d ChainToCoordinates(const Matrix34d& df_dT, const Vector6d& g);
// The grasp centre (TCP, between the pads) in the object frame, and its derivative d c / d g.
Eigen::Vector3d GraspCentre(const Vector6d& g,
                            double tcp_depth,
                            Eigen::Matrix<double, 3, 6>* dc_dg);

double Sigmoid(double logit);
// log σ(l), stable for any l.
double LogSigmoid(double logit);

class GraspClassifier {
 public:
  virtual ~GraspClassifier() = default;
  // "S", "E", "H", or a test field's name.
  virtual const std::string& name() const = 0;
  // Fills (*logits)[i] = logit p(c = 1 | grasps[i], o) and, when `gradients` is not null,
  // (*gradients)[i] = d logit / d g. Must be safe to call from several threads at once.
  virtual void Evaluate(const std::vector<Vector6d>& grasps,
                        std::vector<double>* logits,
                        std::vector<Vector6d>* gradients) const = 0;
  // A classifier whose score falls off a cliff at the edge of a set — E: a grasp the arm cannot
  // reach scores ≤ −K_u however close it is to a reachable one — says so here, so that the flow
  // can keep grasps that are inside the set from stepping out (FlowOptions::constrain): a gradient
  // sees slopes, not cliffs. Default: no such set.
  virtual bool HasFeasibleSet() const { return false; }
  // (*inside)[i] = 1 when grasps[i] is in the set; called only when HasFeasibleSet().
  virtual void Feasible(const std::vector<Vector6d>& grasps, std::vector<char>* inside) const {
    inside->assign(grasps.size(), 1);
  }
  // For grasps outside the set: the gradient of how far outside each one is (pointing outward;
  // zero where the edge has no slope), so that the flow can slide a step along the edge
  // (FlowOptions::boundary "slide"). The score's own gradient will not do: E's mixes in ω's.
  virtual void ExitGradients(const std::vector<Vector6d>& grasps,
                             std::vector<Vector6d>* gradients) const {
    gradients->assign(grasps.size(), Vector6d::Zero());
  }
};

// A known logistic field, for tests, calibration and benchmarks: logit(g) = offset + wᵀ(g − μ)
// − ½ Σ_k ((g_k − μ_k)/σ_k)² (a σ_k ≤ 0 drops the quadratic term of coordinate k).
struct LogisticField {
  std::string name = "A";
  double offset = 0.0;
  Vector6d mean = Vector6d::Zero();
  Vector6d slope = Vector6d::Zero();
  Vector6d sigma = Vector6d::Constant(-1.0);
};

class AnalyticClassifier : public GraspClassifier {
 public:
  explicit AnalyticClassifier(LogisticField field) : field_(std::move(field)) {}
  const std::string& name() const override { return field_.name; }
  void Evaluate(const std::vector<Vector6d>& grasps,
                std::vector<double>* logits,
                std::vector<Vector6d>* gradients) const override;

 private:
  LogisticField field_;
};

}  // namespace gf
