// Primitive builders that need no CGAL: revolution, box, tube, labelling helpers. The CGAL-backed
// ones (prism caps, 2-D booleans, mesh union) live in shape_builders_cgal.cc to keep this file
// light.
#include "datasets/shape_builders.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

namespace gf {
namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;

// Taylor polynomials on |r| <= pi/4, evaluated by Horner's rule. Truncation after r^17 / r^18
// leaves an error below 1e-19 there, far under one ulp.
double SinKernel(double r) {
  const double r2 = r * r;
  double p = 1.0 / 355687428096000.0;  // 1/17!
  p = p * r2 - 1.0 / 1307674368000.0;  // 1/15!
  p = p * r2 + 1.0 / 6227020800.0;     // 1/13!
  p = p * r2 - 1.0 / 39916800.0;       // 1/11!
  p = p * r2 + 1.0 / 362880.0;         // 1/9!
  p = p * r2 - 1.0 / 5040.0;           // 1/7!
  p = p * r2 + 1.0 / 120.0;            // 1/5!
  p = p * r2 - 1.0 / 6.0;              // 1/3!
  return r + r * r2 * p;
}

double CosKernel(double r) {
  const double r2 = r * r;
  double p = -1.0 / 6402373705728000.0;  // 1/18!
  p = p * r2 + 1.0 / 20922789888000.0;   // 1/16!
  p = p * r2 - 1.0 / 87178291200.0;      // 1/14!
  p = p * r2 + 1.0 / 479001600.0;        // 1/12!
  p = p * r2 - 1.0 / 3628800.0;          // 1/10!
  p = p * r2 + 1.0 / 40320.0;            // 1/8!
  p = p * r2 - 1.0 / 720.0;              // 1/6!
  p = p * r2 + 1.0 / 24.0;               // 1/4!
  return 1.0 - 0.5 * r2 + r2 * r2 * p;
}

void CheckFinite(const Eigen::Vector3d& p, const char* what) {
  if (!p.allFinite()) throw std::invalid_argument(std::string(what) + ": non-finite coordinate");
}

// Rotates v by the smallest rotation that takes unit vector `from` to unit vector `to` (Rodrigues'
// formula written with the dot and cross products, so no trigonometry is needed).
Eigen::Vector3d RotateMinimal(const Eigen::Vector3d& v,
                              const Eigen::Vector3d& from,
                              const Eigen::Vector3d& to) {
  const Eigen::Vector3d axis = from.cross(to);
  const double s = axis.norm();
  const double c = from.dot(to);
  if (s < 1e-15) return v;  // parallel: the callers reject reversals beforehand
  const Eigen::Vector3d k = axis / s;
  return v * c + k.cross(v) * s + k * (k.dot(v) * (1.0 - c));
}

// pose * p with a fixed summation order: Eigen may pick a different SIMD path (and so a different
// rounding) depending on the compiler and the instruction set.
Eigen::Vector3d ApplyAffine(const Eigen::Affine3d& pose, const Eigen::Vector3d& p) {
  const Eigen::Matrix4d& m = pose.matrix();
  Eigen::Vector3d out;
  for (int r = 0; r < 3; ++r) {
    out[r] = ((m(r, 0) * p.x() + m(r, 1) * p.y()) + m(r, 2) * p.z()) + m(r, 3);
  }
  return out;
}

}  // namespace

Eigen::Vector2d CosSin(double angle) {
  if (!std::isfinite(angle) || std::abs(angle) > 1e5) {
    throw std::invalid_argument("CosSin: angle must be finite and below 1e5 rad");
  }
  // Cody–Waite reduction by pi/2: the high part has 33 significant bits, so q * kPio2Hi is exact
  // for every quadrant count the range check allows.
  constexpr double kTwoOverPi = 0.63661977236758134308;
  constexpr double kPio2Hi = 1.57079632673412561417e+00;
  constexpr double kPio2Lo = 6.07710050650619224932e-11;
  const double q = std::round(angle * kTwoOverPi);
  const double r = (angle - q * kPio2Hi) - q * kPio2Lo;
  const double s = SinKernel(r);
  const double c = CosKernel(r);
  const long long quadrant = ((static_cast<long long>(q) % 4) + 4) % 4;
  switch (quadrant) {
    case 0:
      return {c, s};
    case 1:
      return {-s, c};
    case 2:
      return {-c, -s};
    default:
      return {s, -c};
  }
}

