// Grasp candidates for one object: antipodal surface samples (ACRONYM / 6-DoF GraspNet style),
// uniform random poses around the object, and far negatives.
//
// Candidate i of an object is a pure function of (seed, object id, i): the candidate stream can be
// cut into chunks, shards or restarts anywhere without changing a single pose.
#pragma once

#include "core/gripper.h"
#include "core/mesh_query.h"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace gf {

class OptionRegistry;

struct CandidateOptions {
  int antipodal_per_object = 2000;  // antipodal candidates per object
  int random_per_object = 500;  // uniform poses in the object's box, grown by the gripper's reach
  int far_per_object = 50;      // uniform poses outside that box (easy negatives)
  // Antipodal: closing axis inside a cone of this half-angle around the surface normal (rad); 0
  // keeps it on the normal. Spreads candidates beyond the perfectly antipodal ones.
  double cone_angle = 0.1;
  // Antipodal: share of rolls snapped to one of 4 aligned angles (ACRONYM does this for 25 %).
  double aligned_roll_fraction = 0.25;
  // Antipodal: a surface point whose through-thickness exceeds the opening is skipped (it could
  // only collide); its slot is re-drawn from the same stream, up to this many times.
  int max_attempts = 20;
  int64_t PerObject() const {
    return int64_t{antipodal_per_object} + random_per_object + far_per_object;
  }
  void Check() const;
  void Register(OptionRegistry* registry);
};

enum class CandidateKind : uint8_t { kAntipodal = 0, kRandom = 1, kFar = 2 };

struct GraspCandidate {
  Eigen::Matrix4d T_obj_grasp;
  CandidateKind kind;
  int64_t index;  // position in the object's candidate stream
};

class CandidateSampler {
 public:
  CandidateSampler(const MeshQuery& object,
                   const GripperModel& gripper,
                   const CandidateOptions& options,
                   uint64_t seed,
                   const std::string& object_id);

  // Stream length: antipodal, then random, then far candidates.
  int64_t size() const { return options_.PerObject(); }
  // Candidate `index` of the stream; the same value whenever and wherever it is asked for.
  GraspCandidate Get(int64_t index) const;

 private:
  Eigen::Matrix4d Antipodal(Rng* rng) const;
  Eigen::Matrix4d Random(Rng* rng, bool far) const;

  const MeshQuery& object_;
  const GripperModel& gripper_;
  CandidateOptions options_;
  uint64_t seed_;
  uint64_t stream_;
  Eigen::Vector3d box_min_, box_max_;  // object bounds grown by the gripper's reach
};

}  // namespace gf
