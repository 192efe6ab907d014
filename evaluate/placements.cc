#include "evaluate/placements.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/json_utils.h"
#include "core/mesh_query.h"
#include "core/options.h"
#include "core/rng.h"
#include "core/transform.h"
#include "datasets/observation_renderer.h"
#include "evaluate/resting_poses.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace gf {

void PlacementOptions::Check() const {
  CheckOption(x_min <= x_max && y_min <= y_max,
              "table_x_min",
              "min <= max for the object's table position");
}

void PlacementOptions::Register(OptionRegistry* r) {
  r->Add("table_x_min", &x_min, "object position on the table, world x range, m");
  r->Add("table_x_max", &x_max, "object position on the table, world x range, m");
  r->Add("table_y_min", &y_min, "object position on the table, world y range, m");
  r->Add("table_y_max", &y_max, "object position on the table, world y range, m");
  r->Add("resting_poses", &resting_poses, "robot protocol: objects in their stable resting poses");
}

namespace {

// The cloud the cameras see of the object turned by R_rest_obj, in the object frame.
ObservationSet RenderTurned(const ObservationSet& observed,
                            const TriangleMesh& mesh,
                            const Eigen::Matrix3d& R_rest_obj,
                            uint64_t seed,
                            const std::string& key,
                            int index) {
  TriangleMesh turned = mesh;
  Eigen::Affine3d T_rest_obj = Eigen::Affine3d::Identity();
  T_rest_obj.linear() = R_rest_obj;
  TransformMesh(T_rest_obj, &turned);
  const MeshQuery query(turned);
  RenderOptions render;
  render.camera = observed.camera;
  if (!observed.clouds.empty()) {
    render.points_per_cloud = static_cast<int>(observed.clouds[0].points_obj.size());
    render.views_per_cloud = static_cast<int>(observed.clouds[0].T_obj_camera.size());
  }
  ObservedCloud cloud = RenderFusedCloud(query, render, seed, key, index);
  const Eigen::Matrix3f R_obj_rest = R_rest_obj.transpose().cast<float>();
  for (Eigen::Vector3f& p : cloud.points_obj) p = R_obj_rest * p;
  Eigen::Matrix4d T_obj_rest = Eigen::Matrix4d::Identity();
  T_obj_rest.topLeftCorner<3, 3>() = R_rest_obj.transpose();
  for (Eigen::Matrix4d& T : cloud.T_obj_camera) T = T_obj_rest * T;
  ObservationSet set;
  set.object_id = observed.object_id;
  set.part_names = observed.part_names;
  set.camera = observed.camera;
  set.seed = seed;
  set.producer = "gf-evaluate placement";
  set.clouds.push_back(std::move(cloud));
  return set;
}

}  // namespace

Placement MakePlacement(const PlacementOptions& options,
                        const std::string& base_scene,
                        const ObjectRecord& record,
                        const TriangleMesh& mesh,
                        const std::string& observed,
                        const std::string& protocol,
                        int index,
                        uint64_t seed,
                        const std::string& output_dir) {
  Placement placement;
  placement.index = index;
  placement.cloud_path = observed;
  Rng rng(seed, HashString(record.id + "/table_pose/" + protocol), static_cast<uint64_t>(index));
  const double x = rng.Uniform(options.x_min, options.x_max);
  const double y = rng.Uniform(options.y_min, options.y_max);
  const double yaw = rng.Uniform(-kPi, kPi);
  Eigen::Matrix3d R_world_obj = RpyToRotation(Eigen::Vector3d(0.0, 0.0, yaw));
  if (options.resting_poses) {
    std::vector<RestingPose> poses;
    try {
      poses = StableRestingPoses(mesh);
    } catch (const std::invalid_argument& e) {
      throw InputError(record.id + ": resting poses: " + e.what());
    }
    if (poses.empty()) throw InputError(record.id + ": resting poses: the mesh has no stable face");
    const double u = rng.Uniform();
    double cumulative = 0.0;
    placement.resting_pose = static_cast<int>(poses.size()) - 1;
    for (size_t k = 0; k < poses.size(); ++k) {
      cumulative += poses[k].probability;
      if (u < cumulative) {
        placement.resting_pose = static_cast<int>(k);
        break;
      }
    }
    const RestingPose& rest = poses[placement.resting_pose];
    placement.resting_probability = rest.probability;
    R_world_obj = R_world_obj * rest.R_rest_obj;
    const std::string cloud = output_dir + "/observations/" + record.id + "_" + protocol + "_p" +
                              std::to_string(index) + ".h5";
    CreateDirectories(output_dir + "/observations");
    WriteObservationFile(cloud,
                         RenderTurned(ReadObservationFile(observed),
                                      mesh,
                                      rest.R_rest_obj,
                                      seed,
                                      record.id + "/placement/" + protocol,
                                      index));
    placement.cloud_path = cloud;
  }
  // The object rests on its lowest mesh vertex, and the scene file says so with place_on_table
  // false: the judge and E (in gf-refine) then see one and the same scene. E resting the object on
  // the lowest observed point instead would lift it by what the cameras did not see of its bottom.
  const std::string base_path = ResolveScenePath(base_scene);
  double lowest = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& v : mesh.vertices) lowest = std::min(lowest, (R_world_obj * v).z());
  if (!std::isfinite(lowest)) throw InputError(record.id + ": placement: the mesh has no vertex");
  const double z = LoadScene(base_path).table_height - lowest;
  nlohmann::json json = ReadJsonFile(base_path);
  const Eigen::Vector3d rpy = RotationToRpy(R_world_obj);
  json["name"] = json.value("name", std::string("scene")) + "/" + record.id + "/" + protocol +
                 "/p" + std::to_string(index);
  json["object"] = {
      {"frame", "T_world_obj"}, {"translation", {x, y, z}}, {"rpy", {rpy.x(), rpy.y(), rpy.z()}}};
  json["place_on_table"] = false;
  placement.scene_path =
      output_dir + "/scenes/" + record.id + "_" + protocol + "_p" + std::to_string(index) + ".json";
  CreateDirectories(output_dir + "/scenes");
  WriteJsonFile(placement.scene_path, json);
  placement.scene = LoadScene(placement.scene_path);
  return placement;
}

}  // namespace gf
