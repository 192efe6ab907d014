// Approximate convex decomposition of object meshes for the physics trials.
//
// Bullet simulates a moving concave object well only as a compound of convex hulls (GImpact is slow
// and not thread-safe to share). DecomposeConvex runs HACD (Khaled Mamou's hierarchical approximate
// convex decomposition, shipped in Debian's libbullet-extras-dev) on the mesh and returns the hulls'
// points in the object frame. Decomposing costs far more than a grasp trial, so each object is
// decomposed once and cached on disk (SaveHulls / LoadHulls, or DecomposeConvexCached).
//
// Determinism: the hulls depend only on (mesh, options); HACD itself is deterministic and no random
// numbers are used.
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
  // Upper bound on the number of hulls; simulation cost grows roughly linearly with it. When HACD's
  // concavity criterion leaves more, it is re-run to merge down to this many.
  int max_hulls = 8;
  // Largest allowed concavity of a hull (m): how far the hull may stand off the surface it replaces.
  // Convex shapes give one hull at any value.
  double concavity = 0.004;
  // Points kept per hull (HACD picks the ones that preserve the hull's volume best).
  int max_vertices_per_hull = 32;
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
// and skips the object. Thread-safe (calls into HACD are serialised, see the .cc).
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
