// Internals of DecomposeConvex shared by convex_decomposition.cc (surface, hulls, split and merge)
// and convex_decomposition_hacd.cc (simplification and HACD).
#pragma once

#include "datagen/convex_decomposition.h"

#include <Eigen/Core>

#include <vector>

namespace gf::convex_decomposition_internal {

// The welded mesh the decomposition works on, with the samples of the concavity measure: every
// vertex with its area-weighted normal, then every face centroid with the face normal. Vertex
// normals alone miss the walls of thin prisms (a fork's tines, the finger holes of scissors): there
// the big caps dominate the average and the ray leaves through the cap.
struct Surface {
  // The welded vertices, then any slab points added behind flat parts (not surface samples).
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3i> triangles;
  std::vector<Eigen::Vector3d> sample_points;   // the welded vertices, then one per triangle
  std::vector<Eigen::Vector3d> sample_normals;  // unit outward (zero for isolated vertices)
};

// HACD's clusters, as the cluster id of each of `surface`'s triangles. `diagonal`: of the mesh's
// bounding box, m. Throws std::runtime_error when HACD fails.
std::vector<int> HacdClusters(const Surface& surface,
                              const ConvexDecompositionOptions& options,
                              double diagonal);

}  // namespace gf::convex_decomposition_internal
