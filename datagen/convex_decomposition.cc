#include "datagen/convex_decomposition.h"

#include "datagen/convex_decomposition_internal.h"

#include <Eigen/Eigenvalues>
#include <HACD/hacdHACD.h>
#include <LinearMath/btConvexHullComputer.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

namespace gf {
namespace {

using convex_decomposition_internal::HacdClusters;
using convex_decomposition_internal::Surface;

// Merges bit-identical vertices: HACD builds its dual graph from shared vertex indices, and a mesh
// with split vertices would fall apart into one cluster per triangle.
Surface Weld(const TriangleMesh& mesh) {
  auto less = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  };
  std::map<Eigen::Vector3d, int, decltype(less)> index_of(less);
  Surface surface;
  std::vector<int> remap(mesh.vertices.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d& v = mesh.vertices[i];
    if (!v.allFinite()) throw std::runtime_error("convex decomposition: non-finite vertex");
    auto [it, inserted] = index_of.emplace(v, static_cast<int>(surface.points.size()));
    if (inserted) surface.points.push_back(v);
    remap[i] = it->second;
  }
  std::vector<Eigen::Vector3d> vertex_normals(surface.points.size(), Eigen::Vector3d::Zero());
  std::vector<Eigen::Vector3d> face_normals;
  for (const Eigen::Vector3i& f : mesh.faces) {
    const Eigen::Vector3i t(remap.at(f[0]), remap.at(f[1]), remap.at(f[2]));
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;  // degenerate after welding
    const Eigen::Vector3d n = (surface.points[t[1]] - surface.points[t[0]])
                                  .cross(surface.points[t[2]] - surface.points[t[0]]);
    if (!(n.norm() > 0.0)) continue;
    surface.triangles.push_back(t);
    face_normals.push_back(n.normalized());
    for (int k = 0; k < 3; ++k) vertex_normals[t[k]] += n;
  }
  surface.sample_points = surface.points;
  for (Eigen::Vector3d& n : vertex_normals) {
    if (n.norm() > 0.0) n.normalize();
  }
  surface.sample_normals = std::move(vertex_normals);
  for (size_t i = 0; i < surface.triangles.size(); ++i) {
    const Eigen::Vector3i& t = surface.triangles[i];
    surface.sample_points.push_back(
        (surface.points[t[0]] + surface.points[t[1]] + surface.points[t[2]]) / 3.0);
    surface.sample_normals.push_back(face_normals[i]);
  }
  return surface;
}

// A full convex hull of some surface vertices.
struct Hull {
  bool valid = false;
  std::vector<int> vertices;            // hull vertices, as indices into Surface::points
  std::vector<Eigen::Vector4d> planes;  // outward unit normal n and offset d: n·x <= d inside
  Eigen::Vector3d lo, hi;               // bounding box
  double volume = 0.0;
};

Hull ComputeHull(const Surface& surface, const std::vector<int>& ids) {
  Hull hull;
  if (ids.size() < 4) return hull;
  std::vector<double> coords;
  coords.reserve(3 * ids.size());
  for (int id : ids)
    coords.insert(coords.end(), surface.points[id].data(), surface.points[id].data() + 3);
  btConvexHullComputer computer;
  computer.compute(coords.data(), 3 * sizeof(double), static_cast<int>(ids.size()), 0, 0);
  if (computer.vertices.size() < 4 || computer.faces.size() < 4) return hull;
  for (int k = 0; k < computer.vertices.size(); ++k) {
    hull.vertices.push_back(ids[computer.original_vertex_index[k]]);
  }
  // The computer works in float internally; the planes are rebuilt from the exact input points.
  Eigen::Vector3d inside = Eigen::Vector3d::Zero();
  hull.lo = hull.hi = surface.points[hull.vertices[0]];
  for (int id : hull.vertices) {
    inside += surface.points[id];
    hull.lo = hull.lo.cwiseMin(surface.points[id]);
    hull.hi = hull.hi.cwiseMax(surface.points[id]);
  }
  inside /= static_cast<double>(hull.vertices.size());
  for (int f = 0; f < computer.faces.size(); ++f) {
    const btConvexHullComputer::Edge* first = &computer.edges[computer.faces[f]];
    const btConvexHullComputer::Edge* edge = first;
    Eigen::Vector3d newell = Eigen::Vector3d::Zero(), centre = Eigen::Vector3d::Zero();
    int corners = 0;
    do {
      const Eigen::Vector3d& a = surface.points[hull.vertices[edge->getSourceVertex()]];
      const Eigen::Vector3d& b = surface.points[hull.vertices[edge->getTargetVertex()]];
      newell += a.cross(b);
      centre += a;
      ++corners;
      edge = edge->getNextEdgeOfFace();
    } while (edge != first && corners < 100000);
    const double twice_area = newell.norm();
    if (!(twice_area > 0.0)) continue;
    Eigen::Vector3d n = newell / twice_area;
    centre /= corners;
    if (n.dot(inside - centre) > 0.0) n = -n;
    const double d = n.dot(centre);
    hull.planes.emplace_back(n.x(), n.y(), n.z(), d);
    hull.volume += 0.5 * twice_area * (d - n.dot(inside)) / 3.0;
  }
  hull.valid = hull.planes.size() >= 4 && hull.volume > 0.0;
  std::sort(hull.vertices.begin(), hull.vertices.end());  // for SortedUnion
  return hull;
}

// Concavity of a hull: the longest stretch of empty space it covers, measured from every surface
// sample inside it (its own, and any other part's it swallows) along the sample's outward normal to
// the hull boundary. A hull over a mug's whole outer wall swallows the inner wall, whose normals
// cross the cavity: concave, although every point of the outer wall itself lies on the hull.
double Concavity(const Surface& surface, const Hull& hull) {
  constexpr double kOnBoundary = 1e-6;  // m; samples this far outside still count as on it
  double worst = 0.0;
  for (size_t i = 0; i < surface.sample_points.size(); ++i) {
    const Eigen::Vector3d& p = surface.sample_points[i];
    if ((p.array() < hull.lo.array() - kOnBoundary).any() ||
        (p.array() > hull.hi.array() + kOnBoundary).any()) {
      continue;
    }
    const Eigen::Vector3d& n = surface.sample_normals[i];
    double exit = std::numeric_limits<double>::infinity();
    bool inside = true;
    for (const Eigen::Vector4d& plane : hull.planes) {
      const double gap = plane[3] - plane.head<3>().dot(p);
      if (gap < -kOnBoundary) {
        inside = false;
        break;
      }
      const double along = plane.head<3>().dot(n);
      if (along > 1e-9) exit = std::min(exit, std::max(gap, 0.0) / along);
    }
    if (inside && std::isfinite(exit)) worst = std::max(worst, exit);
  }
  return worst;
}

// Up to `max_points` of the hull's vertices that keep the most volume (HACD's incremental hull
// picks the point adding the most volume each time). ICHull touches none of libHACD's two writable
// globals (gCancelRequest, HACD::iteration: both used by HACD::HACD only), so it needs no lock.
HullPoints ReducedHull(const Surface& surface, const Hull& hull, int max_points) {
  HullPoints points;
  if (static_cast<int>(hull.vertices.size()) <= max_points) {
    for (int id : hull.vertices) points.push_back(surface.points[id]);
    return points;
  }
  std::vector<HACD::Vec3<HACD::Real>> input;
  for (int id : hull.vertices) {
    const Eigen::Vector3d& p = surface.points[id];
    input.emplace_back(p.x(), p.y(), p.z());
  }
  HACD::ICHull reduced;
  reduced.AddPoints(input.data(), input.size());
  if (reduced.Process(static_cast<unsigned long>(max_points)) != HACD::ICHullErrorOK ||
      static_cast<int>(reduced.GetMesh().GetNVertices()) > max_points) {
    // ICHull gives up on nearly flat point sets; spread the points out greedily instead (farthest
    // point first, from the vertex farthest from the centre).
    const Eigen::Vector3d centre = 0.5 * (hull.lo + hull.hi);
    std::vector<double> gap(hull.vertices.size(), std::numeric_limits<double>::infinity());
    size_t next = 0;
    for (size_t i = 0; i < hull.vertices.size(); ++i) {
      if ((surface.points[hull.vertices[i]] - centre).norm() >
          (surface.points[hull.vertices[next]] - centre).norm()) {
        next = i;
      }
    }
    for (int k = 0; k < max_points; ++k) {
      const Eigen::Vector3d& chosen = surface.points[hull.vertices[next]];
      points.push_back(chosen);
      for (size_t i = 0; i < hull.vertices.size(); ++i) {
        gap[i] = std::min(gap[i], (surface.points[hull.vertices[i]] - chosen).norm());
        if (gap[i] > gap[next]) next = i;
      }
    }
    return points;
  }
  const size_t n = reduced.GetMesh().GetNVertices();
  std::vector<HACD::Vec3<HACD::Real>> out(n);
  std::vector<HACD::Vec3<long>> triangles(reduced.GetMesh().GetNTriangles());
  reduced.GetMesh().GetIFS(out.data(), triangles.data());
  for (const auto& p : out) points.emplace_back(p.X(), p.Y(), p.Z());
  return points;
}

struct Part {
  std::vector<int> vertices;  // sorted surface vertex indices
  Hull hull;
  std::vector<size_t> neighbours;  // parts sharing a vertex with this one
  bool alive = true;
};

std::vector<int> SortedUnion(const std::vector<int>& a, const std::vector<int>& b) {
  std::vector<int> out;
  std::set_union(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  return out;
}

// The hull of the union of two parts and its concavity. Cheap: the union's hull is the hull of the
// two hulls' vertices.
struct Merge {
  Hull hull;
  double concavity = std::numeric_limits<double>::infinity();
};

Merge TryMerge(const Surface& surface, const Part& a, const Part& b) {
  Merge merge;
  merge.hull =
      ComputeHull(surface,
                  a.hull.valid && b.hull.valid ? SortedUnion(a.hull.vertices, b.hull.vertices)
                                               : SortedUnion(a.vertices, b.vertices));
  if (merge.hull.valid) merge.concavity = Concavity(surface, merge.hull);
  return merge;
}

std::vector<int> FaceVertices(const Surface& surface, const std::vector<int>& faces) {
  std::vector<int> vertices;
  for (int t : faces) {
    for (int k = 0; k < 3; ++k) vertices.push_back(surface.triangles[t][k]);
  }
  std::sort(vertices.begin(), vertices.end());
  vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
  return vertices;
}

// Adds `faces` as one part, or, while its hull is too concave, as the parts of its halves (cut by
// the plane through the face centroids' mean, across their widest spread). HACD judges a cluster
// only by its own surface and so keeps, e.g., a mug's whole outer wall as one cluster, whose hull
// fills the cup; merging alone could never undo that.
// A part of the surface: its faces' vertices and their hull. A flat patch (one triangle, a disc of
// coplanar faces) has no volume; it gets a slab behind it instead, `thickness` deep against its
// normal, because the solid lies there. Forcing flat patches to merge with a neighbour would make
// wedges over empty space (a mug's inner bottom with a strip of its wall).
Part MakePart(Surface* surface, const std::vector<int>& faces, double thickness) {
  Part part;
  part.vertices = FaceVertices(*surface, faces);
  part.hull = ComputeHull(*surface, part.vertices);
  if (part.hull.valid) return part;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  for (int t : faces) {
    const Eigen::Vector3i& tri = surface->triangles[t];
    normal += (surface->points[tri[1]] - surface->points[tri[0]])
                  .cross(surface->points[tri[2]] - surface->points[tri[0]]);
  }
  if (!(normal.norm() > 0.0)) return part;
  normal.normalize();
  const size_t count = part.vertices.size();
  for (size_t i = 0; i < count; ++i) {
    // Extra points only: the concavity samples stay those of the real surface.
    part.vertices.push_back(static_cast<int>(surface->points.size()));
    surface->points.push_back(surface->points[part.vertices[i]] - thickness * normal);
  }
  part.hull = ComputeHull(*surface, part.vertices);
  return part;
}

void SplitConcave(Surface* surface,
                  const std::vector<int>& faces,
                  double concavity,
                  int depth,
                  std::vector<Part>* parts) {
  constexpr int kMaxDepth = 10;
  Part part = MakePart(surface, faces, 0.5 * concavity);
  if (faces.size() < 2 || depth >= kMaxDepth ||
      (part.hull.valid && Concavity(*surface, part.hull) <= concavity)) {
    parts->push_back(std::move(part));
    return;
  }
  std::vector<Eigen::Vector3d> centres;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int t : faces) {
    const Eigen::Vector3i& tri = surface->triangles[t];
    centres.push_back(
        (surface->points[tri[0]] + surface->points[tri[1]] + surface->points[tri[2]]) / 3.0);
    mean += centres.back();
  }
  mean /= static_cast<double>(faces.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& c : centres) scatter += (c - mean) * (c - mean).transpose();
  const Eigen::Vector3d axis =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvectors().col(2);
  std::vector<int> below, above;
  for (size_t i = 0; i < faces.size(); ++i) {
    ((centres[i] - mean).dot(axis) < 0.0 ? below : above).push_back(faces[i]);
  }
  if (below.empty() || above.empty()) {
    parts->push_back(std::move(part));
    return;
  }
  SplitConcave(surface, below, concavity, depth + 1, parts);
  SplitConcave(surface, above, concavity, depth + 1, parts);
}

// Greedy merging of adjacent parts, cheapest first, while the merged hull's concavity stays within
// `concavity` or there are more than `max_parts`. Flat parts (no hull) merge first, whatever it
// costs.
void MergeParts(const Surface& surface,
                double concavity,
                size_t max_parts,
                std::vector<Part>* parts) {
  std::map<std::pair<size_t, size_t>, Merge> merges;  // (i < j) -> merge; ordered for determinism
  auto evaluate = [&](size_t i, size_t j) {
    merges[{std::min(i, j), std::max(i, j)}] = TryMerge(surface, (*parts)[i], (*parts)[j]);
  };
  for (size_t i = 0; i < parts->size(); ++i) {
    for (size_t j : (*parts)[i].neighbours) {
      if (i < j) evaluate(i, j);
    }
  }
  size_t count = parts->size();
  while (count > 1 && !merges.empty()) {
    auto best = merges.end();
    bool best_forced = false;
    for (auto it = merges.begin(); it != merges.end(); ++it) {
      if (!it->second.hull.valid) continue;
      const bool forced =
          !(*parts)[it->first.first].hull.valid || !(*parts)[it->first.second].hull.valid;
      if (best == merges.end() || (forced && !best_forced) ||
          (forced == best_forced && it->second.concavity < best->second.concavity)) {
        best = it;
        best_forced = forced;
      }
    }
    if (best == merges.end()) break;
    if (!best_forced && best->second.concavity > concavity && count <= max_parts) break;
    const size_t keep = best->first.first, gone = best->first.second;
    Part& a = (*parts)[keep];
    Part& b = (*parts)[gone];
    a.vertices = SortedUnion(a.vertices, b.vertices);
    a.hull = std::move(best->second.hull);
    b.alive = false;
    --count;
    // Drop the merged part's pairs, join the neighbour lists, re-evaluate around the new part.
    for (auto it = merges.begin(); it != merges.end();) {
      const bool touches = it->first.first == keep || it->first.second == keep ||
                           it->first.first == gone || it->first.second == gone;
      it = touches ? merges.erase(it) : std::next(it);
    }
    std::vector<size_t> joined;
    for (size_t n : a.neighbours) {
      if (n != gone && (*parts)[n].alive) joined.push_back(n);
    }
    for (size_t n : b.neighbours) {
      if (n != keep && (*parts)[n].alive) joined.push_back(n);
    }
    std::sort(joined.begin(), joined.end());
    joined.erase(std::unique(joined.begin(), joined.end()), joined.end());
    a.neighbours = joined;
    for (size_t n : joined) {
      std::vector<size_t>& theirs = (*parts)[n].neighbours;
      std::replace(theirs.begin(), theirs.end(), gone, keep);
      std::sort(theirs.begin(), theirs.end());
      theirs.erase(std::unique(theirs.begin(), theirs.end()), theirs.end());
      evaluate(keep, n);
    }
  }
}

}  // namespace

