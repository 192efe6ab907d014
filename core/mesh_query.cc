#include "core/mesh_query.h"

#include "core/rng.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace gf {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using Iterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, Iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

Point ToPoint(const Eigen::Vector3d& v) { return Point(v.x(), v.y(), v.z()); }

}  // namespace

struct MeshQuery::Impl {
  TriangleMesh mesh;
  MassProperties props;
  std::vector<Triangle> triangles;
  std::vector<Eigen::Vector3d> normals;
  std::vector<double> cumulative_area;  // for area-weighted sampling
  Tree tree;
};

MeshQuery::MeshQuery(const TriangleMesh& mesh) : impl_(std::make_unique<Impl>()) {
  if (mesh.faces.empty()) throw std::invalid_argument("MeshQuery: the mesh has no faces");
  impl_->mesh = mesh;
  impl_->props = ComputeMassProperties(mesh);
  impl_->triangles.reserve(mesh.faces.size());
  double area = 0.0;
  for (size_t i = 0; i < mesh.faces.size(); ++i) {
    const Eigen::Vector3i& f = mesh.faces[i];
    impl_->triangles.emplace_back(
        ToPoint(mesh.vertices[f[0]]), ToPoint(mesh.vertices[f[1]]), ToPoint(mesh.vertices[f[2]]));
    impl_->normals.push_back(FaceNormal(mesh, static_cast<int>(i)));
    area += FaceArea(mesh, static_cast<int>(i));
    impl_->cumulative_area.push_back(area);
  }
  impl_->tree.insert(impl_->triangles.begin(), impl_->triangles.end());
  // Build now: CGAL builds lazily on the first query, which would race between threads.
  impl_->tree.build();
}

MeshQuery::~MeshQuery() = default;

const TriangleMesh& MeshQuery::mesh() const { return impl_->mesh; }
const MassProperties& MeshQuery::properties() const { return impl_->props; }

std::optional<RayHit> MeshQuery::FirstHit(const Eigen::Vector3d& origin,
                                          const Eigen::Vector3d& direction,
                                          double max_distance) const {
  const double norm = direction.norm();
  if (!(norm > 0.0)) throw std::invalid_argument("MeshQuery::FirstHit: zero direction");
  const Eigen::Vector3d unit = direction / norm;
  // Fast path: the tree's nearest-first traversal. It is exact whenever its answer is a proper
  // crossing ahead of the origin; a ray starting on the surface (t = 0) or running inside a face's
  // plane takes the exhaustive path below, which skips those hits.
  const Kernel::Ray_3 ray(ToPoint(origin), Kernel::Vector_3(unit.x(), unit.y(), unit.z()));
  if (const auto first = impl_->tree.first_intersection(ray)) {
    if (const Point* p = boost::get<Point>(&first->first)) {
      const Eigen::Vector3d point(p->x(), p->y(), p->z());
      const double t = (point - origin).dot(unit);
      if (t > 1e-12) {
        if (t > max_distance) return std::nullopt;
        const int face = static_cast<int>(first->second - impl_->triangles.begin());
        return RayHit{t, face, point, impl_->normals[face]};
      }
    }
  } else {
    return std::nullopt;
  }
  const Kernel::Segment_3 segment(ToPoint(origin), ToPoint(origin + max_distance * unit));
  std::vector<Tree::Intersection_and_primitive_id<Kernel::Segment_3>::Type> hits;
  impl_->tree.all_intersections(segment, std::back_inserter(hits));
  std::optional<RayHit> best;
  for (const auto& hit : hits) {
    const Point* p = boost::get<Point>(&hit.first);
    if (p == nullptr) continue;  // the segment lies in the triangle's plane: no crossing
    const Eigen::Vector3d point(p->x(), p->y(), p->z());
    const double t = (point - origin).dot(unit);
    const int face = static_cast<int>(hit.second - impl_->triangles.begin());
    // Ties (an edge shared by two faces) go to the lower face index, so results never depend on
    // the traversal order.
    if (t > 0.0 && (!best || t < best->distance || (t == best->distance && face < best->face))) {
      best = RayHit{t, face, point, impl_->normals[face]};
    }
  }
  return best;
}

bool MeshQuery::Contains(const Eigen::Vector3d& point) const {
  // Parity of crossings along three fixed, skewed directions; the majority vote makes a ray that
  // grazes an edge or vertex (counted twice or not at all) harmless.
  static const Eigen::Vector3d kDirections[3] = {Eigen::Vector3d(0.5773, 0.5774, 0.5775),
                                                 Eigen::Vector3d(-0.6234, 0.4123, 0.6645),
                                                 Eigen::Vector3d(0.1357, -0.8642, -0.4846)};
  const double length =
      2.0 * (impl_->props.Extent().norm() + (point - impl_->props.centroid).norm()) + 1.0;
  int inside_votes = 0;
  for (const Eigen::Vector3d& d : kDirections) {
    const Kernel::Segment_3 segment(ToPoint(point), ToPoint(point + length * d.normalized()));
    inside_votes += impl_->tree.number_of_intersected_primitives(segment) % 2;
  }
  return inside_votes >= 2;
}

