// Boxes and the categories that lie flat: hammer, scissors, spatula, fork. Build frame: length
// along +x from the butt (x = 0) to the working end, width along y, thickness along z.
#include "core/transform.h"
#include "datasets/procedural_internal.h"
#include "datasets/shape_builders.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace gf {
namespace procedural_internal {
namespace {

using Loop = std::vector<Eigen::Vector2d>;

// Extrudes the single polygon a boolean produced; the outlines below are connected by construction.
TriangleMesh ExtrudeOutline(const std::vector<Loop>& add,
                            const std::vector<Loop>& subtract,
                            double z_min,
                            double z_max) {
  const std::vector<Polygon2d> pieces = BooleanPolygons(add, subtract);
  if (pieces.size() != 1) throw std::logic_error("ExtrudeOutline: outline is not one piece");
  return BuildPrism(pieces.front(), z_min, z_max, "solid");
}

// Splits a flat object into a working part (x >= split_x) and a handle part, labelled in the order
// `names` = {working, handle}.
void LabelBySplit(const std::vector<std::string>& names, double split_x, TriangleMesh* mesh) {
  LabelFacesByCentroid(
      names, [split_x](const Eigen::Vector3d& c) { return c.x() >= split_x ? 0 : 1; }, mesh);
}

// A flat box handle lying along +x from x = 0 to x = length (hammer, spatula).
TriangleMesh FlatHandle(double length,
                        double width,
                        double thickness,
                        const ProceduralObjectOptions& options) {
  return BuildBox(Eigen::Vector3d(length, width, thickness),
                  Eigen::Affine3d(Eigen::Translation3d(0.5 * length, 0.0, 0.0)),
                  "handle",
                  options.box_max_edge);
}

}  // namespace

TriangleMesh BuildBoxObject(const ProceduralObjectOptions& options, ParameterSampler* draw) {
  // One statement per draw: the evaluation order of constructor arguments is unspecified (GCC and
  // Clang differ), and the draw order must be fixed.
  const double size_x = draw->Uniform("size_x", 0.04, 0.2);
  const double size_y = draw->Uniform("size_y", 0.04, 0.2);
  const double size_z = draw->Uniform("size_z", 0.04, 0.2);
  return BuildBox(Eigen::Vector3d(size_x, size_y, size_z),
                  Eigen::Affine3d::Identity(),
                  "body",
                  options.box_max_edge);
}

TriangleMesh BuildHammer(const ProceduralObjectOptions& options, ParameterSampler* draw) {
  const double handle_length = draw->Uniform("handle_length", 0.25, 0.33);  // butt to head face
  const double handle_width = draw->Uniform("handle_width", 0.022, 0.032);  // along y
  const double head_length = draw->Uniform("head_length", 0.09, 0.13);      // along y
  const double head_width = draw->Uniform("head_width", 0.022, 0.03);       // along x
  const double head_height = draw->Uniform("head_height", 0.022, 0.03);     // along z
  // Thinner than the head, so the handle never sticks out above or below it.
  const double handle_thickness = draw->Uniform("handle_thickness",
                                                0.6 * std::min(handle_width, head_height),
                                                0.85 * std::min(handle_width, head_height));
  // Off-centre mounting (the claw side is longer); the handle stays inside the head's y extent.
  const double head_offset = draw->Uniform("head_offset", -0.15 * head_length, 0.15 * head_length);
  const bool round_handle = draw->Bernoulli("handle_round", 0.5);

  // The handle reaches the middle of the head, so the two overlap over head_width / 2.
  const double handle_end = handle_length + 0.5 * head_width;
  const TriangleMesh head =
      BuildBox(Eigen::Vector3d(head_width, head_length, head_height),
               Eigen::Affine3d(Eigen::Translation3d(handle_end, head_offset, 0.0)),
               "head",
               options.box_max_edge);
  TriangleMesh handle;
  if (round_handle) {
    // An elliptic cylinder: a round tube squashed along z.
    handle = BuildTube({Eigen::Vector3d::Zero(), Eigen::Vector3d(handle_end, 0.0, 0.0)},
                       0.5 * handle_width,
                       options.angular_segments,
                       "handle");
    Eigen::Affine3d squash = Eigen::Affine3d::Identity();
    squash.scale(Eigen::Vector3d(1.0, 1.0, handle_thickness / handle_width));
    TransformMesh(squash, &handle);
  } else {
    handle = FlatHandle(handle_end, handle_width, handle_thickness, options);
  }
  return UnionMeshes(head, handle);
}

TriangleMesh BuildScissors(const ProceduralObjectOptions& options, ParameterSampler* draw) {
  const double length = draw->Uniform("length", 0.15, 0.22);
  const double thickness = draw->Uniform("thickness", 0.004, 0.007);
  const double pivot_x = draw->Uniform("pivot_x", 0.38 * length, 0.45 * length);
  const double blade_width = draw->Uniform("blade_width", 0.012, 0.018);  // at the pivot
  const double opening = draw->Uniform("opening_angle", 0.02, 0.06);      // rad, per blade
  const double ring_a = draw->Uniform("ring_semi_x", 0.012, 0.017);       // outer semi-axes
  const double ring_b = draw->Uniform("ring_semi_y", 0.009, 0.013);
  const double ring_wall = draw->Uniform("ring_wall", 0.003, 0.0045);
  const double ring_gap = draw->Uniform("ring_gap", 0.001, 0.004);  // between the two rings
  const double shank_width = draw->Uniform("shank_width", 0.005, 0.008);

  const int n = options.angular_segments;
  std::vector<Loop> solid;
  std::vector<Loop> holes;
  const Eigen::Vector2d pivot(pivot_x, 0.0);
  for (const double side : {1.0, -1.0}) {
    // Finger ring: outer ellipse with the hole cut out afterwards; rings sit behind the pivot,
    // their rear edges at x = 0.
    const Eigen::Vector2d centre(ring_a, side * (ring_b + 0.5 * ring_gap));
    solid.push_back(EllipsePolygon(centre, Eigen::Vector2d(ring_a, ring_b), n));
    holes.push_back(
        EllipsePolygon(centre, Eigen::Vector2d(ring_a - ring_wall, ring_b - ring_wall), n));
    // Shank from the ring's front (mid-wall, in front of the hole) to the pivot.
    const double x0 = centre.x() + ring_a - 0.5 * ring_wall;
    const double y0 = centre.y();
    const double s = 0.5 * shank_width;
    solid.push_back(
        {{x0, y0 - s}, {pivot_x, side * 0.4 * s - s}, {pivot_x, side * 0.4 * s + s}, {x0, y0 + s}});
    // Blade: a convex pentagon from the pivot to its tip at x = length, bulging slightly so the
    // cutting edge curves like a real blade.
    const Eigen::Vector2d cs = CosSin(side * opening);
    const Eigen::Vector2d along = cs;
    const Eigen::Vector2d across(-cs.y(), cs.x());
    const double blade_length = (length - pivot_x) / cs.x();
    const double w = 0.5 * blade_width;
    solid.push_back({pivot - 0.004 * along - w * across,
                     pivot + 0.65 * blade_length * along - 0.6 * w * across,
                     Eigen::Vector2d(length, pivot.y() + blade_length * cs.y()),
                     pivot + 0.65 * blade_length * along + 0.6 * w * across,
                     pivot - 0.004 * along + w * across});
  }
  solid.push_back(EllipsePolygon(pivot, Eigen::Vector2d::Constant(0.6 * blade_width), n / 2));
  TriangleMesh mesh = ExtrudeOutline(solid, holes, 0.0, thickness);
  LabelBySplit({"blades", "handles"}, pivot_x, &mesh);
  return mesh;
}

TriangleMesh BuildSpatula(const ProceduralObjectOptions& options, ParameterSampler* draw) {
  const double length = draw->Uniform("length", 0.25, 0.33);
  const double blade_width = draw->Uniform("blade_width", 0.06, 0.09);
  const double blade_length = draw->Uniform("blade_length", 0.08, 0.12);
  const double blade_thickness = draw->Uniform("blade_thickness", 0.003, 0.005);
  // The blade narrows towards the handle over `taper_length`; its rear edge stays wider than the
  // handle (>= 30 mm vs <= 25 mm) so the handle enters through the rear face only.
  const double rear_width =
      draw->Uniform("blade_rear_width", 0.5 * blade_width, 0.65 * blade_width);
  const double taper_length = draw->Uniform("blade_taper_length", 0.015, 0.03);
  const double corner_radius = draw->Uniform("blade_corner_radius", 0.008, 0.015);
  const double handle_width = draw->Uniform("handle_width", 0.015, 0.025);
  const double handle_overlap = draw->Uniform("handle_overlap", 0.015, 0.03);  // into the blade
  const bool round_handle = draw->Bernoulli("handle_round", 0.5);

  const double x0 = length - blade_length;
  const double wb = 0.5 * blade_width;
  const double wr = 0.5 * rear_width;
  const int arc_steps = options.curve_segments / 2 + 1;
  Loop outline = {{x0, -wr}, {x0 + taper_length, -wb}};
  for (const Eigen::Vector2d& p :
       EllipseArc(Eigen::Vector2d(length - corner_radius, -wb + corner_radius),
                  Eigen::Vector2d::Constant(corner_radius),
                  -0.5 * kPi,
                  0.0,
                  arc_steps)) {
    outline.push_back(p);
  }
  for (const Eigen::Vector2d& p :
       EllipseArc(Eigen::Vector2d(length - corner_radius, wb - corner_radius),
                  Eigen::Vector2d::Constant(corner_radius),
                  0.0,
                  0.5 * kPi,
                  arc_steps)) {
    outline.push_back(p);
  }
  outline.emplace_back(x0 + taper_length, wb);
  outline.emplace_back(x0, wr);
  const double half_t = 0.5 * blade_thickness;
  const TriangleMesh blade = BuildPrism(Polygon2d{outline, {}}, -half_t, half_t, "blade");

  const double handle_end = x0 + handle_overlap;
  TriangleMesh handle;
  if (round_handle) {
    handle = BuildTube({Eigen::Vector3d::Zero(), Eigen::Vector3d(handle_end, 0.0, 0.0)},
                       0.5 * handle_width,
                       options.angular_segments,
                       "handle");
  } else {
    // Flat handles are at least 1 mm thicker than the blade, so no faces are coplanar.
    const double handle_thickness = draw->Uniform("handle_thickness", 0.006, 0.01);
    handle = FlatHandle(handle_end, handle_width, handle_thickness, options);
  }
  return UnionMeshes(blade, handle);
}

TriangleMesh BuildFork(const ProceduralObjectOptions& options, ParameterSampler* draw) {
  const double length = draw->Uniform("length", 0.17, 0.21);
  const double thickness = draw->Uniform("thickness", 0.003, 0.005);
  const int tine_count = draw->UniformInt("tine_count", 3, 4);
  const double head_length = draw->Uniform("head_length", 0.045, 0.06);  // base + tines
  const double head_width = draw->Uniform("head_width", 0.022, 0.03);
  const double tine_length = draw->Uniform("tine_length", 0.55 * head_length, 0.7 * head_length);
  const double slot_width = draw->Uniform("slot_width", 0.0025, 0.004);
  const double handle_width = draw->Uniform("handle_width", 0.014, 0.022);  // near the butt
  const double neck_width = draw->Uniform("neck_width", 0.006, 0.009);
  const double neck_length = draw->Uniform("neck_length", 0.02, 0.035);

  const double head_x = length - head_length;  // where the head (and the "tines" part) begins
  const double neck_x = head_x - neck_length;
  const double base_end = length - tine_length;
  const double rb = 0.5 * handle_width;
  const double hw = 0.5 * head_width;
  const double nw = 0.5 * neck_width;
  std::vector<Loop> solid;
  // Handle: round butt tapering to the neck.
  Loop handle = EllipseArc(Eigen::Vector2d(rb, 0.0),
                           Eigen::Vector2d::Constant(rb),
                           0.5 * kPi,
                           1.5 * kPi,
                           options.curve_segments);
  handle.emplace_back(neck_x, -nw);
  handle.emplace_back(neck_x, nw);
  solid.push_back(handle);
  // Neck flaring into the head's base; it starts 3 mm inside the handle so the pieces overlap.
  solid.push_back({{neck_x - 0.003, -nw},
                   {head_x, -hw},
                   {base_end, -hw},
                   {base_end, hw},
                   {head_x, hw},
                   {neck_x - 0.003, nw}});
  // Tines with pointed tips; the outermost ones share the base's side lines exactly (same doubles),
  // which the exact boolean merges cleanly.
  const double tine_width = (head_width - (tine_count - 1) * slot_width) / tine_count;
  for (int i = 0; i < tine_count; ++i) {
    const double y_lo = i == 0 ? -hw : -hw + i * (tine_width + slot_width);
    const double y_hi = i == tine_count - 1 ? hw : y_lo + tine_width;
    const double tip = length - 0.8 * tine_width;
    solid.push_back({{base_end - 0.001, y_lo},
                     {tip, y_lo},
                     {length, 0.5 * (y_lo + y_hi)},
                     {tip, y_hi},
                     {base_end - 0.001, y_hi}});
  }
  TriangleMesh mesh = ExtrudeOutline(solid, {}, 0.0, thickness);
  LabelBySplit({"tines", "handle"}, head_x, &mesh);
  return mesh;
}

}  // namespace procedural_internal
}  // namespace gf