void ConvexDecompositionOptions::Check() const {
  CheckOption(max_hulls >= 1 && max_hulls <= 256, "decomp_max_hulls", "an integer in [1, 256]");
  CheckOption(std::isfinite(concavity) && concavity > 0.0 && concavity < 1.0,
              "decomp_concavity",
              "a length in (0, 1) m");
  CheckOption(max_vertices_per_hull >= 4 && max_vertices_per_hull <= 1024,
              "decomp_max_vertices_per_hull",
              "an integer in [4, 1024]");
  CheckOption(hacd_max_faces >= 20 && hacd_max_faces <= 100000,
              "decomp_hacd_max_faces",
              "an integer in [20, 100000]");
  CheckOption(hacd_clusters >= 1 && hacd_clusters <= 10000,
              "decomp_hacd_clusters",
              "an integer in [1, 10000]");
  CheckOption(compacity_weight >= 0.0 && compacity_weight <= 10.0,
              "decomp_compacity_weight",
              "a weight in [0, 10]");
  CheckOption(
      volume_weight >= 0.0 && volume_weight <= 10.0, "decomp_volume_weight", "a weight in [0, 10]");
  CheckOption(min_hull_volume_fraction >= 0.0 && min_hull_volume_fraction < 0.5,
              "decomp_min_hull_volume_fraction",
              "a fraction in [0, 0.5)");
}