std::vector<Eigen::Vector2d> EllipseArc(const Eigen::Vector2d& centre,
                                        const Eigen::Vector2d& semi_axes,
                                        double angle_begin,
                                        double angle_end,
                                        int segments) {
  if (segments < 1) throw std::invalid_argument("EllipseArc: need at least one segment");
  std::vector<Eigen::Vector2d> points;
  points.reserve(segments + 1);
  for (int i = 0; i <= segments; ++i) {
    const double t = angle_begin + (angle_end - angle_begin) * i / segments;
    points.push_back(centre + semi_axes.cwiseProduct(CosSin(t)));
  }
  return points;
}

std::vector<Eigen::Vector2d> EllipsePolygon(const Eigen::Vector2d& centre,
                                            const Eigen::Vector2d& semi_axes,
                                            int segments) {
  if (segments < 3) throw std::invalid_argument("EllipsePolygon: need at least three segments");
  std::vector<Eigen::Vector2d> points = EllipseArc(centre, semi_axes, 0.0, kTwoPi, segments);
  points.pop_back();  // the closing point repeats the first
  return points;
}

double SignedArea2(const std::vector<Eigen::Vector2d>& loop) {
  double sum = 0.0;
  for (size_t i = 0; i < loop.size(); ++i) {
    const Eigen::Vector2d& a = loop[i];
    const Eigen::Vector2d& b = loop[(i + 1) % loop.size()];
    sum += a.x() * b.y() - b.x() * a.y();
  }
  return sum;
}

TriangleMesh BuildRevolution(const std::vector<Eigen::Vector2d>& profile,
                             const std::vector<std::string>& segment_parts,
                             int segments) {
  if (segments < 3) throw std::invalid_argument("BuildRevolution: need at least three segments");
  if (profile.size() < 3)
    throw std::invalid_argument("BuildRevolution: need at least three points");
  if (segment_parts.size() + 1 != profile.size()) {
    throw std::invalid_argument("BuildRevolution: need one part per profile segment");
  }
  if (profile.front().x() != 0.0 || profile.back().x() != 0.0) {
    throw std::invalid_argument("BuildRevolution: the profile must start and end on the axis");
  }
  for (size_t i = 0; i < profile.size(); ++i) {
    if (!profile[i].allFinite()) throw std::invalid_argument("BuildRevolution: non-finite point");
    if (i > 0 && i + 1 < profile.size() && !(profile[i].x() > 0.0)) {
      // An interior point on the axis would pinch the surface into a non-manifold vertex.
      throw std::invalid_argument("BuildRevolution: interior profile points need r > 0");
    }
    if (i > 0 && profile[i] == profile[i - 1]) {
      throw std::invalid_argument("BuildRevolution: repeated profile point");
    }
  }
  TriangleMesh mesh;
  for (const std::string& part : segment_parts) mesh.AddPart(part);

  // Faces come out outward when the (r, z) loop, closed along the axis, is counter-clockwise.
  std::vector<Eigen::Vector2d> points = profile;
  std::vector<std::string> parts = segment_parts;
  const double area2 = SignedArea2(points);
  if (area2 == 0.0) throw std::invalid_argument("BuildRevolution: the profile encloses no area");
  if (area2 < 0.0) {
    std::reverse(points.begin(), points.end());
    std::reverse(parts.begin(), parts.end());
  }

  std::vector<Eigen::Vector2d> ring(segments);
  for (int j = 0; j < segments; ++j) ring[j] = CosSin(kTwoPi * j / segments);
  std::vector<int> first_vertex(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    first_vertex[i] = static_cast<int>(mesh.vertices.size());
    const double r = points[i].x();
    const double z = points[i].y();
    if (r == 0.0) {
      mesh.vertices.emplace_back(0.0, 0.0, z);
    } else {
      for (int j = 0; j < segments; ++j)
        mesh.vertices.emplace_back(r * ring[j].x(), r * ring[j].y(), z);
    }
  }
  for (size_t i = 0; i + 1 < points.size(); ++i) {
    const int part = mesh.PartIndex(parts[i]);
    const int a = first_vertex[i];
    const int b = first_vertex[i + 1];
    const bool a_pole = points[i].x() == 0.0;
    const bool b_pole = points[i + 1].x() == 0.0;
    for (int j = 0; j < segments; ++j) {
      const int k = (j + 1) % segments;
      if (a_pole) {
        mesh.faces.emplace_back(a, b + k, b + j);
        mesh.face_parts.push_back(part);
      } else if (b_pole) {
        mesh.faces.emplace_back(a + j, a + k, b);
        mesh.face_parts.push_back(part);
      } else {
        mesh.faces.emplace_back(a + j, a + k, b + k);
        mesh.faces.emplace_back(a + j, b + k, b + j);
        mesh.face_parts.insert(mesh.face_parts.end(), 2, part);
      }
    }
  }
  return mesh;
}

