#include "core/mesh_wrap.h"

#include "core/mesh_query.h"
#include "core/options.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/distance.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/alpha_wrap_3.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

namespace gf {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using Point = CGAL::Exact_predicates_inexact_constructions_kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;

// The Hausdorff estimates sample a surface on a grid of α/2 per triangle (CGAL's grid sampling):
// within about α/4 of the true distance, and deterministic — the same mesh, the same verdict.
// (CGAL's random sampling, seeded, still gave other distances on the same wrap from run to run.)
auto GridSampling(double alpha) {
  return CGAL::parameters::use_grid_sampling(true).grid_spacing(0.5 * alpha);
}

// CGAL's approximate Hausdorff distance from the wrap to the input: points sampled on the wrap
// (its vertices, edges and faces), each measured to the nearest input face. The input is a
// triangle soup that need not be a valid CGAL mesh, so its side is our AABB tree (MeshQuery), not
// PMP::approximate_Hausdorff_distance, which takes two meshes.
double HausdorffWrapToInput(const SurfaceMesh& wrap, double alpha, const MeshQuery& input) {
  std::vector<Point> samples;
  PMP::sample_triangle_mesh(wrap, std::back_inserter(samples), GridSampling(alpha));
  double largest = 0.0;
  for (const Point& p : samples)
    largest = std::max(largest, input.Nearest(Eigen::Vector3d(p.x(), p.y(), p.z())).first);
  return largest;
}

// The other direction: the input soup sampled (vertices and faces), measured to the wrap. Large
// whenever the input has inner faces, which the wrap rightly drops.
double HausdorffInputToWrap(const std::vector<Point>& points,
                            const std::vector<std::array<size_t, 3>>& faces,
                            double alpha,
                            const SurfaceMesh& wrap) {
  std::vector<Point> samples(points);
  PMP::sample_triangle_soup(points, faces, std::back_inserter(samples), GridSampling(alpha));
  return PMP::max_distance_to_triangle_mesh<CGAL::Sequential_tag>(samples, wrap);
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
  SurfaceMesh wrap;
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
  report->deviation = HausdorffWrapToInput(wrap, report->alpha, input_surface);
  report->input_to_wrap = HausdorffInputToWrap(points, faces, report->alpha, wrap);
  report->accepted = ComputeTopology(out).IsWatertight() &&
                     report->deviation <= options.max_deviation_fraction * size;
  return out;
}

}  // namespace gf
