#include "datagen/candidates.h"

#include "core/options.h"
#include "core/rng.h"
#include "core/transform.h"

#include <cmath>

namespace gf {

void CandidateOptions::Check() const {
  CheckOption(antipodal_per_object >= 0, "antipodal", "a count >= 0");
  CheckOption(random_per_object >= 0, "random", "a count >= 0");
  CheckOption(far_per_object >= 0, "far", "a count >= 0");
  CheckOption(antipodal_per_object + random_per_object + far_per_object > 0,
              "antipodal",
              "at least one candidate per object in total");
  CheckOption(cone_angle >= 0.0 && cone_angle < kPi / 2, "cone_angle", "an angle in [0, pi/2) rad");
  CheckOption(aligned_roll_fraction >= 0.0 && aligned_roll_fraction <= 1.0,
              "aligned_roll_fraction",
              "a fraction in [0, 1]");
  CheckOption(max_attempts >= 1, "max_attempts", "a count >= 1");
}

void CandidateOptions::Register(OptionRegistry* r) {
  r->Add("antipodal", &antipodal_per_object, "antipodal candidates per object");
  r->Add("random", &random_per_object, "uniform random candidates per object (around it)");
  r->Add("far", &far_per_object, "far negative candidates per object");
  r->Add("cone_angle", &cone_angle, "antipodal closing-axis spread around the normal, rad");
  r->Add("aligned_roll_fraction",
         &aligned_roll_fraction,
         "share of antipodal rolls snapped to 90 deg steps");
  r->Add(
      "max_attempts", &max_attempts, "antipodal re-draws when a point is thicker than the opening");
}

CandidateSampler::CandidateSampler(const MeshQuery& object,
                                   const GripperModel& gripper,
                                   const CandidateOptions& options,
                                   uint64_t seed,
                                   const std::string& object_id)
    : object_(object),
      gripper_(gripper),
      options_(options),
      seed_(seed),
      stream_(HashString(object_id)) {
  options_.Check();
  const double reach = gripper.fingertip_depth;
  box_min_ = object.properties().bbox_min - Eigen::Vector3d::Constant(reach);
  box_max_ = object.properties().bbox_max + Eigen::Vector3d::Constant(reach);
}

GraspCandidate CandidateSampler::Get(int64_t index) const {
  if (index < 0 || index >= size())
    throw std::out_of_range("CandidateSampler::Get: index out of range");
  Rng rng(seed_, stream_, static_cast<uint64_t>(index));
  if (index < options_.antipodal_per_object) {
    return {Antipodal(&rng), CandidateKind::kAntipodal, index};
  }
  const bool far = index >= int64_t{options_.antipodal_per_object} + options_.random_per_object;
  return {Random(&rng, far), far ? CandidateKind::kFar : CandidateKind::kRandom, index};
}

Eigen::Matrix4d CandidateSampler::Antipodal(Rng* rng) const {
  const double depth_min =
      gripper_.closing_volume.center.z() - 0.5 * gripper_.closing_volume.size.z();
  const double depth_max = gripper_.fingertip_depth;
  SurfaceSample sample{};
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
  for (int attempt = 0; attempt < options_.max_attempts; ++attempt) {
    sample = object_.SampleSurface(rng);
    // Tilt the inward ray inside the cone (uniform over the cap's solid angle).
    Eigen::Vector3d direction = -sample.normal;
    if (options_.cone_angle > 0.0) {
      const double cos_tilt = 1.0 - rng->Uniform() * (1.0 - std::cos(options_.cone_angle));
      const double phi = rng->Uniform(0.0, 2.0 * kPi);
      const Eigen::Vector3d helper =
          std::abs(direction.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
      const Eigen::Vector3d u = direction.cross(helper).normalized();
      const Eigen::Vector3d v = direction.cross(u);
      const double sin_tilt = std::sqrt(std::max(0.0, 1.0 - cos_tilt * cos_tilt));
      direction = cos_tilt * direction + sin_tilt * (std::cos(phi) * u + std::sin(phi) * v);
    }
    // Start just inside the surface so the entry face itself is not hit again.
    const Eigen::Vector3d start = sample.point + 1e-6 * direction;
    const std::optional<RayHit> exit = object_.FirstHit(start, direction, 1.0);
    const Eigen::Vector3d far_point = exit ? exit->point : sample.point;
    axis = direction;
    center = 0.5 * (sample.point + far_point);
    const double width = (far_point - sample.point).norm();
    if (width <= gripper_.max_opening) break;
  }
  double roll = rng->Uniform(0.0, 2.0 * kPi);
  if (rng->Uniform() < options_.aligned_roll_fraction)
    roll = 0.5 * kPi * std::floor(roll / (0.5 * kPi));
  const double depth = rng->Uniform(depth_min, depth_max);
  return GraspFromClosingAxis(center, axis, roll, depth);
}

Eigen::Matrix4d CandidateSampler::Random(Rng* rng, bool far) const {
  const Eigen::Matrix3d R = rng->UniformRotation().toRotationMatrix();
  Eigen::Vector3d t;
  if (!far) {
    for (int k = 0; k < 3; ++k) t[k] = rng->Uniform(box_min_[k], box_max_[k]);
  } else {
    // On a shell 1–2 reaches beyond the grown box: the gripper cannot touch the object from there.
    const Eigen::Vector3d centre = 0.5 * (box_min_ + box_max_);
    const double radius = 0.5 * (box_max_ - box_min_).norm() + gripper_.fingertip_depth;
    t = centre + rng->Uniform(radius, 2.0 * radius) * rng->UnitVector();
  }
  return MakeTransform(R, t);
}

}  // namespace gf