TriangleMesh BuildRevolution(const std::vector<Eigen::Vector2d>& profile,
                             const std::string& part,
                             int segments) {
  const size_t count = profile.empty() ? 0 : profile.size() - 1;
  return BuildRevolution(profile, std::vector<std::string>(count, part), segments);
}

TriangleMesh BuildBox(const Eigen::Vector3d& size,
                      const Eigen::Affine3d& pose,
                      const std::string& part,
                      double max_edge_length) {
  if (!size.allFinite() || !(size.minCoeff() > 0.0)) {
    throw std::invalid_argument("BuildBox: sizes must be positive");
  }
  if (!(max_edge_length >= 0.0)) throw std::invalid_argument("BuildBox: negative max_edge_length");
  if (pose.linear().determinant() <= 0.0) {
    throw std::invalid_argument("BuildBox: pose must preserve orientation");
  }
  std::array<int, 3> cells;
  for (int a = 0; a < 3; ++a) {
    cells[a] = max_edge_length > 0.0
                   ? std::max(1, static_cast<int>(std::ceil(size[a] / max_edge_length)))
                   : 1;
  }
  TriangleMesh mesh;
  const int part_index = mesh.AddPart(part);
  // Grid vertices are keyed by their lattice coordinates, so the sides share their border vertices.
  std::map<std::array<int, 3>, int> vertex_of;
  const auto vertex = [&](const std::array<int, 3>& key) {
    const auto it = vertex_of.find(key);
    if (it != vertex_of.end()) return it->second;
    Eigen::Vector3d p;
    for (int a = 0; a < 3; ++a) p[a] = size[a] * (static_cast<double>(key[a]) / cells[a] - 0.5);
    const int index = static_cast<int>(mesh.vertices.size());
    mesh.vertices.push_back(ApplyAffine(pose, p));
    vertex_of.emplace(key, index);
    return index;
  };
  for (int axis = 0; axis < 3; ++axis) {
    // (u, v, axis) is right-handed, so a counter-clockwise (u, v) quad faces +axis.
    const int u = (axis + 1) % 3;
    const int v = (axis + 2) % 3;
    for (int side = 0; side < 2; ++side) {
      for (int i = 0; i < cells[u]; ++i) {
        for (int j = 0; j < cells[v]; ++j) {
          std::array<int, 4> quad;
          const int corners[4][2] = {{i, j}, {i + 1, j}, {i + 1, j + 1}, {i, j + 1}};
          for (int c = 0; c < 4; ++c) {
            std::array<int, 3> key;
            key[axis] = side * cells[axis];
            key[u] = corners[c][0];
            key[v] = corners[c][1];
            quad[c] = vertex(key);
          }
          if (side == 1) {
            mesh.faces.emplace_back(quad[0], quad[1], quad[2]);
            mesh.faces.emplace_back(quad[0], quad[2], quad[3]);
          } else {
            mesh.faces.emplace_back(quad[0], quad[2], quad[1]);
            mesh.faces.emplace_back(quad[0], quad[3], quad[2]);
          }
        }
      }
    }
  }
  mesh.face_parts.assign(mesh.faces.size(), part_index);
  return mesh;
}

