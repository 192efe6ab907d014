// Where gf-evaluate puts an object on the table, and what the robot's cameras then see of it.
//
// Placement k of an object (keyed by seed, object id and k): a position uniform in the table area,
// a yaw uniform in [-π, π) and — with resting poses on — a stable resting pose drawn by its
// quasi-static probability (evaluate/resting_poses.h; lying poses included), else the mesh's own
// frame, resting on its lowest mesh vertex. The scene is written as
// <output>/scenes/<id>_<protocol>_p<k>.json with that height and place_on_table false, so that
// refine (through --scene) and the judge see the same table and the same object pose. A placement
// in a resting pose gets its own cloud, rendered by the dataset's renderer with the object so
// turned (cameras above the table) and written as <output>/observations/<id>_p<k>.h5, in the object
// frame like every observation.
#pragma once

#include "core/manifest.h"
#include "core/mesh.h"
#include "core/observation_file.h"
#include "refine/scene.h"

#include <cstdint>
#include <string>

namespace gf {

class OptionRegistry;

struct PlacementOptions {
  // The object's position on the table, in the scene's world frame.
  double x_min = 0.45, x_max = 0.6;
  double y_min = -0.2, y_max = 0.2;
  bool resting_poses = true;  // draw a stable resting pose (the robot protocol)
  void Check() const;
  void Register(OptionRegistry* registry);
};

struct Placement {
  int index = 0;
  Scene scene;            // T_world_obj: the turn and the position, resting on the table
  int resting_pose = -1;  // among the object's stable poses, most probable first (-1: none)
  double resting_probability = 1.0;
  std::string scene_path;  // the scene written
  std::string cloud_path;  // the cloud refine reads
};

// Draws placement `index`, writes its scene and, in a resting pose, renders its cloud. `base_scene`
// names the scene config (robot base and table); `observed` is the object's observation file (its
// camera and point count are reused); `mesh` the object's mesh (object frame).
Placement MakePlacement(const PlacementOptions& options,
                        const std::string& base_scene,
                        const ObjectRecord& record,
                        const TriangleMesh& mesh,
                        const std::string& observed,
                        const std::string& protocol,
                        int index,
                        uint64_t seed,
                        const std::string& output_dir);

}  // namespace gf
