#include "core/gripper.h"

#include "core/file_utils.h"
#include "core/json_utils.h"
#include "core/transform.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

#ifndef GF_CONFIG_DIR
#define GF_CONFIG_DIR "configs"
#endif

namespace gf {
namespace {

OrientedBox ReadBox(const JsonObject& json) {
  json.RejectUnknownKeys({"name", "center", "size", "rpy"});
  OrientedBox box;
  box.name = json.Has("name") ? json.String("name") : "";
  box.center = json.Vector3("center");
  box.size = json.Vector3("size");
  if (!(box.size.minCoeff() > 0.0)) json.Fail("size", "expected three positive side lengths");
  if (json.Has("rpy")) box.rotation = RpyToRotation(json.Vector3("rpy"));
  return box;
}

OrientedBox MirrorX(OrientedBox box) {
  // Reflecting x, then flipping the box's own x axis, keeps a proper rotation and the same solid.
  const Eigen::Matrix3d flip = Eigen::Vector3d(-1, 1, 1).asDiagonal();
  box.center.x() = -box.center.x();
  box.rotation = flip * box.rotation * flip;
  return box;
}

void Require(bool ok, const std::string& gripper, const std::string& message) {
  if (!ok) throw std::invalid_argument("gripper '" + gripper + "': " + message);
}

}  // namespace

bool OrientedBox::Contains(const Eigen::Vector3d& point, double margin) const {
  const Eigen::Vector3d local = rotation.transpose() * (point - center);
  return (local.cwiseAbs().array() <= (0.5 * size.array() + margin)).all();
}

std::vector<Eigen::Vector3d> OrientedBox::Corners() const {
  std::vector<Eigen::Vector3d> corners;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d sign((i & 1) ? 1 : -1, (i & 2) ? 1 : -1, (i & 4) ? 1 : -1);
    corners.push_back(center + rotation * (0.5 * size.cwiseProduct(sign)));
  }
  return corners;
}

std::vector<OrientedBox> GripperModel::CollisionBoxes(double opening) const {
  const double shift = 0.5 * (std::clamp(opening, min_opening, max_opening) - max_opening);
  std::vector<OrientedBox> boxes = palm_boxes;
  for (OrientedBox box : finger_boxes) {
    box.center.x() += shift;
    box.name += "_pos_x";
    boxes.push_back(box);
    OrientedBox mirrored = MirrorX(box);
    mirrored.name.replace(mirrored.name.size() - 5, 5, "neg_x");
    boxes.push_back(mirrored);
  }
  return boxes;
}

std::vector<OrientedBox> GripperModel::Pads(double opening) const {
  const double shift = 0.5 * (std::clamp(opening, min_opening, max_opening) - max_opening);
  OrientedBox positive = pad;
  positive.center.x() += shift;
  return {positive, MirrorX(positive)};
}

void GripperModel::Check() const {
  Require(max_opening > 0.0 && max_opening < 0.5, name, "max_opening must be in (0, 0.5) m");
  Require(min_opening >= 0.0 && min_opening < max_opening,
          name,
          "min_opening must be in [0, max_opening)");
  Require(tcp_depth > 0.0 && fingertip_depth >= tcp_depth,
          name,
          "expected 0 < tcp_depth <= fingertip_depth");
  Require(
      finger_force > 0.0 && finger_speed > 0.0, name, "finger_force and finger_speed must be > 0");
  Require(hand_mass > 0.0 && finger_mass > 0.0, name, "hand_mass and finger_mass must be > 0");
  Require(!palm_boxes.empty() && !finger_boxes.empty(),
          name,
          "needs at least one palm box and one finger box");
  Require(control_points.size() == 6, name, "control_points must hold exactly 6 points");
  // The pad's inner face is what the opening measures.
  const double pad_inner_x = pad.center.x() - 0.5 * pad.size.x();
  Require(std::abs(2.0 * pad_inner_x - max_opening) < 1e-3,
          name,
          "pad inner face must sit at x = max_opening / 2 (got x = " + std::to_string(pad_inner_x) +
              ")");
  Require(closing_volume.center.x() == 0.0 && closing_volume.size.x() <= max_opening + 1e-9,
          name,
          "closing_volume must be centred on x = 0 and no wider than max_opening");
  for (const OrientedBox& finger : finger_boxes) {
    Require(
        finger.center.x() > 0.0, name, "finger box '" + finger.name + "' must be on the +x side");
  }
  Require(std::abs(pad.center.z() - tcp_depth) < 0.01,
          name,
          "tcp_depth should be near the pad centre (within 1 cm)");
  Require(IsRigidTransform(T_armhand_grasp), name, "T_armhand_grasp must be a rigid transform");
}