TriangleMesh BuildTube(const std::vector<Eigen::Vector3d>& path,
                       double radius,
                       int segments,
                       const std::string& part) {
  if (path.size() < 2) throw std::invalid_argument("BuildTube: need at least two path points");
  if (!(radius > 0.0) || !std::isfinite(radius)) {
    throw std::invalid_argument("BuildTube: radius must be positive");
  }
  if (segments < 3) throw std::invalid_argument("BuildTube: need at least three segments");
  const size_t m = path.size();
  for (const Eigen::Vector3d& p : path) CheckFinite(p, "BuildTube");
  std::vector<Eigen::Vector3d> directions(m - 1);
  for (size_t i = 0; i + 1 < m; ++i) {
    const Eigen::Vector3d d = path[i + 1] - path[i];
    if (d.norm() == 0.0) throw std::invalid_argument("BuildTube: repeated path point");
    directions[i] = d.normalized();
  }
  std::vector<Eigen::Vector3d> tangents(m);
  tangents.front() = directions.front();
  tangents.back() = directions.back();
  for (size_t i = 1; i + 1 < m; ++i) {
    if (directions[i - 1].dot(directions[i]) <= 0.0) {
      throw std::invalid_argument("BuildTube: the path turns by 90 degrees or more at one vertex");
    }
    tangents[i] = (directions[i - 1] + directions[i]).normalized();
  }
  // Start the normal from the coordinate axis least aligned with the first tangent (first on ties).
  int axis = 0;
  for (int a = 1; a < 3; ++a) {
    if (std::abs(tangents[0][a]) < std::abs(tangents[0][axis])) axis = a;
  }
  Eigen::Vector3d normal = Eigen::Vector3d::Unit(axis);
  normal = (normal - normal.dot(tangents[0]) * tangents[0]).normalized();

  std::vector<Eigen::Vector2d> ring(segments);
  for (int j = 0; j < segments; ++j) ring[j] = CosSin(kTwoPi * j / segments);
  TriangleMesh mesh;
  const int part_index = mesh.AddPart(part);
  for (size_t i = 0; i < m; ++i) {
    if (i > 0) {
      normal = RotateMinimal(normal, tangents[i - 1], tangents[i]);
      normal = (normal - normal.dot(tangents[i]) * tangents[i]).normalized();
    }
    // (tangent, normal, binormal) is right-handed, so ring index j runs counter-clockwise about the
    // tangent, as the revolution rings do about +z.
    const Eigen::Vector3d binormal = tangents[i].cross(normal);
    for (int j = 0; j < segments; ++j) {
      mesh.vertices.push_back(path[i] + radius * (ring[j].x() * normal + ring[j].y() * binormal));
    }
  }
  const int start_centre = static_cast<int>(mesh.vertices.size());
  mesh.vertices.push_back(path.front());
  const int end_centre = start_centre + 1;
  mesh.vertices.push_back(path.back());
  for (int j = 0; j < segments; ++j) {
    const int k = (j + 1) % segments;
    for (size_t i = 0; i + 1 < m; ++i) {
      const int a = static_cast<int>(i) * segments;
      const int b = a + segments;
      mesh.faces.emplace_back(a + j, a + k, b + k);
      mesh.faces.emplace_back(a + j, b + k, b + j);
    }
    const int last = static_cast<int>(m - 1) * segments;
    mesh.faces.emplace_back(start_centre, k, j);
    mesh.faces.emplace_back(last + j, last + k, end_centre);
  }
  mesh.face_parts.assign(mesh.faces.size(), part_index);
  return mesh;
}

namespace {

// sign(c) |c|^(k/4) with only sqrt and products, so the bits do not depend on the C library.
double SignedQuarterPower(double c, int quarters) {
  const double q = std::sqrt(std::sqrt(std::abs(c)));
  double power = 1.0;
  for (int i = 0; i < quarters; ++i) power *= q;
  return c < 0.0 ? -power : power;
}

}  // namespace

