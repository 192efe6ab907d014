// Rigid transforms and grasp poses.
//
// Conventions, used across every file boundary of the toolchain:
// - A pose is a 4×4 homogeneous matrix T_a_b that maps points from frame b into frame a
//   (p_a = T_a_b · p_b). A grasp is T_obj_grasp: the gripper frame expressed in the object frame.
// - Quaternions at file boundaries are stored (w, x, y, z). "Pose7" is (qw, qx, qy, qz, tx, ty,
// tz).
// - Euler angles are roll-pitch-yaw (r, p, y) about the fixed axes x, then y, then z, i.e.
//   R = Rz(y) · Ry(p) · Rx(r) — the URDF/ROS "rpy" and the "sxyz" convention of 6-DoF GraspNet.
// - Batches of poses are flat row-major arrays of N·16 doubles (N×4×4, as HDF5 stores them).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace gf {

// π to double precision; the one definition in the project (M_PI is POSIX, not C++17).
constexpr double kPi = 3.14159265358979323846;

using Pose7 = Eigen::Matrix<double, 7, 1>;

Eigen::Matrix4d MakeTransform(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation);
Eigen::Matrix4d MakeTransform(const Eigen::Quaterniond& rotation,
                              const Eigen::Vector3d& translation);
// Inverse of a rigid transform (uses the transpose of the rotation).
Eigen::Matrix4d InvertRigid(const Eigen::Matrix4d& T_a_b);

// True when the top-left block is a rotation (orthonormal, det +1) within `tolerance` and the
// bottom row is (0, 0, 0, 1).
bool IsRigidTransform(const Eigen::Matrix4d& T, double tolerance = 1e-6);

Pose7 TransformToPose7(const Eigen::Matrix4d& T);
// The quaternion is normalised; a zero quaternion throws std::invalid_argument.
Eigen::Matrix4d Pose7ToTransform(const Pose7& pose);

// Roll-pitch-yaw as documented above; yaw and roll in (−π, π], pitch in [−π/2, π/2].
Eigen::Vector3d RotationToRpy(const Eigen::Matrix3d& rotation);
Eigen::Matrix3d RpyToRotation(const Eigen::Vector3d& rpy);

// Rotation about a unit axis by `angle` radians (right-handed).
Eigen::Matrix3d AxisAngleRotation(const Eigen::Vector3d& axis, double angle);
// Geodesic angle between two rotations, in [0, π].
double RotationAngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

// Batched conversions. Flat arrays are row-major: element (i, r, c) is at i·16 + r·4 + c.
std::vector<double> TransformsToFlat(const std::vector<Eigen::Matrix4d>& transforms);
std::vector<Eigen::Matrix4d> FlatToTransforms(const std::vector<double>& flat);
std::vector<Pose7> TransformsToPose7(const std::vector<Eigen::Matrix4d>& transforms);
std::vector<Eigen::Matrix4d> Pose7ToTransforms(const std::vector<Pose7>& poses);

// Applies T_a_b to points given in frame b (3×N in, 3×N out).
Eigen::Matrix3Xd TransformPoints(const Eigen::Matrix4d& T_a_b, const Eigen::Matrix3Xd& points_b);

}  // namespace gf