void ConvexDecompositionOptions::Register(OptionRegistry* r) {
  r->Add("decomp_max_hulls", &max_hulls, "convex hulls per object, at most");
  r->Add("decomp_concavity", &concavity, "largest concavity a hull may hide, m");
  r->Add("decomp_max_vertices_per_hull", &max_vertices_per_hull, "points kept per hull");
  r->Add("decomp_hacd_max_faces",
         &hacd_max_faces,
         "HACD runs on a copy simplified to this many faces");
  r->Add("decomp_hacd_clusters", &hacd_clusters, "HACD stops at this many clusters");
  r->Add("decomp_compacity_weight", &compacity_weight, "HACD compactness weight (alpha)");
  r->Add("decomp_volume_weight", &volume_weight, "HACD volume weight (beta)");
  r->Add("decomp_min_hull_volume_fraction",
         &min_hull_volume_fraction,
         "drop hulls smaller than this fraction of the largest");
}

std::vector<HullPoints> DecomposeConvex(const TriangleMesh& mesh,
                                        const ConvexDecompositionOptions& options) {
  options.Check();
  Surface surface = Weld(mesh);
  if (surface.points.size() < 4 || surface.triangles.size() < 4) {
    throw std::runtime_error("convex decomposition: the mesh has " +
                             std::to_string(surface.points.size()) + " distinct vertices and " +
                             std::to_string(surface.triangles.size()) +
                             " usable triangles; a closed surface needs at least 4 of each");
  }
  std::vector<int> all(surface.points.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  const Hull whole = ComputeHull(surface, all);
  if (!whole.valid) throw std::runtime_error("convex decomposition: the mesh is flat (no volume)");
  if (Concavity(surface, whole) <= options.concavity) {
    return {ReducedHull(surface, whole, options.max_vertices_per_hull)};
  }

  Eigen::Vector3d lo = surface.points[0], hi = surface.points[0];
  for (const Eigen::Vector3d& p : surface.points) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const std::vector<int> clusters = HacdClusters(surface, options, (hi - lo).norm());
  std::map<int, std::vector<int>> cluster_faces;
  for (size_t t = 0; t < clusters.size(); ++t)
    cluster_faces[clusters[t]].push_back(static_cast<int>(t));
  std::vector<Part> parts;
  for (const auto& [id, faces] : cluster_faces)
    SplitConcave(&surface, faces, options.concavity, 0, &parts);
  std::vector<std::vector<size_t>> parts_of_vertex(surface.points.size());
  for (size_t i = 0; i < parts.size(); ++i) {
    for (int v : parts[i].vertices) parts_of_vertex[v].push_back(i);
  }
  for (const std::vector<size_t>& sharing : parts_of_vertex) {
    for (size_t i : sharing) {
      for (size_t j : sharing) {
        if (i != j) parts[i].neighbours.push_back(j);
      }
    }
  }
  for (Part& part : parts) {
    std::sort(part.neighbours.begin(), part.neighbours.end());
    part.neighbours.erase(std::unique(part.neighbours.begin(), part.neighbours.end()),
                          part.neighbours.end());
  }
  MergeParts(surface, options.concavity, static_cast<size_t>(options.max_hulls), &parts);

  double largest = 0.0;
  for (const Part& part : parts) {
    if (part.alive && part.hull.valid) largest = std::max(largest, part.hull.volume);
  }
  std::vector<HullPoints> result;
  for (const Part& part : parts) {
    if (!part.alive || !part.hull.valid) continue;
    if (part.hull.volume < options.min_hull_volume_fraction * largest) continue;
    result.push_back(ReducedHull(surface, part.hull, options.max_vertices_per_hull));
  }
  if (result.empty()) {
    throw std::runtime_error("convex decomposition: no part with volume remained (" +
                             std::to_string(parts.size()) + " clusters)");
  }
  if (result.size() > static_cast<size_t>(options.max_hulls)) {
    throw std::runtime_error("convex decomposition: " + std::to_string(result.size()) +
                             " hulls remain, more than decomp_max_hulls = " +
                             std::to_string(options.max_hulls) + " (flat parts cannot merge)");
  }
  return result;
}

}  // namespace gf
