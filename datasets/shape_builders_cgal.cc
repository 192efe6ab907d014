// The CGAL-backed builders: prism caps (constrained Delaunay), exact 2-D booleans, and the mesh
// union (Polygon Mesh Processing corefinement). CGAL stays inside this translation unit.
#include "datasets/shape_builders.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/repair_degeneracies.h>
#include <CGAL/Polygon_set_2.h>
#include <CGAL/Polygon_with_holes_2.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <stdexcept>
#include <tuple>

namespace gf {
namespace {

// Inexact constructions are enough for the cap triangulation: it only evaluates predicates on the
// input points, and the vertex-count check below catches the one case (crossing loops) where it
// would construct new points.
using Epick = CGAL::Exact_predicates_inexact_constructions_kernel;
// Exact constructions for everything that computes intersection points (booleans, corefinement):
// with rounded intersection points the union can come out self-intersecting or fail outright.
using Epeck = CGAL::Exact_predicates_exact_constructions_kernel;

struct CapFaceInfo {
  int nesting_level = -1;  // -1: not reached yet; odd levels are inside the polygon
};
using CdtVertexBase = CGAL::Triangulation_vertex_base_with_info_2<int, Epick>;
using CdtFaceBase = CGAL::Constrained_triangulation_face_base_2<
    Epick,
    CGAL::Triangulation_face_base_with_info_2<CapFaceInfo, Epick>>;
using CdtTds = CGAL::Triangulation_data_structure_2<CdtVertexBase, CdtFaceBase>;
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<Epick, CdtTds, CGAL::Exact_predicates_tag>;

// Floods the faces reachable from `start` without crossing a constraint with `level`, and queues
// the constrained edges it meets: the faces behind them are one nesting level deeper.
void FloodNestingLevel(Cdt::Face_handle start, int level, std::deque<Cdt::Edge>* border) {
  if (start->info().nesting_level != -1) return;
  start->info().nesting_level = level;
  std::vector<Cdt::Face_handle> stack = {start};
  while (!stack.empty()) {
    const Cdt::Face_handle face = stack.back();
    stack.pop_back();
    for (int i = 0; i < 3; ++i) {
      const Cdt::Face_handle neighbour = face->neighbor(i);
      if (neighbour->info().nesting_level != -1) continue;
      if (face->is_constrained(i)) {
        border->emplace_back(face, i);
      } else {
        neighbour->info().nesting_level = level;
        stack.push_back(neighbour);
      }
    }
  }
}

// Nesting level of every face: 0 outside, 1 inside the outer loop, 2 inside a hole, ... Faces with
// an odd level are the polygon's interior.
void MarkNestingLevels(Cdt* cdt) {
  std::deque<Cdt::Edge> border;
  FloodNestingLevel(cdt->infinite_face(), 0, &border);
  while (!border.empty()) {
    const Cdt::Edge edge = border.front();
    border.pop_front();
    const Cdt::Face_handle behind = edge.first->neighbor(edge.second);
    FloodNestingLevel(behind, edge.first->info().nesting_level + 1, &border);
  }
}

void CheckLoop(const std::vector<Eigen::Vector2d>& loop, const char* what) {
  if (loop.size() < 3) throw std::invalid_argument(std::string(what) + ": a loop needs 3 points");
  for (const Eigen::Vector2d& p : loop) {
    if (!p.allFinite()) throw std::invalid_argument(std::string(what) + ": non-finite point");
  }
}

// Copies `loop` with the requested orientation.
std::vector<Eigen::Vector2d> Oriented(const std::vector<Eigen::Vector2d>& loop, bool ccw) {
  std::vector<Eigen::Vector2d> out = loop;
  if ((SignedArea2(out) > 0.0) != ccw) std::reverse(out.begin(), out.end());
  return out;
}

// Rounds an exact value to the nearest double (ties to the lower neighbour). CGAL::to_double is not
// used because its rounding depends on the multiprecision backend CGAL was configured with (GMP's
// mpq_get_d truncates, Boost's rounds to nearest), and on whether the lazy value was ever evaluated
// exactly; this version gives the same bits with any backend.
double ToDouble(const Epeck::FT& value) {
  using Exact = Epeck::FT::ET;
  const Exact& exact = CGAL::exact(value);
  std::pair<double, double> bounds = CGAL::to_interval(exact);
  // Shrink to two neighbouring doubles in case the backend's interval is not tight.
  while (bounds.first < bounds.second &&
         std::nextafter(bounds.first, bounds.second) < bounds.second) {
    const double mid = bounds.first + 0.5 * (bounds.second - bounds.first);
    if (exact < Exact(mid)) {
      bounds.second = mid;
    } else {
      bounds.first = mid;
    }
  }
  if (bounds.first == bounds.second || exact == Exact(bounds.first)) return bounds.first;
  if (exact == Exact(bounds.second)) return bounds.second;
  const Exact midpoint = (Exact(bounds.first) + Exact(bounds.second)) / Exact(2);
  return exact <= midpoint ? bounds.first : bounds.second;
}

std::vector<Eigen::Vector2d> ToLoop(const CGAL::Polygon_2<Epeck>& polygon) {
  std::vector<Eigen::Vector2d> loop;
  for (auto it = polygon.vertices_begin(); it != polygon.vertices_end(); ++it) {
    const Eigen::Vector2d p(ToDouble(it->x()), ToDouble(it->y()));
    if (loop.empty() || p != loop.back()) loop.push_back(p);
  }
  while (loop.size() > 1 && loop.front() == loop.back()) loop.pop_back();
  return loop;
}

CGAL::Polygon_2<Epeck> ToCgalPolygon(const std::vector<Eigen::Vector2d>& loop) {
  CheckLoop(loop, "BooleanPolygons");
  CGAL::Polygon_2<Epeck> polygon;
  for (const Eigen::Vector2d& p : loop) polygon.push_back(Epeck::Point_2(p.x(), p.y()));
  if (!polygon.is_simple()) throw std::invalid_argument("BooleanPolygons: a loop is not simple");
  if (polygon.is_clockwise_oriented()) polygon.reverse_orientation();
  return polygon;
}

using ExactMesh = CGAL::Surface_mesh<Epeck::Point_3>;

double ToDouble(double value) { return value; }

// `mesh`'s vertices and faces added to the empty *out, face i as out's face i. False when a face
// cannot be added (the mesh is not an oriented 2-manifold).
template <typename Point>
bool FillSurfaceMesh(const TriangleMesh& mesh, CGAL::Surface_mesh<Point>* out) {
  using Mesh = CGAL::Surface_mesh<Point>;
  std::vector<typename Mesh::Vertex_index> vertices;
  vertices.reserve(mesh.vertices.size());
  for (const Eigen::Vector3d& v : mesh.vertices) {
    vertices.push_back(out->add_vertex(Point(v.x(), v.y(), v.z())));
  }
  for (const Eigen::Vector3i& f : mesh.faces) {
    if (out->add_face(vertices[f[0]], vertices[f[1]], vertices[f[2]]) == Mesh::null_face()) {
      return false;
    }
  }
  return true;
}

// The vertices (rounded to double) and triangles of `sm`, which holds no garbage, appended to
// *out, which has none yet; face k of out is sm's k-th face. Throws std::runtime_error naming
// `who` for a face that is not a triangle.
template <typename Point>
void CopyTriangles(const CGAL::Surface_mesh<Point>& sm, const std::string& who, TriangleMesh* out) {
  using Mesh = CGAL::Surface_mesh<Point>;
  out->vertices.reserve(sm.number_of_vertices());
  for (const typename Mesh::Vertex_index v : sm.vertices()) {
    const Point& p = sm.point(v);
    out->vertices.emplace_back(ToDouble(p.x()), ToDouble(p.y()), ToDouble(p.z()));
  }
  for (const typename Mesh::Face_index f : sm.faces()) {
    Eigen::Vector3i face;
    int k = 0;
    for (const typename Mesh::Vertex_index v : CGAL::vertices_around_face(sm.halfedge(f), sm)) {
      if (k == 3) throw std::runtime_error(who + " produced a non-triangle");
      face[k++] = static_cast<int>(v.idx());
    }
    if (k != 3) throw std::runtime_error(who + " produced a non-triangle");
    out->faces.push_back(face);
  }
}

ExactMesh ToExactMesh(const TriangleMesh& mesh) {
  ExactMesh out;
  if (!FillSurfaceMesh(mesh, &out)) {
    throw std::invalid_argument("BooleanMeshes: input mesh is not an oriented 2-manifold");
  }
  return out;
}

// Corefinement visits intersecting face pairs in an order that depends on heap addresses (CGAL's
// box intersection breaks ties by box address), so the vertex and face numbering of its output
// changes from call to call although the geometry does not. Sorting vertices by position and faces
// by their (rotated) vertex indices makes the result a function of the geometry alone.
void Canonicalize(TriangleMesh* mesh) {
  const int n = static_cast<int>(mesh->vertices.size());
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  const auto less = [&](int a, int b) {
    const Eigen::Vector3d& p = mesh->vertices[a];
    const Eigen::Vector3d& q = mesh->vertices[b];
    return std::tie(p.x(), p.y(), p.z()) < std::tie(q.x(), q.y(), q.z());
  };
  std::sort(order.begin(), order.end(), less);
  std::vector<int> new_index(n);
  std::vector<Eigen::Vector3d> vertices(n);
  for (int i = 0; i < n; ++i) {
    new_index[order[i]] = i;
    vertices[i] = mesh->vertices[order[i]];
  }
  mesh->vertices = std::move(vertices);
  std::vector<std::array<int, 4>> faces;  // three vertex indices and the part
  faces.reserve(mesh->faces.size());
  for (size_t i = 0; i < mesh->faces.size(); ++i) {
    Eigen::Vector3i f(
        new_index[mesh->faces[i][0]], new_index[mesh->faces[i][1]], new_index[mesh->faces[i][2]]);
    // Rotate (keeping the orientation) so the smallest index comes first.
    while (f[0] > f[1] || f[0] > f[2]) f = Eigen::Vector3i(f[1], f[2], f[0]);
    faces.push_back({f[0], f[1], f[2], mesh->face_parts.empty() ? 0 : mesh->face_parts[i]});
  }
  std::sort(faces.begin(), faces.end());
  for (size_t i = 0; i < faces.size(); ++i) {
    mesh->faces[i] = Eigen::Vector3i(faces[i][0], faces[i][1], faces[i][2]);
    if (!mesh->face_parts.empty()) mesh->face_parts[i] = faces[i][3];
  }
}

}  // namespace

TriangleMesh BuildPrism(const Polygon2d& polygon,
                        double z_min,
                        double z_max,
                        const std::string& part) {
  if (!(z_max > z_min) || !std::isfinite(z_min) || !std::isfinite(z_max)) {
    throw std::invalid_argument("BuildPrism: need finite z_min < z_max");
  }
  // Outer loop counter-clockwise and holes clockwise: then "solid on the left" holds for every
  // loop, and one wall rule orients all side faces outward.
  std::vector<std::vector<Eigen::Vector2d>> loops;
  CheckLoop(polygon.outer, "BuildPrism");
  loops.push_back(Oriented(polygon.outer, true));
  for (const auto& hole : polygon.holes) {
    CheckLoop(hole, "BuildPrism");
    loops.push_back(Oriented(hole, false));
  }
  std::vector<Eigen::Vector2d> points;
  for (const auto& loop : loops) points.insert(points.end(), loop.begin(), loop.end());
  const int n = static_cast<int>(points.size());

  Cdt cdt;
  std::vector<Cdt::Vertex_handle> handles(n);
  for (int i = 0; i < n; ++i) {
    handles[i] = cdt.insert(Cdt::Point(points[i].x(), points[i].y()));
    handles[i]->info() = i;
  }
  if (static_cast<int>(cdt.number_of_vertices()) != n) {
    throw std::invalid_argument("BuildPrism: repeated polygon vertex");
  }
  int offset = 0;
  for (const auto& loop : loops) {
    const int size = static_cast<int>(loop.size());
    for (int i = 0; i < size; ++i) {
      cdt.insert_constraint(handles[offset + i], handles[offset + (i + 1) % size]);
    }
    offset += size;
  }
  if (static_cast<int>(cdt.number_of_vertices()) != n) {
    throw std::invalid_argument("BuildPrism: polygon loops intersect");
  }
  MarkNestingLevels(&cdt);

  TriangleMesh mesh;
  const int part_index = mesh.AddPart(part);
  for (const Eigen::Vector2d& p : points) mesh.vertices.emplace_back(p.x(), p.y(), z_min);
  for (const Eigen::Vector2d& p : points) mesh.vertices.emplace_back(p.x(), p.y(), z_max);
  offset = 0;
  for (const auto& loop : loops) {
    const int size = static_cast<int>(loop.size());
    for (int i = 0; i < size; ++i) {
      const int p = offset + i;
      const int q = offset + (i + 1) % size;
      mesh.faces.emplace_back(p, q, n + q);
      mesh.faces.emplace_back(p, n + q, n + p);
    }
    offset += size;
  }
  int cap_triangles = 0;
  for (const Cdt::Face_handle face : cdt.finite_face_handles()) {
    if (face->info().nesting_level % 2 != 1) continue;
    const int a = face->vertex(0)->info();
    const int b = face->vertex(1)->info();
    const int c = face->vertex(2)->info();
    mesh.faces.emplace_back(n + a, n + b, n + c);  // CGAL faces are counter-clockwise: top faces up
    mesh.faces.emplace_back(c, b, a);
    ++cap_triangles;
  }
  // Euler's formula for a triangulated polygon with h holes and no interior vertices: n + 2h - 2
  // triangles. Anything else means the loops were nested or touching in a way we cannot extrude.
  if (cap_triangles != n + 2 * static_cast<int>(polygon.holes.size()) - 2) {
    throw std::invalid_argument("BuildPrism: holes must lie strictly inside the outer loop");
  }
  mesh.face_parts.assign(mesh.faces.size(), part_index);
  return mesh;
}

std::vector<Polygon2d> BooleanPolygons(const std::vector<std::vector<Eigen::Vector2d>>& add,
                                       const std::vector<std::vector<Eigen::Vector2d>>& subtract) {
  CGAL::Polygon_set_2<Epeck> set;
  for (const auto& loop : add) set.join(ToCgalPolygon(loop));
  for (const auto& loop : subtract) set.difference(ToCgalPolygon(loop));
  std::vector<CGAL::Polygon_with_holes_2<Epeck>> pieces;
  set.polygons_with_holes(std::back_inserter(pieces));
  std::vector<Polygon2d> out;
  for (const auto& piece : pieces) {
    Polygon2d polygon;
    polygon.outer = ToLoop(piece.outer_boundary());
    for (auto hole = piece.holes_begin(); hole != piece.holes_end(); ++hole) {
      polygon.holes.push_back(ToLoop(*hole));
    }
    out.push_back(std::move(polygon));
  }
  return out;
}

int RemoveZeroAreaFaces(TriangleMesh* mesh) {
  int zero = 0;
  for (size_t i = 0; i < mesh->faces.size(); ++i) {
    if (FaceArea(*mesh, static_cast<int>(i)) <= 0.0) ++zero;
  }
  if (zero == 0) return 0;
  using DoubleMesh = CGAL::Surface_mesh<Epick::Point_3>;
  DoubleMesh sm;
  if (!FillSurfaceMesh(*mesh, &sm)) {
    throw std::runtime_error("RemoveZeroAreaFaces: the mesh is not a manifold surface");
  }
  auto part = sm.add_property_map<DoubleMesh::Face_index, int>("f:part", 0).first;
  if (mesh->HasParts()) {
    for (const DoubleMesh::Face_index f : sm.faces()) part[f] = mesh->face_parts[f.idx()];
  }
  // Collinear triples are decided with exact predicates on the double coordinates, the same
  // points FaceArea measured.
  if (!CGAL::Polygon_mesh_processing::remove_degenerate_faces(sm)) {
    throw std::runtime_error("RemoveZeroAreaFaces: " + std::to_string(zero) +
                             " zero-area faces, not all removable");
  }
  sm.collect_garbage();
  TriangleMesh clean;
  clean.part_names = mesh->part_names;
  CopyTriangles(sm, "RemoveZeroAreaFaces: the removal", &clean);
  if (mesh->HasParts()) {
    for (const DoubleMesh::Face_index f : sm.faces()) clean.face_parts.push_back(part[f]);
  }
  *mesh = std::move(clean);
  return zero;
}

TriangleMesh UnionMeshes(const TriangleMesh& a, const TriangleMesh& b) {
  return BooleanMeshes({a, b}, {});
}

TriangleMesh BooleanMeshes(const std::vector<TriangleMesh>& add,
                           const std::vector<TriangleMesh>& subtract) {
  if (add.empty()) throw std::invalid_argument("BooleanMeshes: nothing to add");
  std::vector<const TriangleMesh*> inputs;
  for (const TriangleMesh& mesh : add) inputs.push_back(&mesh);
  for (const TriangleMesh& mesh : subtract) inputs.push_back(&mesh);
  for (const TriangleMesh* mesh : inputs) {
    if (!mesh->HasParts()) throw std::invalid_argument("BooleanMeshes: inputs need labels");
  }
  ExactMesh exact_result = ToExactMesh(add.front());
  const auto apply = [&](const TriangleMesh& mesh, bool is_union) {
    ExactMesh exact_input = ToExactMesh(mesh);
    ExactMesh exact_output;
    const bool ok = is_union ? CGAL::Polygon_mesh_processing::corefine_and_compute_union(
                                   exact_result, exact_input, exact_output)
                             : CGAL::Polygon_mesh_processing::corefine_and_compute_difference(
                                   exact_result, exact_input, exact_output);
    if (!ok) {
      throw std::runtime_error(
          std::string("BooleanMeshes: corefinement could not build a manifold ") +
          (is_union ? "union" : "difference"));
    }
    if (exact_output.has_garbage()) exact_output.collect_garbage();
    exact_result = std::move(exact_output);
  };
  for (size_t i = 1; i < add.size(); ++i) apply(add[i], true);
  for (const TriangleMesh& mesh : subtract) apply(mesh, false);
  if (exact_result.number_of_faces() == 0) {
    throw std::runtime_error("BooleanMeshes: the result is empty");
  }

  TriangleMesh out;
  std::vector<std::vector<int>> input_parts;  // per input, its part indices in `out`
  for (const TriangleMesh* mesh : inputs) {
    std::vector<int> parts(mesh->part_names.size());
    for (size_t i = 0; i < parts.size(); ++i) parts[i] = out.AddPart(mesh->part_names[i]);
    input_parts.push_back(std::move(parts));
  }
  CopyTriangles(exact_result, "BooleanMeshes: corefinement", &out);

  // Label transfer: each output face is a piece of one input face, so the input face nearest to its
  // centroid (distance ~0) is where it came from. Where two inputs share a coplanar patch either is
  // right.
  using Triangle = Epick::Triangle_3;
  using Primitive = CGAL::AABB_triangle_primitive<Epick, std::vector<Triangle>::const_iterator>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Epick, Primitive>>;
  std::vector<Triangle> triangles;
  std::vector<int> triangle_part;
  const auto add_triangles = [&](const TriangleMesh& mesh, const std::vector<int>& remap) {
    for (size_t i = 0; i < mesh.faces.size(); ++i) {
      const Eigen::Vector3i& f = mesh.faces[i];
      const auto point = [&](int k) {
        const Eigen::Vector3d& v = mesh.vertices[f[k]];
        return Epick::Point_3(v.x(), v.y(), v.z());
      };
      triangles.emplace_back(point(0), point(1), point(2));
      const int part = mesh.face_parts[i];
      triangle_part.push_back(remap[part]);
    }
  };
  for (size_t i = 0; i < inputs.size(); ++i) add_triangles(*inputs[i], input_parts[i]);
  Tree tree(triangles.cbegin(), triangles.cend());
  tree.accelerate_distance_queries();
  out.face_parts.reserve(out.faces.size());
  for (const Eigen::Vector3i& f : out.faces) {
    const Eigen::Vector3d c = (out.vertices[f[0]] + out.vertices[f[1]] + out.vertices[f[2]]) / 3.0;
    const auto nearest = tree.closest_point_and_primitive(Epick::Point_3(c.x(), c.y(), c.z()));
    out.face_parts.push_back(triangle_part[nearest.second - triangles.cbegin()]);
  }
  Canonicalize(&out);
  return out;
}

}  // namespace gf
