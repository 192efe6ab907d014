#include "refine/part_segmentation.h"

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/mesh_segmentation.h>

#include <map>
#include <stdexcept>

namespace gf {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;
using Face = SurfaceMesh::Face_index;
using Primitive = CGAL::AABB_face_graph_triangle_primitive<SurfaceMesh>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

// The mesh as a Surface_mesh; faces keep their order (face k of the TriangleMesh is index k).
SurfaceMesh ToSurfaceMesh(const TriangleMesh& mesh) {
  SurfaceMesh out;
  std::vector<SurfaceMesh::Vertex_index> vertices;
  for (const Eigen::Vector3d& v : mesh.vertices)
    vertices.push_back(out.add_vertex(Point(v.x(), v.y(), v.z())));
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const Eigen::Vector3i& face = mesh.faces[f];
    const Face added = out.add_face(vertices[face[0]], vertices[face[1]], vertices[face[2]]);
    if (added == SurfaceMesh::null_face() || static_cast<size_t>(added.idx()) != f) {
      throw std::invalid_argument("part segmentation: face " + std::to_string(f) +
                                  " is not manifold (repair the mesh first)");
    }
  }
  return out;
}

}  // namespace

SdfSegmentation SegmentMeshBySdf(const TriangleMesh& mesh, const SdfSegmentationOptions& options) {
  if (mesh.faces.empty()) throw std::invalid_argument("part segmentation: the mesh has no faces");
  SurfaceMesh sm = ToSurfaceMesh(mesh);
  auto sdf = sm.add_property_map<Face, double>("f:sdf").first;
  CGAL::sdf_values(sm, sdf);
  auto segment = sm.add_property_map<Face, std::size_t>("f:sid").first;
  const std::size_t count = CGAL::segmentation_from_sdf_values(
      sm, sdf, segment, static_cast<std::size_t>(options.clusters), options.smoothing);
  SdfSegmentation out;
  out.face_segment.resize(mesh.faces.size());
  out.segment_sdf.assign(count, 0.0);
  out.segment_area.assign(count, 0.0);
  for (Face f : sm.faces()) {
    const int s = static_cast<int>(segment[f]);
    const double area = FaceArea(mesh, static_cast<int>(f.idx()));
    out.face_segment[f.idx()] = s;
    out.segment_area[s] += area;
    out.segment_sdf[s] += area * sdf[f];
  }
  double total = 0.0;
  for (double a : out.segment_area) total += a;
  if (options.handle_rule != "thinnest" && options.handle_rule != "thickest") {
    throw std::invalid_argument("part segmentation: handle_rule must be thinnest or thickest");
  }
  const double sign = options.handle_rule == "thinnest" ? 1.0 : -1.0;
  double best = 1e300;
  for (size_t s = 0; s < count; ++s) {
    if (out.segment_area[s] > 0.0) out.segment_sdf[s] /= out.segment_area[s];
    if (out.segment_area[s] >= options.min_area_fraction * total &&
        sign * out.segment_sdf[s] < best) {
      best = sign * out.segment_sdf[s];
      out.handle = static_cast<int>(s);
    }
  }
  return out;
}

void ApplySegmentation(const SdfSegmentation& segmentation, TriangleMesh* mesh) {
  mesh->part_names.clear();
  std::map<int, int> index;
  for (size_t s = 0; s < segmentation.segment_area.size(); ++s) {
    index[static_cast<int>(s)] = mesh->AddPart(
        static_cast<int>(s) == segmentation.handle ? "handle" : "part" + std::to_string(s));
  }
  mesh->face_parts.resize(mesh->faces.size());
  for (size_t f = 0; f < mesh->faces.size(); ++f) {
    mesh->face_parts[f] = index[segmentation.face_segment[f]];
  }
}

std::vector<int32_t> LabelPointsFromMesh(const TriangleMesh& mesh,
                                         const std::vector<Eigen::Vector3f>& points) {
  if (!mesh.HasParts()) throw std::invalid_argument("LabelPointsFromMesh: the mesh has no parts");
  const SurfaceMesh sm = ToSurfaceMesh(mesh);
  Tree tree(faces(sm).first, faces(sm).second, sm);
  tree.accelerate_distance_queries();
  std::vector<int32_t> labels;
  labels.reserve(points.size());
  for (const Eigen::Vector3f& p : points) {
    const auto closest = tree.closest_point_and_primitive(Point(p.x(), p.y(), p.z()));
    labels.push_back(mesh.face_parts[closest.second.idx()]);
  }
  return labels;
}

}  // namespace gf
