// Watertight, part-labelled primitive meshes: the building blocks of the procedural object
// generator.
//
// Every builder returns a closed, 2-manifold TriangleMesh with outward (counter-clockwise) faces
// and a part label on every face, in metres, in the frame stated per function. Builders throw
// std::invalid_argument on input they cannot turn into a closed surface, so a generator bug
// surfaces where it happens instead of as a leaky mesh three stages later.
//
// Reproducibility: the generator promises bit-identical meshes on every machine, so nothing here
// calls libm's sin/cos (their last bits differ between C libraries); CosSin() below uses + - * /
// only, and std::sqrt, which IEEE 754 rounds correctly everywhere. The CGAL-backed functions
// (BuildPrism, BooleanPolygons, UnionMeshes) are deterministic for a given CGAL version. All of it
// assumes no fused multiply-add contraction (compile with -ffp-contract=off).
#pragma once

#include "core/mesh.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <functional>
#include <string>
#include <vector>

namespace gf {

// (cos angle, sin angle), angle in radians, accurate to about one ulp for |angle| < 1e5. Evaluated
// with
// + - * / only so the bits do not depend on the C library.
Eigen::Vector2d CosSin(double angle);

// `segments` + 1 points on the ellipse centre + (a cos t, b sin t), semi_axes = (a, b), for t going
// from angle_begin to angle_end (radians) in equal steps; both ends included.
std::vector<Eigen::Vector2d> EllipseArc(const Eigen::Vector2d& centre,
                                        const Eigen::Vector2d& semi_axes,
                                        double angle_begin,
                                        double angle_end,
                                        int segments);

// A closed polygon of `segments` vertices on that ellipse, counter-clockwise, first vertex at t =
// 0.
std::vector<Eigen::Vector2d> EllipsePolygon(const Eigen::Vector2d& centre,
                                            const Eigen::Vector2d& semi_axes,
                                            int segments);

// A simple polygon with holes in the plane. Loops are implicitly closed (do not repeat the first
// point); any orientation is accepted, builders normalise it.
struct Polygon2d {
  std::vector<Eigen::Vector2d> outer;
  std::vector<std::vector<Eigen::Vector2d>> holes;
};

// Twice the signed area of a closed loop: positive when counter-clockwise.
double SignedArea2(const std::vector<Eigen::Vector2d>& loop);

// Surface of revolution about the z axis of an open (r, z) profile polyline that starts and ends on
// the axis (r == 0) with every other point at r > 0, so the result has sphere topology: a solid
// cylinder is (0,0) (R,0) (R,H) (0,H); a cup with walls is outside up, over the rim, inside down:
// (0,0) (R,0) (R,H) (R-w,H) (R-w,b) (0,b). Either traversal direction works (the builder orients
// faces outward). `segment_parts[i]` labels the faces swept by profile segment i -> i+1 (size =
// profile size - 1). `segments` vertices per ring, the first at +x. Frame: the profile's z, the
// axis through the origin. Because the rings are inscribed regular polygons, the volume is exactly
// n sin(2 pi / n) / (2 pi) times the continuous Pappus volume of the profile polygon.
TriangleMesh BuildRevolution(const std::vector<Eigen::Vector2d>& profile,
                             const std::vector<std::string>& segment_parts,
                             int segments);
// The same with one part for the whole surface.
TriangleMesh BuildRevolution(const std::vector<Eigen::Vector2d>& profile,
                             const std::string& part,
                             int segments);

// Right prism: `polygon` (in the xy plane) extruded from z_min to z_max. The caps are triangulated
// with a constrained Delaunay triangulation that uses the loop vertices only (no Steiner points).
// Throws when loops cross or touch (the triangulation would have to add vertices there).
TriangleMesh BuildPrism(const Polygon2d& polygon,
                        double z_min,
                        double z_max,
                        const std::string& part);

// Exact 2-D booleans: the union of the `add` loops minus the union of the `subtract` loops, as a
// list of polygons with holes (several when the result is disconnected). Each input loop must be
// simple. Coordinates are rounded back to double once, at the end.
std::vector<Polygon2d> BooleanPolygons(const std::vector<std::vector<Eigen::Vector2d>>& add,
                                       const std::vector<std::vector<Eigen::Vector2d>>& subtract);

// Box with edge lengths `size`, centred on the origin of its own frame and placed by `pose`
// (T_object_box). When max_edge_length > 0 every side is split into a grid whose cells are at most
// that long (shared grid lines keep it watertight); 0 gives the minimal 12 triangles.
TriangleMesh BuildBox(const Eigen::Vector3d& size,
                      const Eigen::Affine3d& pose,
                      const std::string& part,
                      double max_edge_length = 0.0);

// Tube of circular cross-section `radius` swept along the open polyline `path` (object frame), with
// flat end caps. Rings sit in the plane normal to the averaged tangent at each path vertex and are
// carried along by parallel transport (no twist), `segments` vertices per ring. The path should
// bend gently (well under 90 degrees per vertex, radius of curvature above `radius`), otherwise the
// tube would intersect itself; sharp reversals throw.
TriangleMesh BuildTube(const std::vector<Eigen::Vector3d>& path,
                       double radius,
                       int segments,
                       const std::string& part);

// Superellipsoid (|x/a|^(2/e2) + |y/b|^(2/e2))^(e2/e1) + |z/c|^(2/e1) = 1 with semi_axes (a, b, c),
// centred on the origin of its own frame and placed by `pose` (T_object_quadric): e = 1 gives the
// ellipsoid, smaller exponents square it off towards a box, 2 pinches it towards an octahedron.
// The exponents must be multiples of 0.25 in [0.5, 2] (then |c|^e needs only sqrt and products,
// bit-identical everywhere; below 0.5 the flat sides would carry near-degenerate triangles).
// `segments` (even, >= 8) vertices per ring and segments / 2 latitude steps between the poles.
TriangleMesh BuildSuperquadric(const Eigen::Vector3d& semi_axes,
                               double exponent_vertical,
                               double exponent_around,
                               int segments,
                               const Eigen::Affine3d& pose,
                               const std::string& part);

// Exact 3-D booleans of closed, labelled, self-intersection-free meshes: the union of `add` minus
// every mesh of `subtract`, all on exact (Epeck) arithmetic and rounded to double once at the end
// (rounding between operations could make the next input self-intersect). Labels and ordering as
// for UnionMeshes below; the faces a subtracted mesh carves keep that mesh's part. Throws
// std::runtime_error when CGAL cannot produce a manifold result.
TriangleMesh BooleanMeshes(const std::vector<TriangleMesh>& add,
                           const std::vector<TriangleMesh>& subtract);

// Boolean union of two closed, labelled, self-intersection-free meshes, computed with CGAL's
// corefinement on exact (Epeck) arithmetic and rounded to double once at the end. Every output face
// takes the part of the nearest input face (its centroid lies on one of them), and the part names
// are a's followed by b's new ones. Vertices come out sorted by position and faces by vertex index
// (CGAL's own numbering depends on heap addresses). Throws std::runtime_error when CGAL cannot
// produce a manifold result. Coplanar overlapping faces are handled (exact predicates) but give
// slivers; the generator avoids them.
TriangleMesh UnionMeshes(const TriangleMesh& a, const TriangleMesh& b);

// Replaces all labels of `mesh`: face f gets part_names[part_of(centroid of f)]. Used to split one
// extruded outline into parts (scissors blades vs handles). part_of must return a valid index.
void LabelFacesByCentroid(const std::vector<std::string>& part_names,
                          const std::function<int(const Eigen::Vector3d&)>& part_of,
                          TriangleMesh* mesh);

// Removes the faces of zero area (three collinear points) by CGAL's edge collapses and flips,
// keeping the surface closed and each remaining face's part. Corefinement leaves slivers of
// ~1e-22 m² that rounding (the union's, RestOnGround's shift) can flatten to exactly zero; 2 % of
// the procedural hammers had two. Returns how many there were (0: the mesh is untouched); throws
// std::runtime_error when some cannot be removed or the mesh is not a manifold surface.
int RemoveZeroAreaFaces(TriangleMesh* mesh);

// Translates `mesh` so its bounding box is centred on x = y = 0 and its lowest point is at z = 0.
void RestOnGround(TriangleMesh* mesh);

}  // namespace gf
