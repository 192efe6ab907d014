// Random composite objects: unions of two to four primitives (boxes, cylinders, superquadrics and
// tubes swept along an arc), each turned at random and centred inside a primitive placed before it,
// sometimes minus one carved box or cylinder, scaled to a drawn size. In the spirit of EGAD's
// evolved object sets: shapes no household category has, so that a classifier trained on them
// learns what makes a grasp hold rather than what a mug looks like (issue 16).
#include "datasets/procedural_internal.h"
#include "datasets/shape_builders.h"

#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

namespace gf {
namespace procedural_internal {
namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;
constexpr int kMaxAttempts = 8;

// A placed primitive: its mesh, and a box around its centre that lies strictly inside it, which is
// where the next primitive's centre may go (so every union overlaps in volume and stays one piece).
struct Primitive {
  TriangleMesh mesh;
  Eigen::Affine3d T_object_primitive = Eigen::Affine3d::Identity();
  Eigen::Vector3d inner_half = Eigen::Vector3d::Zero();  // half-sizes, primitive frame
};

// Rz(a) Ry(b) Rx(c) from CosSin, so the rotation's bits do not depend on libm.
Eigen::Matrix3d RotationFromAngles(double a, double b, double c) {
  const Eigen::Vector2d za = CosSin(a);
  const Eigen::Vector2d yb = CosSin(b);
  const Eigen::Vector2d xc = CosSin(c);
  Eigen::Matrix3d rz, ry, rx;
  rz << za.x(), -za.y(), 0.0, za.y(), za.x(), 0.0, 0.0, 0.0, 1.0;
  ry << yb.x(), 0.0, yb.y(), 0.0, 1.0, 0.0, -yb.y(), 0.0, yb.x();
  rx << 1.0, 0.0, 0.0, 0.0, xc.x(), -xc.y(), 0.0, xc.y(), xc.x();
  return rz * ry * rx;
}

// Draws a pose: a random rotation, centred at a random point of the inner box of a random earlier
// primitive (the first one sits at the origin).
Eigen::Affine3d DrawPose(const std::string& prefix,
                         const std::vector<Primitive>& placed,
                         ParameterSampler* draw) {
  const double yaw = draw->Uniform(prefix + "yaw", 0.0, kTwoPi);
  const double pitch = draw->Uniform(prefix + "pitch", 0.0, kTwoPi);
  const double roll = draw->Uniform(prefix + "roll", 0.0, kTwoPi);
  Eigen::Affine3d T_object_primitive = Eigen::Affine3d::Identity();
  T_object_primitive.linear() = RotationFromAngles(yaw, pitch, roll);
  if (placed.empty()) return T_object_primitive;
  const int parent = draw->UniformInt(prefix + "parent", 0, static_cast<int>(placed.size()) - 1);
  Eigen::Vector3d u;
  u.x() = draw->Uniform(prefix + "u", -0.9, 0.9);
  u.y() = draw->Uniform(prefix + "v", -0.9, 0.9);
  u.z() = draw->Uniform(prefix + "w", -0.9, 0.9);
  const Primitive& base = placed[parent];
  T_object_primitive.translation() = base.T_object_primitive * u.cwiseProduct(base.inner_half);
  return T_object_primitive;
}

// One primitive of kind 0 box, 1 cylinder, 2 superquadric, 3 tube; sizes in units of `unit` metres.
Primitive DrawPrimitive(const std::string& prefix,
                        int kind,
                        double unit,
                        const std::vector<Primitive>& placed,
                        const ProceduralObjectOptions& options,
                        ParameterSampler* draw) {
  Primitive primitive;
  // Superquadrics and revolved rings need an even count; tubes look round from 16 on.
  const int segments = options.angular_segments + options.angular_segments % 2;
  switch (kind) {
    case 0: {
      Eigen::Vector3d size;
      size.x() = draw->Uniform(prefix + "size_x", 0.15, 1.0);
      size.y() = draw->Uniform(prefix + "size_y", 0.15, 1.0);
      size.z() = draw->Uniform(prefix + "size_z", 0.15, 1.0);
      primitive.mesh =
          BuildBox(unit * size, Eigen::Affine3d::Identity(), "body", options.box_max_edge);
      primitive.inner_half = 0.5 * unit * size;
      break;
    }
    case 1: {
      const double radius = unit * draw->Uniform(prefix + "radius", 0.08, 0.4);
      const double height = unit * draw->Uniform(prefix + "height", 0.2, 1.0);
      const std::vector<Eigen::Vector2d> profile = {{0.0, -0.5 * height},
                                                    {radius, -0.5 * height},
                                                    {radius, 0.5 * height},
                                                    {0.0, 0.5 * height}};
      primitive.mesh = BuildRevolution(profile, "body", segments);
      // The largest box in the polygonal disc is a little smaller than the round one's.
      primitive.inner_half = Eigen::Vector3d(0.7 * radius, 0.7 * radius, 0.5 * height);
      break;
    }
    case 2: {
      Eigen::Vector3d semi_axes;
      semi_axes.x() = unit * draw->Uniform(prefix + "semi_x", 0.1, 0.5);
      semi_axes.y() = unit * draw->Uniform(prefix + "semi_y", 0.1, 0.5);
      semi_axes.z() = unit * draw->Uniform(prefix + "semi_z", 0.1, 0.5);
      const double vertical = 0.25 * draw->UniformInt(prefix + "exponent_vertical_quarters", 2, 8);
      const double around = 0.25 * draw->UniformInt(prefix + "exponent_around_quarters", 2, 8);
      primitive.mesh = BuildSuperquadric(
          semi_axes, vertical, around, segments, Eigen::Affine3d::Identity(), "body");
      // Exponents <= 2 keep it convex around the octahedron of its axis tips, which holds the box
      // of a third of each semi-axis.
      primitive.inner_half = semi_axes / 3.0;
      break;
    }
    default: {
      const double radius = unit * draw->Uniform(prefix + "radius", 0.04, 0.15);
      const double length = unit * draw->Uniform(prefix + "length", 0.4, 1.2);
      const double bend = draw->Uniform(prefix + "bend", 0.0, 0.25 * kTwoPi);
      // An arc with its midpoint at the origin, tangent +x there; bend <= 90 degrees keeps its
      // radius of curvature (>= length / bend >= 0.25) above the tube radius (<= 0.15).
      std::vector<Eigen::Vector3d> path;
      if (bend < 0.05) {
        path = {{-0.5 * length, 0.0, 0.0}, {0.5 * length, 0.0, 0.0}};
      } else {
        const double arc_radius = length / bend;
        for (int i = 0; i <= options.curve_segments; ++i) {
          const Eigen::Vector2d cs =
              CosSin(bend * (static_cast<double>(i) / options.curve_segments - 0.5));
          path.emplace_back(arc_radius * cs.y(), arc_radius * (1.0 - cs.x()), 0.0);
        }
      }
      primitive.mesh = BuildTube(path, radius, segments, "body");
      primitive.inner_half = Eigen::Vector3d::Constant(0.5 * radius);
      break;
    }
  }
  primitive.T_object_primitive = DrawPose(prefix, placed, draw);
  TransformMesh(primitive.T_object_primitive, &primitive.mesh);
  return primitive;
}

// Connected pieces of the surface (faces sharing a vertex are connected).
int CountComponents(const TriangleMesh& mesh) {
  std::vector<int> root(mesh.vertices.size());
  std::iota(root.begin(), root.end(), 0);
  const auto find = [&root](int v) {
    while (root[v] != v) v = root[v] = root[root[v]];
    return v;
  };
  for (const Eigen::Vector3i& f : mesh.faces) {
    root[find(f[1])] = find(f[0]);
    root[find(f[2])] = find(f[0]);
  }
  std::vector<char> seen(mesh.vertices.size(), 0);
  int components = 0;
  for (const Eigen::Vector3i& f : mesh.faces) {
    const int r = find(f[0]);
    if (!seen[r]) {
      seen[r] = 1;
      ++components;
    }
  }
  return components;
}

}  // namespace

TriangleMesh BuildComposite(const ProceduralObjectOptions& options, ParameterSampler* draw) {
  const double size = draw->Uniform("size", 0.06, 0.2);  // the largest side, m
  // A carve may cut the object in two, or rounding the exact result may break it: then the whole
  // object is drawn again from the same stream, so the result is still a function of the seed.
  for (int attempt = 0; attempt < kMaxAttempts; ++attempt) {
    const std::string a = "a" + std::to_string(attempt) + "_";
    const int parts = draw->UniformInt(a + "parts", 2, 4);
    std::vector<Primitive> placed;
    for (int p = 0; p < parts; ++p) {
      const std::string prefix = a + "p" + std::to_string(p) + "_";
      const int kind = draw->UniformInt(prefix + "kind", 0, 3);
      placed.push_back(DrawPrimitive(prefix, kind, size, placed, options, draw));
    }
    std::vector<TriangleMesh> subtract;
    if (draw->Bernoulli(a + "carve", 0.35)) {
      const std::string prefix = a + "carve_";
      const int kind = draw->UniformInt(prefix + "kind", 0, 1);
      // Half the unit: carves notches and holes rather than halves.
      subtract.push_back(DrawPrimitive(prefix, kind, 0.5 * size, placed, options, draw).mesh);
    }
    std::vector<TriangleMesh> add;
    for (Primitive& primitive : placed) add.push_back(std::move(primitive.mesh));
    TriangleMesh mesh;
    try {
      mesh = BooleanMeshes(add, subtract);
    } catch (const std::runtime_error&) {
      continue;
    }
    if (CountComponents(mesh) != 1 || !ComputeTopology(mesh).IsWatertight()) continue;
    const MassProperties mass = ComputeMassProperties(mesh);
    const double largest = (mass.bbox_max - mass.bbox_min).maxCoeff();
    TransformMesh(Eigen::Affine3d(Eigen::Scaling(size / largest)), &mesh);
    return mesh;
  }
  throw std::logic_error("BuildComposite: no valid shape in " + std::to_string(kMaxAttempts) +
                         " attempts");
}

}  // namespace procedural_internal
}  // namespace gf
