// The ways an object can rest on a table: the faces of its convex hull on which it stands stably
// (its centre of mass above the face), with the quasi-static probability of landing on each — the
// share of directions, seen from the centre of mass, that pass through the face. The robot protocol
// of gf-evaluate draws its table placements from them, lying poses included.
#pragma once

#include "core/mesh.h"

#include <Eigen/Core>

#include <vector>

namespace gf {

struct RestingPose {
  // Turns the object frame so that the face lies on the table, facing down: R_rest_obj · n = −z.
  Eigen::Matrix3d R_rest_obj = Eigen::Matrix3d::Identity();
  Eigen::Vector3d normal_obj = -Eigen::Vector3d::UnitZ();  // the face's outward normal
  double probability = 0.0;                                // among the stable faces, sums to 1
};

// Stable resting poses, most probable first; faces with a probability under `min_probability`
// are dropped (slivers of a curved hull) and the rest renormalised. The object's mass is taken as
// uniform over its (closed) mesh. Throws std::invalid_argument for a mesh without volume.
std::vector<RestingPose> StableRestingPoses(const TriangleMesh& mesh, double min_probability = 0.0);

// The centre of mass of a closed mesh of uniform density (signed tetrahedra).
Eigen::Vector3d VolumeCentroid(const TriangleMesh& mesh);

}  // namespace gf
