#include "core/mesh_repair.h"

#include "core/options.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/stitch_borders.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Surface_mesh.h>

#include <array>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

namespace gf {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;
using Polygon = std::array<size_t, 3>;

// Merges vertices that fall in the same cell of a grid of `tolerance`. Deterministic: the first
// vertex (by index) of a cell represents it.
std::vector<int> MergeVertices(const std::vector<Eigen::Vector3d>& vertices,
                               double tolerance,
                               std::vector<Eigen::Vector3d>* merged) {
  std::map<std::array<int64_t, 3>, int> cells;
  std::vector<int> remap(vertices.size());
  for (size_t i = 0; i < vertices.size(); ++i) {
    const Eigen::Vector3d& v = vertices[i];
    const std::array<int64_t, 3> key{std::llround(v.x() / tolerance),
                                     std::llround(v.y() / tolerance),
                                     std::llround(v.z() / tolerance)};
    const auto [it, inserted] = cells.emplace(key, static_cast<int>(merged->size()));
    if (inserted) merged->push_back(v);
    remap[i] = it->second;
  }
  return remap;
}

// Fills every border cycle of at most `max_edges` edges; each patch takes the part label most
// common among the faces around its hole.
void FillHoles(SurfaceMesh* sm,
               double max_edges,
               SurfaceMesh::Property_map<SurfaceMesh::Face_index, int> part,
               MeshRepairReport* report) {
  std::vector<SurfaceMesh::Halfedge_index> cycles;
  PMP::extract_boundary_cycles(*sm, std::back_inserter(cycles));
  for (SurfaceMesh::Halfedge_index h : cycles) {
    std::map<int, int> around;
    int edges = 0;
    for (SurfaceMesh::Halfedge_index b : CGAL::halfedges_around_face(h, *sm)) {
      ++edges;
      ++around[part[sm->face(sm->opposite(b))]];
    }
    if (edges > max_edges) {
      ++report->holes_left;
      continue;
    }
    int label = -1, most = 0;
    for (const auto& [l, n] : around) {
      if (n > most) std::tie(label, most) = std::tie(l, n);
    }
    std::vector<SurfaceMesh::Face_index> patch;
    std::vector<SurfaceMesh::Vertex_index> added;
    const bool faired = std::get<0>(PMP::triangulate_refine_and_fair_hole(
        *sm, h, std::back_inserter(patch), std::back_inserter(added)));
    if (patch.empty()) {
      ++report->holes_left;
      continue;
    }
    ++report->holes_filled;
    if (!faired) ++report->holes_not_faired;
    for (SurfaceMesh::Face_index f : patch) {
      part[f] = label;
      report->hole_area_added += PMP::face_area(f, *sm);
    }
  }
}

}  // namespace

void MeshRepairOptions::Check() const {
  CheckOption(
      merge_tolerance > 0.0 && merge_tolerance < 1e-3, "merge_tolerance", "a length in (0, 1 mm)");
  CheckOption(max_hole_fraction >= 0.0 && max_hole_fraction <= 1.0,
              "max_hole_fraction",
              "a share of the mesh's edges in [0, 1] (0: no hole filling)");
  CheckOption(max_hole_edges >= 0, "max_hole_edges", "0 (no cap) or a positive count of edges");
}

std::string MeshRepairReport::Summary() const {
  std::ostringstream out;
  out << "merged " << merged_vertices << " vertices, dropped " << removed_degenerate_faces
      << " degenerate and " << removed_duplicate_faces << " duplicate faces, stitched "
      << stitched_boundary_edges << " of " << boundary_edges_before << " border edges";
  if (holes_filled + holes_left > 0) {
    out << ", filled " << holes_filled << " of " << holes_filled + holes_left << " holes ("
        << hole_area_added * 1e4 << " cm² added";
    if (holes_not_faired > 0) out << ", " << holes_not_faired << " not faired";
    out << ")";
  }
  if (split_nonmanifold_vertices > 0)
    out << ", split " << split_nonmanifold_vertices << " vertices";
  if (reversed_orientation) out << ", reoriented faces";
  if (self_intersecting) out << ", self-intersecting";
  out << "; " << (topology.IsWatertight() ? "watertight" : "NOT watertight") << " ("
      << topology.boundary_edges << " border, " << topology.nonmanifold_edges
      << " non-manifold edges)";
  return out.str();
}

