#include "refine/scene.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/json_utils.h"
#include "core/transform.h"

#include <cmath>
#include <cstdlib>
#include <limits>

namespace gf {
namespace {

Eigen::Matrix4d ReadPose(const JsonObject& json) {
  json.RejectUnknownKeys({"translation", "rpy", "frame"});
  const Eigen::Vector3d t = json.Vector3("translation");
  const Eigen::Vector3d rpy = json.Has("rpy") ? json.Vector3("rpy") : Eigen::Vector3d::Zero();
  return MakeTransform(RpyToRotation(rpy), t);
}

}  // namespace

Scene LoadScene(const std::string& path) {
  const nlohmann::json json = ReadJsonFile(path);
  const JsonObject root(json, path);
  root.RejectUnknownKeys(
      {"name", "description", "robot", "robot_base", "table", "object", "place_on_table"});
  Scene scene;
  scene.source_file = path;
  scene.name = root.String("name");
  if (root.Has("robot") && root.String("robot") != "franka_panda") {
    root.Fail("robot", "expected \"franka_panda\" (the only arm model implemented)");
  }
  scene.T_world_base = ReadPose(root.Object("robot_base"));
  const JsonObject table = root.Object("table");
  table.RejectUnknownKeys({"height"});
  scene.table_height = table.Number("height");
  scene.T_world_obj = ReadPose(root.Object("object"));
  if (root.Has("place_on_table")) scene.place_on_table = root.Boolean("place_on_table");
  return scene;
}

std::string ResolveScenePath(const std::string& name_or_path) {
  return ResolveConfigFile("scenes", name_or_path, ".json");
}

void PlaceOnTable(const std::vector<Eigen::Vector3f>& points_obj, Scene* scene) {
  if (!scene->place_on_table || points_obj.empty()) return;
  const Eigen::Matrix3d R = scene->T_world_obj.topLeftCorner<3, 3>();
  double lowest = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3f& p : points_obj) {
    lowest = std::min(lowest, (R * p.cast<double>()).z());
  }
  scene->T_world_obj(2, 3) = scene->table_height - lowest;
}

}  // namespace gf
