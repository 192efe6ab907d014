// Approximate convex decomposition of object meshes for the physics trials.
//
// Bullet simulates a moving concave object well only as a compound of convex hulls (GImpact is slow
// and not thread-safe to share). DecomposeConvex returns the hulls' points in the object frame:
//  1. a mesh whose concavity (below) is within `concavity` is convex enough: one hull;
//  2. otherwise HACD (Khaled Mamou's hierarchical approximate convex decomposition, shipped in
//     Debian's libbullet-extras-dev) over-segments a copy simplified to hacd_max_faces faces
//     (HACD's cost grows about quadratically with the face count: 30-150 s for a 4000-face
//     procedural mug unsimplified, under 2 s simplified), and each original face joins the cluster
//     of its nearest simplified face;
//  3. clusters still too concave are cut in two (recursively, across their widest spread): HACD
//     judges a cluster by its own surface only and keeps, e.g., a mug's whole outer wall as one
//     cluster whose hull fills the cup;
//  4. adjacent parts merge greedily, cheapest first, while the merged hull's concavity stays within
//     `concavity`, and further while there are more than max_hulls (HACD alone also over-segments,
//     e.g. a plain box into two); each hull keeps at most max_vertices_per_hull points.
// Concavity of a hull: the longest stretch of empty space it covers, measured from every surface
// sample inside it (vertices with their normals and face centroids with face normals, its own or
// any other part's) along the sample's outward normal to the hull boundary. It catches cavities,
// handles and the finger holes of flat objects. HACD was kept (rather than Bullet's
// ConvexDecomposition extra, which cuts by planes and left a bowl as 2 hulls); steps 3-4 are ours.
// Decomposing costs far more than a grasp trial, so each object is decomposed once and cached on
// disk (SaveHulls / LoadHulls, or DecomposeConvexCached).
//
// Determinism: the hulls depend only on (mesh, options); no step uses random numbers or threads.
#pragma once

#include "core/mesh.h"
#include "core/options.h"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace gf {

// One convex hull as its points (object frame, metres). The hull is their convex hull.
using HullPoints = std::vector<Eigen::Vector3d>;

struct ConvexDecompositionOptions {
  // Upper bound on the number of hulls. A thin-walled mug needs more than 16 to keep its cup empty;
  // simulation cost grows with the hulls near the fingers (24 µs/step for a 16-hull mug, 17 for one
  // hull).
  int max_hulls = 16;
  // Largest allowed concavity of a hull (m): how far the hull may stand off the surface it
  // replaces. Convex shapes give one hull at any value.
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
  // Hulls whose volume is below this fraction of the largest one are dropped: slivers only add
  // cost.
  double min_hull_volume_fraction = 1e-4;

  void Check() const;
  void Register(OptionRegistry* registry);
};

// Decomposes a closed mesh into at most options.max_hulls convex hulls, each with 4 to
// options.max_vertices_per_hull points. Throws std::runtime_error naming what went wrong when the
// mesh cannot be decomposed (empty, degenerate, HACD fails, no hull with volume remains); the
// caller reports and skips the object. Thread-safe (the HACD clustering itself is serialised, see
// the .cc).
std::vector<HullPoints> DecomposeConvex(const TriangleMesh& mesh,
                                        const ConvexDecompositionOptions& options);

// A 64-bit key of (mesh geometry, decomposition options, format version): a cache file written for
// a different key is stale.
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
