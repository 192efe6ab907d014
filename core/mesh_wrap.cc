#include "core/mesh_wrap.h"

#include "core/mesh_query.h"
#include "core/options.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/alpha_wrap_3.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

namespace gf {
namespace {

using Point = CGAL::Exact_predicates_inexact_constructions_kernel::Point_3;

// The largest distance from a vertex of `mesh` to the surface of `surface`.
double LargestDistance(const TriangleMesh& mesh, const MeshQuery& surface) {
  double largest = 0.0;
  for (const Eigen::Vector3d& v : mesh.vertices)
    largest = std::max(largest, surface.Nearest(v).first);
  return largest;
}

}  // namespace

void MeshWrapOptions::Check() const {
  CheckOption(alpha_fraction > 0.0 && alpha_fraction <= 0.5,
              "wrap_alpha",
              "a share of the object's largest side in (0, 0.5]");
  CheckOption(offset_fraction > 0.0 && offset_fraction <= 0.1,
              "wrap_offset",
              "a share of the object's largest side in (0, 0.1]");
  CheckOption(max_deviation_fraction > 0.0,
              "max_wrap_deviation",
              "a share of the object's largest side > 0");
}

std::string MeshWrapReport::Summary() const {
  std::ostringstream out;
  out << "alpha-wrapped (alpha " << alpha * 1e3 << " mm, offset " << offset * 1e3
      << " mm): " << faces << " faces, at most " << deviation * 1e3
      << " mm from the input (the input at most " << input_to_wrap * 1e3 << " mm from it)"
      << (accepted ? "" : " (refused)");
  return out.str();
}

TriangleMesh WrapMesh(const TriangleMesh& input,
                      const MeshWrapOptions& options,
                      MeshWrapReport* report) {
  options.Check();
  *report = MeshWrapReport();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const Eigen::Vector3d& v : input.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const double size = input.vertices.empty() ? 0.0 : (hi - lo).maxCoeff();
  TriangleMesh out;
  if (!(size > 0.0) || input.faces.empty()) return out;
  report->alpha = options.alpha_fraction * size;
  report->offset = options.offset_fraction * size;

  std::vector<Point> points;
  points.reserve(input.vertices.size());
  for (const Eigen::Vector3d& v : input.vertices) points.emplace_back(v.x(), v.y(), v.z());
  std::vector<std::array<size_t, 3>> faces;
  faces.reserve(input.faces.size());
  for (const Eigen::Vector3i& f : input.faces) {
    faces.push_back({size_t(f[0]), size_t(f[1]), size_t(f[2])});
  }
  CGAL::Surface_mesh<Point> wrap;
  CGAL::alpha_wrap_3(points, faces, report->alpha, report->offset, wrap);

  std::vector<int> index(wrap.number_of_vertices() + wrap.number_of_removed_vertices(), -1);
  for (auto v : wrap.vertices()) {
    index[v] = static_cast<int>(out.vertices.size());
    const Point& p = wrap.point(v);
    out.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  for (auto f : wrap.faces()) {
    Eigen::Vector3i face;
    int k = 0;
    for (auto v : wrap.vertices_around_face(wrap.halfedge(f))) {
      if (k < 3) face[k] = index[v];
      ++k;
    }
    if (k == 3) out.faces.push_back(face);
  }
  report->faces = static_cast<int>(out.faces.size());
  if (out.faces.empty()) return out;  // not accepted
  const MeshQuery input_surface(input);
  if (input.HasParts()) {
    out.part_names = input.part_names;
    for (const Eigen::Vector3i& f : out.faces) {
      const Eigen::Vector3d c =
          (out.vertices[f[0]] + out.vertices[f[1]] + out.vertices[f[2]]) / 3.0;
      out.face_parts.push_back(input.face_parts[input_surface.Nearest(c).second]);
    }
  }
  report->deviation = LargestDistance(out, input_surface);
  report->input_to_wrap = LargestDistance(input, MeshQuery(out));
  report->accepted = ComputeTopology(out).IsWatertight() &&
                     report->deviation <= options.max_deviation_fraction * size;
  return out;
}

}  // namespace gf