TriangleMesh RepairMesh(const TriangleMesh& input,
                        const MeshRepairOptions& options,
                        MeshRepairReport* report) {
  options.Check();
  *report = MeshRepairReport();
  const bool labelled = input.HasParts();

  // 1. Merge vertices, then drop degenerate and duplicate faces, carrying labels in lockstep.
  std::vector<Eigen::Vector3d> merged;
  const std::vector<int> remap = MergeVertices(input.vertices, options.merge_tolerance, &merged);
  report->merged_vertices = static_cast<int>(input.vertices.size() - merged.size());
  std::vector<Point> points;
  points.reserve(merged.size());
  for (const Eigen::Vector3d& v : merged) points.emplace_back(v.x(), v.y(), v.z());
  std::vector<Polygon> polygons;
  std::vector<int> polygon_parts;
  std::set<std::array<size_t, 3>> seen;
  for (size_t i = 0; i < input.faces.size(); ++i) {
    const Polygon p{static_cast<size_t>(remap[input.faces[i][0]]),
                    static_cast<size_t>(remap[input.faces[i][1]]),
                    static_cast<size_t>(remap[input.faces[i][2]])};
    if (p[0] == p[1] || p[1] == p[2] || p[0] == p[2] ||
        CGAL::collinear(points[p[0]], points[p[1]], points[p[2]])) {
      ++report->removed_degenerate_faces;
      continue;
    }
    std::array<size_t, 3> sorted = p;
    std::sort(sorted.begin(), sorted.end());
    if (!seen.insert(sorted).second) {
      ++report->removed_duplicate_faces;
      continue;
    }
    polygons.push_back(p);
    if (labelled) polygon_parts.push_back(input.face_parts[i]);
  }

  // 2. Consistent orientation. orient_polygon_soup keeps the polygons in order (it only reverses
  // some and duplicates points where the soup is not orientable), so labels stay aligned.
  const size_t points_before = points.size();
  std::vector<Polygon> polygons_before = polygons;
  PMP::orient_polygon_soup(points, polygons);
  report->split_nonmanifold_vertices = static_cast<int>(points.size() - points_before);
  for (size_t i = 0; i < polygons.size(); ++i) {
    if (polygons[i] != polygons_before[i]) report->reversed_orientation = true;
  }

  // 3. To a halfedge mesh, stitch borders, orient outwards when closed. Face i is polygon i.
  SurfaceMesh sm;
  PMP::polygon_soup_to_polygon_mesh(points, polygons, sm);
  // Points no polygon uses (dropped faces, unused file vertices) become isolated vertices, which
  // orient_to_bound_a_volume does not expect (it crashed on assimp's UglyVertexColors.lwo).
  PMP::remove_isolated_vertices(sm);
  for (SurfaceMesh::Halfedge_index h : sm.halfedges()) {
    if (sm.is_border(h)) ++report->boundary_edges_before;
  }
  PMP::stitch_borders(sm);
  int boundary_after = 0;
  for (SurfaceMesh::Halfedge_index h : sm.halfedges()) {
    if (sm.is_border(h)) ++boundary_after;
  }
  report->stitched_boundary_edges = report->boundary_edges_before - boundary_after;
  SurfaceMesh::Property_map<SurfaceMesh::Face_index, int> part =
      sm.add_property_map<SurfaceMesh::Face_index, int>("f:part", -1).first;
  if (labelled) {
    for (SurfaceMesh::Face_index f : sm.faces()) part[f] = polygon_parts.at(static_cast<size_t>(f));
  }
  if (boundary_after > 0 && options.max_hole_fraction > 0.0) {
    double max_edges = options.max_hole_fraction * static_cast<double>(sm.number_of_edges());
    if (options.max_hole_edges > 0) max_edges = std::min(max_edges, double(options.max_hole_edges));
    FillHoles(&sm, max_edges, part, report);
  }
  if (sm.number_of_faces() > 0 && CGAL::is_closed(sm)) {
    report->self_intersecting = PMP::does_self_intersect(sm);
    // Per connected component, nested shells included: outer ones face out, cavities face in.
    const SurfaceMesh::Halfedge_index probe = sm.halfedge(*sm.faces().begin());
    const SurfaceMesh::Vertex_index probe_target = sm.target(probe);
    PMP::orient_to_bound_a_volume(sm);
    if (sm.target(sm.halfedge(*sm.faces().begin())) != probe_target ||
        sm.halfedge(*sm.faces().begin()) != probe) {
      report->reversed_orientation = true;
    }
  }

  // 4. Back to our mesh, compacting vertex indices (stitching removed some).
  TriangleMesh out;
  out.part_names = labelled ? input.part_names : std::vector<std::string>();
  std::vector<int> vertex_index(sm.number_of_vertices() + sm.number_of_removed_vertices(), -1);
  for (SurfaceMesh::Vertex_index v : sm.vertices()) {
    vertex_index[v] = static_cast<int>(out.vertices.size());
    const Point& p = sm.point(v);
    out.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  for (SurfaceMesh::Face_index f : sm.faces()) {
    Eigen::Vector3i face;
    int k = 0;
    for (SurfaceMesh::Vertex_index v : sm.vertices_around_face(sm.halfedge(f))) {
      face[k++] = vertex_index[v];
    }
    out.faces.push_back(face);
    if (labelled) out.face_parts.push_back(std::max(0, part[f]));
  }
  report->topology = ComputeTopology(out);
  return out;
}

}  // namespace gf
