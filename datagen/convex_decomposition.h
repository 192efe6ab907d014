// Approximate convex decomposition of object meshes for the physics trials.
//
// Bullet simulates a moving concave object well only as a compound of convex hulls (GImpact is slow
// and not thread-safe to share). DecomposeConvex returns the hulls' points in the object frame:
//  1. a mesh whose concavity (below) is within `concavity` is convex enough: one hull;
//  2. otherwise HACD (Khaled Mamou's hierarchical approximate convex decomposition, shipped in
//     Debian's libbullet-extras-dev) clusters the faces of a copy simplified to at most
//     hacd_max_faces faces (HACD's cost grows about quadratically with the face count: a 4000-face
//     procedural mug takes 30-150 s unsimplified), each original face joins the cluster of its
//     nearest simplified face,
//  3. then hulls are merged greedily, cheapest first, while the merged hull's concavity stays within
//     `concavity` or there are more than max_hulls (HACD alone over-segments, e.g. a plain box into
//     two), and each hull is reduced to max_vertices_per_hull points.
// Concavity of a hull w.r.t. a set of surface vertices: the largest distance from a vertex, along its
// outward normal, to the hull's boundary (HACD's measure). It catches cavities, handles and the finger
// holes of flat objects, which a plain distance-to-hull test misses.
// Decomposing costs far more than a grasp trial, so each object is decomposed once and cached on disk
// (SaveHulls / LoadHulls, or DecomposeConvexCached).
//
// Determinism: the hulls depend only on (mesh, options); no step uses random numbers or threads.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/options.h"

namespace gf {

// One convex hull as its points (object frame, metres). The hull is their convex hull.
using HullPoints = std::vector<Eigen::Vector3d>;

struct ConvexDecompositionOptions {
  // Upper bound on the number of hulls; simulation cost grows roughly linearly with it.
  int max_hulls = 16;
  // Largest allowed concavity of a hull (m): how far the hull may stand off the surface it replaces.
  // Convex shapes give one hull at any value.
  double concavity = 0.004;
  // Points kept per hull (the ones that keep the most volume, by HACD's incremental hull).
  int max_vertices_per_hull = 32;
  // HACD runs on a copy simplified (CGAL edge collapse) to at most this many faces ...
  int hacd_max_faces = 600;
  // ... and stops merging at this many clusters (or earlier at `concavity`); the greedy merge takes
  // over from there, judging hulls by all the surface they swallow, not only their own.
  int hacd_clusters = 64;
  // HACD's compactness weight (its alpha): favours round clusters over long thin ones.
  double compacity_weight = 0.1;
  // HACD's volume weight (its beta).
  double volume_weight = 0.0;
  // Hulls whose volume is below this fraction of the largest one are dropped: slivers only add cost.
  double min_hull_volume_fraction = 1e-4;

  void Check() const;
  void Register(OptionRegistry* registry);
};

// Decomposes a closed mesh into at most options.max_hulls convex hulls, each with 4 to
// options.max_vertices_per_hull points. Throws std::runtime_error naming what went wrong when the mesh
// cannot be decomposed (empty, degenerate, HACD fails, no hull with volume remains); the caller reports
// and skips the object. Thread-safe (the HACD clustering itself is serialised, see the .cc).
std::vector<HullPoints> DecomposeConvex(const TriangleMesh& mesh,
                                        const ConvexDecompositionOptions& options);

// A 64-bit key of (mesh geometry, decomposition options, format version): a cache file written for a
// different key is stale.
uint64_t DecompositionKey(const TriangleMesh& mesh, const ConvexDecompositionOptions& options);

// Binary hull cache ("GFHULLS" format, little-endian, checksummed). Written atomically
// (core/file_utils.h AtomicFile), so a cache file that exists is complete.
void SaveHulls(const std::string& path, const std::vector<HullPoints>& hulls, uint64_t key = 0);
// Throws InputError (core/json_utils.h) naming the file for a missing, truncated or corrupted file.
// `key`, when not null, receives the key the file was written with.
std::vector<HullPoints> LoadHulls(const std::string& path, uint64_t* key = nullptr);

// Loads `cache_path` when it exists and was written for DecompositionKey(mesh, options); otherwise
// (absent, stale or corrupt) decomposes and rewrites it. An empty cache_path just decomposes.
std::vector<HullPoints> DecomposeConvexCached(const TriangleMesh& mesh,
                                              const ConvexDecompositionOptions& options,
                                              const std::string& cache_path);

}  // namespace gf
