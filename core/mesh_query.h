// Geometric queries against one object mesh: ray casts, inside tests, box overlap, surface
// sampling.
//
// Built once per object (a CGAL AABB tree over the faces) and then read-only: any number of threads
// may query one MeshQuery at the same time. CGAL stays inside mesh_query.cc.
#pragma once

#include "core/gripper.h"
#include "core/mesh.h"

#include <Eigen/Core>

#include <memory>
#include <optional>
#include <utility>
#include <vector>

namespace gf {

class Rng;

struct RayHit {
  double distance = 0.0;  // along the unit direction, m
  int face = -1;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // outward face normal
};

struct SurfaceSample {
  Eigen::Vector3d point;
  Eigen::Vector3d normal;  // outward face normal
  int face;
};

class MeshQuery {
 public:
  // The mesh is copied; for inside tests it must be watertight with outward normals.
  explicit MeshQuery(const TriangleMesh& mesh);
  ~MeshQuery();
  MeshQuery(const MeshQuery&) = delete;
  MeshQuery& operator=(const MeshQuery&) = delete;

  const TriangleMesh& mesh() const;
  const MassProperties& properties() const;

  // Nearest hit of the ray origin + t·direction, 0 < t ≤ max_distance (direction need not be unit).
  std::optional<RayHit> FirstHit(const Eigen::Vector3d& origin,
                                 const Eigen::Vector3d& direction,
                                 double max_distance = 1e9) const;
  // True when the point is strictly inside the closed surface.
  bool Contains(const Eigen::Vector3d& point) const;
  // True when the solid box (object frame) and the solid object overlap: the surface crosses the
  // box, the box lies inside the object, or the object lies inside the box.
  bool Overlaps(const OrientedBox& box_obj) const;
  // A point on the surface, uniform by area.
  SurfaceSample SampleSurface(Rng* rng) const;
  // The distance (m) from a point to the surface, and the face nearest to it.
  std::pair<double, int> Nearest(const Eigen::Vector3d& point) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// True when a solid oriented box and a triangle intersect (separating-axis test, 13 axes).
bool BoxIntersectsTriangle(const OrientedBox& box,
                           const Eigen::Vector3d& a,
                           const Eigen::Vector3d& b,
                           const Eigen::Vector3d& c);

}  // namespace gf
