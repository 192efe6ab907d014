#include "core/transform.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace gf {

Eigen::Matrix4d MakeTransform(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = rotation;
  T.topRightCorner<3, 1>() = translation;
  return T;
}

Eigen::Matrix4d MakeTransform(const Eigen::Quaterniond& rotation,
                              const Eigen::Vector3d& translation) {
  return MakeTransform(rotation.normalized().toRotationMatrix(), translation);
}

Eigen::Matrix4d InvertRigid(const Eigen::Matrix4d& T_a_b) {
  const Eigen::Matrix3d R_b_a = T_a_b.topLeftCorner<3, 3>().transpose();
  return MakeTransform(R_b_a, -R_b_a * T_a_b.topRightCorner<3, 1>());
}

bool IsRigidTransform(const Eigen::Matrix4d& T, double tolerance) {
  if (!T.allFinite()) return false;
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > tolerance) {
    return false;
  }
  if (std::abs(R.determinant() - 1.0) > tolerance) return false;
  const Eigen::RowVector4d bottom = T.row(3);
  return (bottom - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() <= tolerance;
}

Pose7 TransformToPose7(const Eigen::Matrix4d& T) {
  Eigen::Quaterniond q(Eigen::Matrix3d(T.topLeftCorner<3, 3>()));
  q.normalize();
  // q and −q are the same rotation; a non-negative w makes the stored value unique.
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  Pose7 pose;
  pose << q.w(), q.x(), q.y(), q.z(), T(0, 3), T(1, 3), T(2, 3);
  return pose;
}

Eigen::Matrix4d Pose7ToTransform(const Pose7& pose) {
  const Eigen::Quaterniond q(pose[0], pose[1], pose[2], pose[3]);
  if (!(q.norm() > 1e-12) || !pose.allFinite()) {
    throw std::invalid_argument(
        "Pose7ToTransform: quaternion (w,x,y,z) must be finite and non-zero");
  }
  return MakeTransform(q, pose.tail<3>());
}

Eigen::Vector3d RotationToRpy(const Eigen::Matrix3d& R) {
  // R = Rz(y) Ry(p) Rx(r): R(2,0) = −sin p and |(R(0,0), R(1,0))| = cos p. atan2 of both stays
  // accurate near ±π/2, where asin(−R(2,0)) loses half the digits.
  const double cos_pitch = std::hypot(R(0, 0), R(1, 0));
  const double pitch = std::atan2(-R(2, 0), cos_pitch);
  double roll, yaw;
  if (cos_pitch > 1e-10) {
    roll = std::atan2(R(2, 1), R(2, 2));
    yaw = std::atan2(R(1, 0), R(0, 0));
  } else {
    // Gimbal lock: only roll ∓ yaw is defined; put it all in yaw.
    roll = 0.0;
    yaw = std::atan2(-R(0, 1), R(1, 1));
  }
  return {roll, pitch, yaw};
}

Eigen::Matrix3d RpyToRotation(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Matrix3d AxisAngleRotation(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

double RotationAngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double cos_angle = std::clamp(((a.transpose() * b).trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(cos_angle);
}

std::vector<double> TransformsToFlat(const std::vector<Eigen::Matrix4d>& transforms) {
  std::vector<double> flat(transforms.size() * 16);
  for (size_t i = 0; i < transforms.size(); ++i) {
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) flat[i * 16 + r * 4 + c] = transforms[i](r, c);
    }
  }
  return flat;
}

std::vector<Eigen::Matrix4d> FlatToTransforms(const std::vector<double>& flat) {
  if (flat.size() % 16 != 0) {
    throw std::invalid_argument("FlatToTransforms: size " + std::to_string(flat.size()) +
                                " is not a multiple of 16");
  }
  std::vector<Eigen::Matrix4d> transforms(flat.size() / 16);
  for (size_t i = 0; i < transforms.size(); ++i) {
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) transforms[i](r, c) = flat[i * 16 + r * 4 + c];
    }
  }
  return transforms;
}

std::vector<Pose7> TransformsToPose7(const std::vector<Eigen::Matrix4d>& transforms) {
  std::vector<Pose7> poses;
  poses.reserve(transforms.size());
  for (const Eigen::Matrix4d& T : transforms) poses.push_back(TransformToPose7(T));
  return poses;
}

std::vector<Eigen::Matrix4d> Pose7ToTransforms(const std::vector<Pose7>& poses) {
  std::vector<Eigen::Matrix4d> transforms;
  transforms.reserve(poses.size());
  for (const Pose7& pose : poses) transforms.push_back(Pose7ToTransform(pose));
  return transforms;
}

Eigen::Matrix3Xd TransformPoints(const Eigen::Matrix4d& T_a_b, const Eigen::Matrix3Xd& points_b) {
  return (T_a_b.topLeftCorner<3, 3>() * points_b).colwise() + T_a_b.topRightCorner<3, 1>();
}

}  // namespace gf
