// Step 2 of DecomposeConvex: simplify the surface and let HACD cluster its faces.
#include "datagen/convex_decomposition_internal.h"

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Bounded_normal_change_placement.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_cost.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_placement.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>
#include <HACD/hacdHACD.h>

#include <algorithm>
#include <mutex>
#include <stdexcept>

namespace gf::convex_decomposition_internal {
namespace {

// HACD normalises the mesh so that its bounding-box diagonal is 2 * scale.
constexpr double kHacdScale = 1000.0;

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;

// HACD::Compute writes the library globals gCancelRequest and HACD::iteration, so two
// decompositions on different threads would race. It runs once per object on a small mesh, so
// serialising is cheap.
std::mutex& HacdMutex() {
  static std::mutex mutex;
  return mutex;
}

// A copy with at most `max_faces` faces for HACD. Empty when the mesh is small enough already or
// not manifold enough for CGAL (then HACD runs on the original, slowly but correctly).
bool Simplify(const Surface& surface, int max_faces, SurfaceMesh* out) {
  if (static_cast<int>(surface.triangles.size()) <= max_faces) return false;
  SurfaceMesh mesh;
  std::vector<SurfaceMesh::Vertex_index> vertices;
  for (const Eigen::Vector3d& p : surface.points) {
    vertices.push_back(mesh.add_vertex(Kernel::Point_3(p.x(), p.y(), p.z())));
  }
  for (const Eigen::Vector3i& t : surface.triangles) {
    if (mesh.add_face(vertices[t[0]], vertices[t[1]], vertices[t[2]]) == SurfaceMesh::null_face()) {
      return false;
    }
  }
  namespace SMS = CGAL::Surface_mesh_simplification;
  // A closed triangle mesh has 3/2 edges per face.
  SMS::Count_stop_predicate<SurfaceMesh> stop(static_cast<size_t>(1.5 * max_faces));
  SMS::Bounded_normal_change_placement<SMS::LindstromTurk_placement<SurfaceMesh>> placement;
  SMS::edge_collapse(
      mesh,
      stop,
      CGAL::parameters::get_cost(SMS::LindstromTurk_cost<SurfaceMesh>()).get_placement(placement));
  mesh.collect_garbage();
  *out = std::move(mesh);
  return true;
}

}  // namespace

std::vector<int> HacdClusters(const Surface& surface,
                              const ConvexDecompositionOptions& options,
                              double diagonal) {
  std::vector<HACD::Vec3<HACD::Real>> points;
  std::vector<HACD::Vec3<long>> triangles;
  SurfaceMesh simplified;
  const bool is_simplified = Simplify(surface, options.hacd_max_faces, &simplified);
  if (is_simplified) {
    for (SurfaceMesh::Vertex_index v : simplified.vertices()) {
      const Kernel::Point_3& p = simplified.point(v);
      points.emplace_back(p.x(), p.y(), p.z());
    }
    for (SurfaceMesh::Face_index f : simplified.faces()) {
      long corner[3], k = 0;
      for (SurfaceMesh::Vertex_index v :
           CGAL::vertices_around_face(simplified.halfedge(f), simplified)) {
        corner[k++] = static_cast<long>(v.idx());
      }
      triangles.emplace_back(corner[0], corner[1], corner[2]);
    }
  } else {
    for (const Eigen::Vector3d& p : surface.points) points.emplace_back(p.x(), p.y(), p.z());
    for (const Eigen::Vector3i& t : surface.triangles) triangles.emplace_back(t[0], t[1], t[2]);
  }

  std::vector<long> partition(triangles.size());
  {
    HACD::HACD hacd;
    hacd.SetPoints(points.data());  // HACD normalises and denormalises these in place
    hacd.SetNPoints(points.size());
    hacd.SetTriangles(triangles.data());
    hacd.SetNTriangles(triangles.size());
    hacd.SetScaleFactor(kHacdScale);
    hacd.SetNClusters(static_cast<size_t>(options.hacd_clusters));
    hacd.SetConcavity(options.concavity * 2.0 * kHacdScale / diagonal);
    hacd.SetNVerticesPerCH(static_cast<size_t>(options.max_vertices_per_hull));
    hacd.SetCompacityWeight(options.compacity_weight);
    hacd.SetVolumeWeight(options.volume_weight);
    // Extra distance points need a ray cast per face against every face (quadratic). Face points
    // (with face normals) see the walls of thin prisms, as in Concavity; about 4x the cost, which
    // the simplified mesh affords.
    hacd.SetAddExtraDistPoints(false);
    hacd.SetAddNeighboursDistPoints(false);
    hacd.SetAddFacesPoints(true);
    std::lock_guard<std::mutex> lock(HacdMutex());
    if (!hacd.Compute(/*fullCH=*/false, /*exportDistPoints=*/false) || hacd.GetNClusters() == 0) {
      throw std::runtime_error("convex decomposition: HACD failed on the mesh");
    }
    std::copy(hacd.GetPartition(), hacd.GetPartition() + triangles.size(), partition.begin());
  }

  std::vector<int> clusters(surface.triangles.size());
  if (!is_simplified) {
    for (size_t t = 0; t < clusters.size(); ++t) clusters[t] = static_cast<int>(partition[t]);
    return clusters;
  }
  // Each original face joins the cluster of the simplified face nearest to its centroid.
  using Primitive = CGAL::AABB_face_graph_triangle_primitive<SurfaceMesh>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;
  Tree tree(faces(simplified).first, faces(simplified).second, simplified);
  for (size_t t = 0; t < clusters.size(); ++t) {
    const Eigen::Vector3i& tri = surface.triangles[t];
    const Eigen::Vector3d c =
        (surface.points[tri[0]] + surface.points[tri[1]] + surface.points[tri[2]]) / 3.0;
    const auto nearest = tree.closest_point_and_primitive(Kernel::Point_3(c.x(), c.y(), c.z()));
    clusters[t] = static_cast<int>(partition[nearest.second.idx()]);
  }
  return clusters;
}

}  // namespace gf::convex_decomposition_internal
