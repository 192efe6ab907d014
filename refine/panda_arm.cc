#include "refine/panda_arm.h"

#include "core/transform.h"

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>

namespace gf {
namespace {

constexpr double kTwoPi = 2.0 * kPi;

Eigen::Matrix3d RotX(double angle) {
  return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitX()).toRotationMatrix();
}
Eigen::Matrix3d RotZ(double angle) {
  return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

// RotX(alpha) of each joint's DH row, computed once: forward kinematics runs ~800 times per
// grasp in E's search.
const std::array<Eigen::Matrix3d, 7>& DhRotX() {
  static const std::array<Eigen::Matrix3d, 7> rotations = [] {
    std::array<Eigen::Matrix3d, 7> r;
    for (int i = 0; i < 7; ++i) r[i] = RotX(PandaArm::kDh[i].alpha);
    return r;
  }();
  return rotations;
}

// Modified DH link transform RotX(alpha)·TransX(a)·RotZ(q)·TransZ(d) of joint i.
Eigen::Matrix4d LinkTransform(int i, double q) {
  const PandaDh& dh = PandaArm::kDh[i];
  const Eigen::Matrix3d R = DhRotX()[i] * RotZ(q);
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = R;
  T.topRightCorner<3, 1>() = Eigen::Vector3d(dh.a, 0.0, 0.0) + R * Eigen::Vector3d(0, 0, dh.d);
  return T;
}

// The representative of `angle` (mod 2π) closest to the interval [lo, hi] (inside it if any is).
double WrapIntoLimits(double angle, double lo, double hi) {
  double best = angle;
  double best_excess = 1e300;
  const double base = lo + std::fmod(std::fmod(angle - lo, kTwoPi) + kTwoPi, kTwoPi);
  for (double candidate : {base - kTwoPi, base, base + kTwoPi}) {
    const double excess = std::max({0.0, candidate - hi, lo - candidate});
    if (excess < best_excess) {
      best_excess = excess;
      best = candidate;
    }
  }
  return best;
}

}  // namespace

Vector7d PandaArm::LowerLimits() {
  return (Vector7d() << -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973).finished();
}
Vector7d PandaArm::UpperLimits() {
  return (Vector7d() << 2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973).finished();
}
Vector7d PandaArm::ReadyPose() {
  return (Vector7d() << 0.0, -kPi / 4, 0.0, -3 * kPi / 4, 0.0, kPi / 2, kPi / 4).finished();
}

std::array<Eigen::Matrix4d, 8> PandaFrames(const Vector7d& q) {
  std::array<Eigen::Matrix4d, 8> frames;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  for (int i = 0; i < 7; ++i) {
    T = T * LinkTransform(i, q[i]);
    frames[i] = T;
  }
  Eigen::Matrix4d flange = Eigen::Matrix4d::Identity();
  flange(2, 3) = PandaArm::kFlangeOffset;
  frames[7] = T * flange;
  return frames;
}

Eigen::Matrix4d PandaForward(const Vector7d& q) { return PandaFrames(q)[7]; }

Eigen::Matrix4d FlangeFromHand(const Eigen::Matrix4d& T_base_hand) {
  Eigen::Matrix4d T_hand_flange = Eigen::Matrix4d::Identity();
  T_hand_flange.topLeftCorner<3, 3>() = RotZ(-PandaArm::kHandYaw);
  return T_base_hand * T_hand_flange;
}

Eigen::Matrix4d HandFromFlange(const Eigen::Matrix4d& T_base_flange) {
  Eigen::Matrix4d T_flange_hand = Eigen::Matrix4d::Identity();
  T_flange_hand.topLeftCorner<3, 3>() = RotZ(PandaArm::kHandYaw);
  return T_base_flange * T_flange_hand;
}

Matrix67d PandaJacobian(const Vector7d& q) { return PandaJacobian(PandaFrames(q)); }

Matrix67d PandaJacobian(const std::array<Eigen::Matrix4d, 8>& frames) {
  const Eigen::Vector3d p_end = frames[7].topRightCorner<3, 1>();
  Matrix67d J;
  for (int i = 0; i < 7; ++i) {
    const Eigen::Vector3d z = frames[i].block<3, 1>(0, 2);
    const Eigen::Vector3d p = frames[i].topRightCorner<3, 1>();
    J.block<3, 1>(0, i) = z.cross(p_end - p);
    J.block<3, 1>(3, i) = z;
  }
  return J;
}

double Manipulability(const Matrix67d& J) {
  const Eigen::Matrix<double, 6, 6> JJt = J * J.transpose();
  return std::sqrt(std::max(0.0, JJt.determinant()));
}

double Manipulability(const Vector7d& q) { return Manipulability(PandaJacobian(q)); }

double JointLimitViolation(const Vector7d& q, double margin) {
  const Vector7d lo = PandaArm::LowerLimits().array() + margin;
  const Vector7d hi = PandaArm::UpperLimits().array() - margin;
  double excess = 0.0;
  for (int i = 0; i < 7; ++i) excess += std::max({0.0, q[i] - hi[i], lo[i] - q[i]});
  return excess;
}

bool PandaInverseBranch(const Eigen::Matrix4d& T_base_flange,
                        double q7,
                        int branch,
                        const PandaIkOptions& options,
                        double q1_seed,
                        PandaIkSolution* solution) {
  const double d1 = PandaArm::kDh[0].d, d3 = PandaArm::kDh[2].d, a4 = PandaArm::kDh[3].a;
  const double d5 = PandaArm::kDh[4].d, a7 = PandaArm::kDh[6].a;
  const int elbow = (branch >> 2) & 1, wrist = (branch >> 1) & 1, shoulder = branch & 1;
  const Vector7d lo = PandaArm::LowerLimits(), hi = PandaArm::UpperLimits();
  if (!options.relaxed && (q7 < lo[6] || q7 > hi[6])) return false;

  // Frame 6 is known once q7 is fixed: R_0_6 = R_0_7 · R_6_7ᵀ, O6 = O7 − a7·x6.
  const Eigen::Matrix3d R_0_7 = T_base_flange.topLeftCorner<3, 3>();
  const Eigen::Vector3d o7 =
      T_base_flange.topRightCorner<3, 1>() - PandaArm::kFlangeOffset * R_0_7.col(2);
  const Eigen::Matrix3d R_0_6 = R_0_7 * (DhRotX()[6] * RotZ(q7)).transpose();
  const Eigen::Vector3d o6 = o7 - a7 * R_0_6.col(0);
  const Eigen::Vector3d w = Eigen::Vector3d(0, 0, d1) - o6;  // O6 → O2 (shoulder centre)
  const double l26 = w.norm();
  double reach_excess = 0.0;

  // q4 from the triangle O2-O4-O6: (a4² − d3·d5)·cos q4 + a4(d3 + d5)·sin q4 = (L24² + L46² −
  // L26²)/2.
  const double l24 = std::hypot(a4, d3), l46 = std::hypot(a4, d5);
  double cos_angle = (l24 * l24 + l46 * l46 - l26 * l26) / (2.0 * l24 * l46);
  if (cos_angle < -1.0) reach_excess += l26 - (l24 + l46);
  if (cos_angle > 1.0) reach_excess += std::abs(l24 - l46) - l26;
  cos_angle = std::clamp(cos_angle, -1.0, 1.0);
  const double phi = std::atan2(a4 * (d3 + d5), a4 * a4 - d3 * d5);
  const double q4 = elbow == 0 ? phi + std::acos(cos_angle) - kTwoPi : phi - std::acos(cos_angle);

  // q6: z5 = R_0_6·(sin q6, cos q6, 0) must make the angle with O6→O2 that q4 fixes.
  const double ux = a4 - a4 * std::cos(q4) - d3 * std::sin(q4);  // O6→O2 along x4
  const double c6 = a4 * std::sin(q4) - d3 * std::cos(q4) - d5;  // O6→O2 along y4 = z5
  const Eigen::Vector3d w6 = R_0_6.transpose() * w;
  const double rho = std::hypot(w6.x(), w6.y());
  if (rho < 1e-12 || ux < 1e-9) return false;
  double s6 = c6 / rho;
  if (std::abs(s6) > 1.0) reach_excess += (std::abs(s6) - 1.0) * rho;
  s6 = std::clamp(s6, -1.0, 1.0);
  const double psi = std::atan2(w6.y(), w6.x());
  double q6 = wrist == 0 ? std::asin(s6) - psi : kPi - std::asin(s6) - psi;
  q6 = WrapIntoLimits(q6, lo[5], hi[5]);

  // Frame 4: y4 = z5, z4 normal to the arm plane (which holds O2, O4 and O6).
  const Eigen::Vector3d z5 = R_0_6 * Eigen::Vector3d(std::sin(q6), std::cos(q6), 0.0);
  const Eigen::Vector3d z4_raw = -z5.cross(w);
  if (z4_raw.norm() < 1e-12) return false;
  Eigen::Matrix3d R_0_4;
  R_0_4.col(1) = z5;
  R_0_4.col(2) = z4_raw.normalized();
  R_0_4.col(0) = R_0_4.col(1).cross(R_0_4.col(2));

  // q1, q2, q3: R_0_3 = Rz(q1)·Ry(q2)·Rz(q3) (ZYZ Euler angles).
  const Eigen::Matrix3d R_0_3 = R_0_4 * (DhRotX()[3] * RotZ(q4)).transpose();
  const double sin_q2 = std::hypot(R_0_3(0, 2), R_0_3(1, 2));
  double q1, q2, q3;
  if (sin_q2 < 1e-9) {  // shoulder singularity: only q1 + q3 is determined
    q1 = q1_seed;
    q2 = 0.0;
    q3 = std::atan2(R_0_3(1, 0), R_0_3(0, 0)) - q1;
  } else if (shoulder == 0) {
    q1 = std::atan2(R_0_3(1, 2), R_0_3(0, 2));
    q2 = std::atan2(sin_q2, R_0_3(2, 2));
    q3 = std::atan2(R_0_3(2, 1), -R_0_3(2, 0));
  } else {
    q1 = std::atan2(-R_0_3(1, 2), -R_0_3(0, 2));
    q2 = -std::atan2(sin_q2, R_0_3(2, 2));
    q3 = std::atan2(-R_0_3(2, 1), R_0_3(2, 0));
  }

  // q5: Rz(q5) = RotX(π/2) · R_4_6 · Rz(−q6) · RotX(−π/2).
  const Eigen::Matrix3d N = RotX(kPi / 2) * R_0_4.transpose() * R_0_6 * RotZ(-q6) * RotX(-kPi / 2);
  const double q5 = std::atan2(N(1, 0), N(0, 0));

  PandaIkSolution out;
  out.branch = branch;
  out.q << WrapIntoLimits(q1, lo[0], hi[0]), q2, WrapIntoLimits(q3, lo[2], hi[2]), q4,
      WrapIntoLimits(q5, lo[4], hi[4]), q6, q7;
  out.reach_excess = reach_excess;
  out.limit_excess = JointLimitViolation(out.q);
  const std::array<Eigen::Matrix4d, 8> frames = PandaFrames(out.q);
  out.pose_error = (frames[7] - T_base_flange).cwiseAbs().maxCoeff();
  if (!std::isfinite(out.pose_error)) return false;
  if (reach_excess == 0.0 && out.pose_error > options.fk_tolerance) return false;  // wrong branch
  if (!options.relaxed && (reach_excess > 0.0 || out.limit_excess > 0.0)) return false;
  if (options.manipulability) out.manipulability = Manipulability(PandaJacobian(frames));
  *solution = out;
  return true;
}

std::vector<PandaIkSolution> PandaInverse(const Eigen::Matrix4d& T_base_flange,
                                          double q7,
                                          const PandaIkOptions& options,
                                          double q1_seed) {
  std::vector<PandaIkSolution> solutions;
  for (int branch = 0; branch < 8; ++branch) {
    PandaIkSolution solution;
    if (PandaInverseBranch(T_base_flange, q7, branch, options, q1_seed, &solution)) {
      solutions.push_back(solution);
    }
  }
  return solutions;
}

// Out-of-line definition of the constexpr table (needed before C++17 inline variables; harmless).
constexpr std::array<PandaDh, 7> PandaArm::kDh;

}  // namespace gf
