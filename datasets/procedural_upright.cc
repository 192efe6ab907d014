// Upright categories built around a surface of revolution: mug, bottle, cylinder, pan, bowl.
// Build frame: the body's axis is the z axis and its base is at z = 0; handles point along +x.
#include "core/transform.h"
#include "datasets/procedural_internal.h"
#include "datasets/shape_builders.h"

#include <cmath>
#include <string>
#include <vector>

namespace gf {
namespace procedural_internal {
namespace {

// Profile of an open container with vertical walls and a flat base: outside up, over the rim,
// inside down. `bottom` is the base thickness.
std::vector<Eigen::Vector2d> CupProfile(double radius, double height, double wall, double bottom) {
  return {{0.0, 0.0},
          {radius, 0.0},
          {radius, height},
          {radius - wall, height},
          {radius - wall, bottom},
          {0.0, bottom}};
}

}  // namespace

TriangleMesh BuildMug(const ProceduralObjectOptions& options, ParameterSampler* draw) {
  const double radius = draw->Uniform("radius", 0.035, 0.045);
  const double height = draw->Uniform("height", 0.08, 0.11);
  const double wall = draw->Uniform("wall", 0.004, 0.006);
  const double bottom = draw->Uniform("bottom", 0.005, 0.01);
  const double tube_radius = draw->Uniform("handle_tube_radius", 0.005, 0.007);
  // The handle is a C: two straight stems out of the wall joined by half an ellipse. The ranges
  // keep the tube below the rim (top <= 0.87 H + 7 mm < H - 3 mm for H >= 0.08) and the ellipse's
  // tightest radius of curvature, reach^2 / half_height >= 10.7 mm, above the tube radius.
  const double half_height = draw->Uniform("handle_half_height", 0.28 * height, 0.34 * height);
  const double centre_z = draw->Uniform("handle_centre_z", 0.47 * height, 0.53 * height);
  const double reach = draw->Uniform("handle_reach", 0.02, 0.03);
  const double stem = draw->Uniform("handle_stem", 0.003, 0.008);

  TriangleMesh body =
      BuildRevolution(CupProfile(radius, height, wall, bottom), "body", options.angular_segments);
  // The stems start in the middle of the wall: the end discs (radius <= 7 mm) then stay inside the
  // wall, whose curvature moves their rim by at most r^2 / 2R = 0.7 mm towards the outside.
  const double x_in = radius - 0.5 * wall;
  const double x_arc = radius + stem;
  std::vector<Eigen::Vector3d> path = {{x_in, 0.0, centre_z + half_height}};
  const std::vector<Eigen::Vector2d> arc = EllipseArc(Eigen::Vector2d(x_arc, centre_z),
                                                      Eigen::Vector2d(reach, half_height),
                                                      0.5 * kPi,
                                                      -0.5 * kPi,
                                                      2 * options.curve_segments);
  for (const Eigen::Vector2d& p : arc) path.emplace_back(p.x(), 0.0, p.y());
  path.emplace_back(x_in, 0.0, centre_z - half_height);
  const TriangleMesh handle = BuildTube(path, tube_radius, options.angular_segments, "handle");
  return UnionMeshes(body, handle);
}

TriangleMesh BuildBottle(const ProceduralObjectOptions& options, ParameterSampler* draw) {
  const double radius = draw->Uniform("radius", 0.03, 0.045);
  const double height = draw->Uniform("height", 0.18, 0.28);
  const double neck_radius = draw->Uniform("neck_radius", 0.012, 0.018);
  const double neck_length = draw->Uniform("neck_length", 0.03, 0.06);
  const double shoulder_length = draw->Uniform("shoulder_length", 0.03, 0.07);
  // The cap is part of the neck: its top `cap_height` is slightly wider, like a screw cap.
  const double cap_height = draw->Uniform("cap_height", 0.012, 0.018);
  const double cap_radius = draw->Uniform("cap_radius", neck_radius + 0.001, neck_radius + 0.003);
  const double body_height = height - neck_length - shoulder_length;  // >= 0.05 m

  // Solid (closed) profile: base, body wall, a cosine shoulder (horizontal tangents at both ends),
  // neck, cap, top.
  std::vector<Eigen::Vector2d> profile = {{0.0, 0.0}, {radius, 0.0}, {radius, body_height}};
  std::vector<std::string> parts = {"body", "body"};
  const int steps = options.curve_segments;
  for (int k = 1; k < steps; ++k) {
    const double u = static_cast<double>(k) / steps;
    const double blend = 0.5 * (1.0 + CosSin(kPi * u).x());
    profile.emplace_back(neck_radius + (radius - neck_radius) * blend,
                         body_height + shoulder_length * u);
    parts.push_back("body");
  }
  const double neck_base = body_height + shoulder_length;
  profile.emplace_back(neck_radius, neck_base);
  parts.push_back("body");
  const std::vector<Eigen::Vector2d> top = {{neck_radius, height - cap_height},
                                            {cap_radius, height - cap_height},
                                            {cap_radius, height},
                                            {0.0, height}};
  for (const Eigen::Vector2d& p : top) {
    profile.push_back(p);
    parts.push_back("neck");
  }
  return BuildRevolution(profile, parts, options.angular_segments);
}

TriangleMesh BuildCylinder(const ProceduralObjectOptions& options, ParameterSampler* draw) {
  const double radius = draw->Uniform("radius", 0.02, 0.05);
  const double height = draw->Uniform("height", 0.06, 0.25);
  return BuildRevolution({{0.0, 0.0}, {radius, 0.0}, {radius, height}, {0.0, height}},
                         "body",
                         options.angular_segments);
}

TriangleMesh BuildPan(const ProceduralObjectOptions& options, ParameterSampler* draw) {
  const double radius = draw->Uniform("radius", 0.09, 0.14);
  const double height = draw->Uniform("height", 0.04, 0.06);
  const double wall = draw->Uniform("wall", 0.004, 0.006);
  const double bottom = draw->Uniform("bottom", 0.004, 0.007);
  const double handle_length = draw->Uniform("handle_length", 0.15, 0.22);  // beyond the rim
  const double handle_width = draw->Uniform("handle_width", 0.02, 0.03);
  const double handle_thickness = draw->Uniform("handle_thickness", 0.008, 0.014);
  const double handle_drop = draw->Uniform("handle_drop", 0.002, 0.006);  // rim to handle top

  TriangleMesh body =
      BuildRevolution(CupProfile(radius, height, wall, bottom), "body", options.angular_segments);
  // The handle's inner end sits in the middle of the wall; its corners (y = +-w/2) move outward by
  // w^2 / 8R <= 1.3 mm, less than half the wall, so the handle never shows inside the pan.
  const double x_in = radius - 0.5 * wall;
  const double x_out = radius + handle_length;
  const Eigen::Vector3d size(x_out - x_in, handle_width, handle_thickness);
  const Eigen::Affine3d pose(Eigen::Translation3d(
      0.5 * (x_in + x_out), 0.0, height - handle_drop - 0.5 * handle_thickness));
  const TriangleMesh handle = BuildBox(size, pose, "handle", options.box_max_edge);
  return UnionMeshes(body, handle);
}

TriangleMesh BuildBowl(const ProceduralObjectOptions& options, ParameterSampler* draw) {
  const double radius = draw->Uniform("radius", 0.06, 0.10);
  const double height = draw->Uniform("height", 0.05, 0.08);
  const double wall = draw->Uniform("wall", 0.004, 0.006);
  const double bottom = draw->Uniform("bottom", 0.004, 0.008);
  const double foot_radius = draw->Uniform("foot_radius", 0.35 * radius, 0.55 * radius);

  // Outer wall: quarter ellipse from the flat foot (horizontal tangent) up to the rim (vertical
  // tangent). The inner wall is the same curve with both semi-axes shortened (by the wall and the
  // base thickness); at equal r it is always strictly above the outer one, so the shell never
  // folds.
  const double outer_reach = radius - foot_radius;
  const double inner_reach = outer_reach - wall;
  const int steps = options.curve_segments;
  std::vector<Eigen::Vector2d> profile = {{0.0, 0.0}, {foot_radius, 0.0}};
  for (int k = 1; k < steps; ++k) {
    const Eigen::Vector2d cs = CosSin(0.5 * kPi * k / steps);
    profile.emplace_back(foot_radius + outer_reach * cs.y(), height * (1.0 - cs.x()));
  }
  profile.emplace_back(radius, height);
  profile.emplace_back(radius - wall, height);
  for (int k = steps - 1; k >= 1; --k) {
    const Eigen::Vector2d cs = CosSin(0.5 * kPi * k / steps);
    profile.emplace_back(foot_radius + inner_reach * cs.y(),
                         bottom + (height - bottom) * (1.0 - cs.x()));
  }
  profile.emplace_back(foot_radius, bottom);
  profile.emplace_back(0.0, bottom);
  return BuildRevolution(profile, "body", options.angular_segments);
}

}  // namespace procedural_internal
}  // namespace gf