TriangleMesh BuildSuperquadric(const Eigen::Vector3d& semi_axes,
                               double exponent_vertical,
                               double exponent_around,
                               int segments,
                               const Eigen::Affine3d& pose,
                               const std::string& part) {
  if (!(semi_axes.minCoeff() > 0.0) || !semi_axes.allFinite()) {
    throw std::invalid_argument("BuildSuperquadric: semi-axes must be positive");
  }
  if (segments < 8 || segments % 2 != 0) {
    throw std::invalid_argument("BuildSuperquadric: need an even segment count >= 8");
  }
  const auto quarters = [](double exponent) {
    const double k = exponent * 4.0;
    if (!(k >= 2.0 && k <= 8.0) || k != std::floor(k)) {
      throw std::invalid_argument(
          "BuildSuperquadric: exponents must be multiples of 0.25 in [0.5, 2]");
    }
    return static_cast<int>(k);
  };
  const int k_vertical = quarters(exponent_vertical);
  const int k_around = quarters(exponent_around);
  const int rings = segments / 2;  // latitude steps from pole to pole
  std::vector<Eigen::Vector2d> around(segments);
  for (int j = 0; j < segments; ++j) around[j] = CosSin(kTwoPi * j / segments);

  TriangleMesh mesh;
  const int part_index = mesh.AddPart(part);
  // Rings 1 .. rings-1 from the bottom, then the two poles.
  for (int i = 1; i < rings; ++i) {
    const Eigen::Vector2d latitude = CosSin(-0.25 * kTwoPi + 0.5 * kTwoPi * i / rings);
    const double radial = SignedQuarterPower(latitude.x(), k_vertical);
    const double z = SignedQuarterPower(latitude.y(), k_vertical);
    for (int j = 0; j < segments; ++j) {
      mesh.vertices.emplace_back(
          semi_axes.x() * radial * SignedQuarterPower(around[j].x(), k_around),
          semi_axes.y() * radial * SignedQuarterPower(around[j].y(), k_around),
          semi_axes.z() * z);
    }
  }
  const int bottom = static_cast<int>(mesh.vertices.size());
  mesh.vertices.emplace_back(0.0, 0.0, -semi_axes.z());
  const int top = bottom + 1;
  mesh.vertices.emplace_back(0.0, 0.0, semi_axes.z());
  const int last_ring = (rings - 2) * segments;
  for (int j = 0; j < segments; ++j) {
    const int k = (j + 1) % segments;
    for (int i = 0; i + 2 < rings; ++i) {
      const int a = i * segments;
      const int b = a + segments;
      mesh.faces.emplace_back(a + j, a + k, b + k);
      mesh.faces.emplace_back(a + j, b + k, b + j);
    }
    mesh.faces.emplace_back(bottom, k, j);
    mesh.faces.emplace_back(last_ring + j, last_ring + k, top);
  }
  mesh.face_parts.assign(mesh.faces.size(), part_index);
  for (Eigen::Vector3d& v : mesh.vertices) v = pose * v;
  return mesh;
}

void LabelFacesByCentroid(const std::vector<std::string>& part_names,
                          const std::function<int(const Eigen::Vector3d&)>& part_of,
                          TriangleMesh* mesh) {
  mesh->part_names = part_names;
  mesh->face_parts.resize(mesh->faces.size());
  for (size_t i = 0; i < mesh->faces.size(); ++i) {
    const Eigen::Vector3i& f = mesh->faces[i];
    const Eigen::Vector3d centroid =
        (mesh->vertices[f[0]] + mesh->vertices[f[1]] + mesh->vertices[f[2]]) / 3.0;
    const int part = part_of(centroid);
    if (part < 0 || part >= static_cast<int>(part_names.size())) {
      throw std::out_of_range("LabelFacesByCentroid: part index out of range");
    }
    mesh->face_parts[i] = part;
  }
}

void RestOnGround(TriangleMesh* mesh) {
  if (mesh->vertices.empty()) return;
  Eigen::Vector3d lo = mesh->vertices.front();
  Eigen::Vector3d hi = lo;
  for (const Eigen::Vector3d& v : mesh->vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  // Subtracting lo.z() itself makes the lowest vertex land on exactly 0.
  const Eigen::Vector3d shift(0.5 * (lo.x() + hi.x()), 0.5 * (lo.y() + hi.y()), lo.z());
  for (Eigen::Vector3d& v : mesh->vertices) v -= shift;
}

}  // namespace gf
