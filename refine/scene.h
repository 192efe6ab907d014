// The robot's workspace for the execution classifier: where the Panda's base stands, the table
// plane, and where the object lies on the table. Loaded from configs/scenes/*.json
// (docs/refine.md lists the fields).
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

namespace gf {

struct Scene {
  std::string name;
  std::string source_file;
  Eigen::Matrix4d T_world_base = Eigen::Matrix4d::Identity();  // robot base (link0) in the world
  double table_height = 0.0;  // m: the table top is the plane z = table_height of the world frame
  Eigen::Matrix4d T_world_obj = Eigen::Matrix4d::Identity();  // the object on the table
  // When true, PlaceOnTable lowers or raises the object so its lowest point touches the table.
  bool place_on_table = true;
};

// Throws InputError naming the file and field.
Scene LoadScene(const std::string& path);
// "panda_table" → <config dir>/scenes/panda_table.json ($GRASPFLOW_CONFIG_DIR or the source
// tree's configs/); a path ending in .json is used as is.
std::string ResolveScenePath(const std::string& name_or_path);

// Sets T_world_obj's height so that the lowest of `points_obj` (object frame) lies on the table,
// when scene->place_on_table; otherwise leaves the scene unchanged.
void PlaceOnTable(const std::vector<Eigen::Vector3f>& points_obj, Scene* scene);

}  // namespace gf