GripperModel LoadGripper(const std::string& path) {
  const nlohmann::json json = ReadJsonFile(path);
  const JsonObject root(json, path);
  root.RejectUnknownKeys({"name",
                          "description",
                          "frame",
                          "max_opening",
                          "min_opening",
                          "fingertip_depth",
                          "tcp_depth",
                          "finger_force",
                          "finger_speed",
                          "hand_mass",
                          "finger_mass",
                          "pad_friction",
                          "palm_boxes",
                          "finger_boxes",
                          "pad",
                          "closing_volume",
                          "control_points",
                          "armhand_from_grasp"});
  GripperModel g;
  g.source_file = path;
  g.name = root.String("name");
  g.max_opening = root.PositiveNumber("max_opening");
  g.min_opening = root.Number("min_opening");
  g.fingertip_depth = root.PositiveNumber("fingertip_depth");
  g.tcp_depth = root.PositiveNumber("tcp_depth");
  g.finger_force = root.PositiveNumber("finger_force");
  g.finger_speed = root.PositiveNumber("finger_speed");
  g.hand_mass = root.PositiveNumber("hand_mass");
  g.finger_mass = root.PositiveNumber("finger_mass");
  g.pad_friction = root.PositiveNumber("pad_friction");
  for (const JsonObject& box : root.Objects("palm_boxes")) g.palm_boxes.push_back(ReadBox(box));
  for (const JsonObject& box : root.Objects("finger_boxes")) g.finger_boxes.push_back(ReadBox(box));
  g.pad = ReadBox(root.Object("pad"));
  g.closing_volume = ReadBox(root.Object("closing_volume"));
  const nlohmann::json& points = json.at("control_points");
  if (!points.is_array()) root.Fail("control_points", "expected an array of [x, y, z] points");
  for (const nlohmann::json& p : points) {
    if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() ||
        !p[2].is_number()) {
      root.Fail("control_points", "expected [x, y, z] points, got " + p.dump());
    }
    g.control_points.emplace_back(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
  }
  const JsonObject armhand = root.Object("armhand_from_grasp");
  armhand.RejectUnknownKeys({"frame", "rpy", "translation"});
  g.T_armhand_grasp =
      MakeTransform(RpyToRotation(armhand.Vector3("rpy")), armhand.Vector3("translation"));
  try {
    g.Check();
  } catch (const std::invalid_argument& e) {
    throw InputError(path + ": " + e.what());
  }
  return g;
}

std::string ResolveGripperPath(const std::string& name_or_path) {
  return ResolveConfigFile("grippers", name_or_path, ".json");
}

Eigen::Matrix4d GraspFromClosingAxis(const Eigen::Vector3d& center,
                                     const Eigen::Vector3d& closing_axis,
                                     double roll,
                                     double depth) {
  const Eigen::Vector3d x = closing_axis.normalized();
  // Any unit vector perpendicular to x, chosen by a fixed rule so the roll alone sets the approach.
  const Eigen::Vector3d helper =
      std::abs(x.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d u = (helper - helper.dot(x) * x).normalized();
  const Eigen::Vector3d z = std::cos(roll) * u + std::sin(roll) * x.cross(u);
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return MakeTransform(R, center - depth * z);
}

}  // namespace gf
