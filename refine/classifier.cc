#include "refine/classifier.h"

#include "core/transform.h"

#include <cmath>

namespace gf {

Vector6d GraspCoordinates(const Eigen::Matrix4d& T_obj_grasp) {
  Vector6d g;
  g.head<3>() = T_obj_grasp.topRightCorner<3, 1>();
  g.tail<3>() = RotationToRpy(T_obj_grasp.topLeftCorner<3, 3>());
  return g;
}

Eigen::Matrix4d GraspPose(const Vector6d& g) {
  return MakeTransform(RpyToRotation(g.tail<3>()), g.head<3>());
}

std::array<Eigen::Matrix3d, 3> RpyDerivatives(const Eigen::Vector3d& rpy) {
  const double cr = std::cos(rpy.x()), sr = std::sin(rpy.x());
  const double cp = std::cos(rpy.y()), sp = std::sin(rpy.y());
  const double cy = std::cos(rpy.z()), sy = std::sin(rpy.z());
  Eigen::Matrix3d Rx, Ry, Rz, dRx, dRy, dRz;
  Rx << 1, 0, 0, 0, cr, -sr, 0, sr, cr;
  Ry << cp, 0, sp, 0, 1, 0, -sp, 0, cp;
  Rz << cy, -sy, 0, sy, cy, 0, 0, 0, 1;
  dRx << 0, 0, 0, 0, -sr, -cr, 0, cr, -sr;
  dRy << -sp, 0, cp, 0, 0, 0, -cp, 0, -sp;
  dRz << -sy, -cy, 0, cy, -sy, 0, 0, 0, 0;
  return {Rz * Ry * dRx, Rz * dRy * Rx, dRz * Ry * Rx};
}

Vector6d ChainToCoordinates(const Matrix34d& df_dT, const Vector6d& g) {
  Vector6d out;
  out.head<3>() = df_dT.col(3);
  const std::array<Eigen::Matrix3d, 3> dR = RpyDerivatives(g.tail<3>());
  for (int k = 0; k < 3; ++k) out[3 + k] = (df_dT.leftCols<3>().array() * dR[k].array()).sum();
  return out;
}

Eigen::Vector3d GraspCentre(const Vector6d& g,
                            double tcp_depth,
                            Eigen::Matrix<double, 3, 6>* dc_dg) {
  const Eigen::Matrix3d R = RpyToRotation(g.tail<3>());
  const Eigen::Vector3d offset(0.0, 0.0, tcp_depth);
  if (dc_dg != nullptr) {
    const std::array<Eigen::Matrix3d, 3> dR = RpyDerivatives(g.tail<3>());
    dc_dg->leftCols<3>().setIdentity();
    for (int k = 0; k < 3; ++k) dc_dg->col(3 + k) = dR[k] * offset;
  }
  return g.head<3>() + R * offset;
}

double Sigmoid(double logit) {
  if (logit >= 0.0) return 1.0 / (1.0 + std::exp(-logit));
  const double e = std::exp(logit);
  return e / (1.0 + e);
}

double LogSigmoid(double logit) {
  return logit >= 0.0 ? -std::log1p(std::exp(-logit)) : logit - std::log1p(std::exp(logit));
}

void AnalyticClassifier::Evaluate(const std::vector<Vector6d>& grasps,
                                  std::vector<double>* logits,
                                  std::vector<Vector6d>* gradients) const {
  logits->resize(grasps.size());
  if (gradients != nullptr) gradients->resize(grasps.size());
  for (size_t i = 0; i < grasps.size(); ++i) {
    const Vector6d d = grasps[i] - field_.mean;
    double logit = field_.offset + field_.slope.dot(d);
    Vector6d grad = field_.slope;
    for (int k = 0; k < 6; ++k) {
      if (field_.sigma[k] <= 0.0) continue;
      const double s2 = field_.sigma[k] * field_.sigma[k];
      logit -= 0.5 * d[k] * d[k] / s2;
      grad[k] -= d[k] / s2;
    }
    (*logits)[i] = logit;
    if (gradients != nullptr) (*gradients)[i] = grad;
  }
}

}  // namespace gf