bool MeshQuery::Overlaps(const OrientedBox& box) const {
  // World-aligned bounds of the box for the tree's broad phase.
  const Eigen::Vector3d half = 0.5 * (box.rotation.cwiseAbs() * box.size);
  const Eigen::Vector3d lo = box.center - half, hi = box.center + half;
  const Eigen::Vector3d& obj_lo = impl_->props.bbox_min;
  const Eigen::Vector3d& obj_hi = impl_->props.bbox_max;
  if ((lo.array() > obj_hi.array()).any() || (hi.array() < obj_lo.array()).any()) return false;
  const CGAL::Bbox_3 bounds(lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z());
  std::vector<Primitive::Id> candidates;
  impl_->tree.all_intersected_primitives(bounds, std::back_inserter(candidates));
  for (const Primitive::Id& id : candidates) {
    const Eigen::Vector3i& f = impl_->mesh.faces[id - impl_->triangles.begin()];
    if (BoxIntersectsTriangle(box,
                              impl_->mesh.vertices[f[0]],
                              impl_->mesh.vertices[f[1]],
                              impl_->mesh.vertices[f[2]])) {
      return true;
    }
  }
  // No surface crossing: either one solid holds the other entirely, or they are apart. The box can
  // only lie inside the object when its bounds lie inside the object's, which spares most boxes the
  // costly inside test (three ray casts).
  const bool box_within_object_bounds =
      (lo.array() >= obj_lo.array()).all() && (hi.array() <= obj_hi.array()).all();
  return (box_within_object_bounds && Contains(box.center)) ||
         box.Contains(impl_->mesh.vertices.front());
}

std::pair<double, int> MeshQuery::Nearest(const Eigen::Vector3d& point) const {
  const Point p = ToPoint(point);
  const auto [closest, face] = impl_->tree.closest_point_and_primitive(p);
  return {std::sqrt(CGAL::squared_distance(p, closest)),
          static_cast<int>(face - impl_->triangles.cbegin())};
}

SurfaceSample MeshQuery::SampleSurface(Rng* rng) const {
  const std::vector<double>& cumulative = impl_->cumulative_area;
  const double target = rng->Uniform() * cumulative.back();
  const int face = static_cast<int>(std::min<size_t>(
      std::upper_bound(cumulative.begin(), cumulative.end(), target) - cumulative.begin(),
      cumulative.size() - 1));
  // Uniform point in the triangle by the square-root method.
  const double r1 = std::sqrt(rng->Uniform()), r2 = rng->Uniform();
  const Eigen::Vector3i& f = impl_->mesh.faces[face];
  const Eigen::Vector3d& a = impl_->mesh.vertices[f[0]];
  const Eigen::Vector3d& b = impl_->mesh.vertices[f[1]];
  const Eigen::Vector3d& c = impl_->mesh.vertices[f[2]];
  return {(1.0 - r1) * a + r1 * (1.0 - r2) * b + r1 * r2 * c, impl_->normals[face], face};
}

bool BoxIntersectsTriangle(const OrientedBox& box,
                           const Eigen::Vector3d& a,
                           const Eigen::Vector3d& b,
                           const Eigen::Vector3d& c) {
  // Work in the box frame, where the box is [-h, h].
  const Eigen::Matrix3d Rt = box.rotation.transpose();
  const Eigen::Vector3d v[3] = {
      Rt * (a - box.center), Rt * (b - box.center), Rt * (c - box.center)};
  const Eigen::Vector3d h = 0.5 * box.size;
  const auto separated = [&](const Eigen::Vector3d& axis) {
    const double p0 = axis.dot(v[0]), p1 = axis.dot(v[1]), p2 = axis.dot(v[2]);
    const double r =
        h.x() * std::abs(axis.x()) + h.y() * std::abs(axis.y()) + h.z() * std::abs(axis.z());
    return std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r;
  };
  // The box's face normals.
  for (int k = 0; k < 3; ++k) {
    if (std::min({v[0][k], v[1][k], v[2][k]}) > h[k] ||
        std::max({v[0][k], v[1][k], v[2][k]}) < -h[k]) {
      return false;
    }
  }
  const Eigen::Vector3d e[3] = {v[1] - v[0], v[2] - v[1], v[0] - v[2]};
  if (separated(e[0].cross(e[1]))) return false;  // the triangle's normal
  for (const Eigen::Vector3d& edge : e) {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d axis = Eigen::Vector3d::Unit(k).cross(edge);
      if (axis.squaredNorm() > 1e-30 && separated(axis)) return false;
    }
  }
  return true;
}

}  // namespace gf
