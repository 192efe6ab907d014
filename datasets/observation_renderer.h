// Rendered partial point clouds: what a robot's depth cameras see of an object.
//
// A view is a pinhole depth camera looking at the object's centroid from a random direction above
// the table; each pixel's ray is cast against the mesh (core/mesh_query.h) and the hit keeps the
// part label of its face. A noise model then perturbs it like a stereo depth sensor: Gaussian depth
// noise growing with the square of the range, dropout at grazing angles, and dropout at depth
// edges. As in the paper, several views (4 by default) are fused into one cloud in the object
// frame, downsampled on a voxel grid (PCL) and resampled to a fixed point count.
//
// Every draw is keyed by (seed, object id, cloud index), so a cloud never depends on thread count
// or on which other clouds were rendered.
#pragma once

#include "core/mesh_query.h"
#include "core/observation_file.h"
#include "core/options.h"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace gf {

class Rng;

struct DepthNoiseOptions {
  bool enabled = true;
  // Depth standard deviation sigma(z) = base + quadratic·z², m (a D435 at 0.6 m: about 1 mm).
  double base = 0.0003;
  double quadratic = 0.002;
  // Beyond this angle between the ray and the surface normal, points drop out with a probability
  // rising linearly to 1 at 90°.
  double grazing_angle = 1.309;  // rad (75°)
  // A pixel next to a miss or to a depth jump larger than edge_jump drops out with this
  // probability.
  double edge_dropout = 0.5;
  double edge_jump = 0.01;  // m
  void Check() const;
  void Register(OptionRegistry* registry);
};

struct RenderOptions {
  CameraIntrinsics camera;
  int views_per_cloud = 4;
  // Camera distance from the object's centroid and elevation above the object's xy plane. Views of
  // one cloud are spread evenly in azimuth around a random start, each jittered.
  double distance_min = 0.5;     // m
  double distance_max = 0.8;     // m
  double elevation_min = 0.26;   // rad (15°)
  double elevation_max = 1.05;   // rad (60°)
  double azimuth_jitter = 0.35;  // rad, uniform ±
  double voxel_size = 0.003;     // m; 0 disables the voxel grid
  int points_per_cloud = 1024;   // the fused cloud is resampled to exactly this many
  DepthNoiseOptions noise;
  void Check() const;
  void Register(OptionRegistry* registry);
};

// One rendered view: points in the camera frame (OpenCV: x right, y down, z forward), with labels.
struct DepthView {
  Eigen::Matrix4d T_obj_camera = Eigen::Matrix4d::Identity();
  std::vector<Eigen::Vector3f> points_camera;
  std::vector<int32_t> part_labels;  // face part of every point, -1 when the mesh has none
  int rays_cast = 0;
};

// A camera at `eye` (object frame) looking at `target`, with the image's "up" (−y) as close to
// `up` as possible.
Eigen::Matrix4d LookAtCamera(const Eigen::Vector3d& eye,
                             const Eigen::Vector3d& target,
                             const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ());

// Ray casts the mesh from T_obj_camera; noise (when enabled) is drawn from rng. Only pixels inside
// the bounding rectangle of the object's projection are cast.
DepthView RenderDepthView(const MeshQuery& mesh,
                          const CameraIntrinsics& camera,
                          const Eigen::Matrix4d& T_obj_camera,
                          const DepthNoiseOptions& noise,
                          Rng* rng);

// The camera poses of cloud `cloud_index` of object `object_id`.
std::vector<Eigen::Matrix4d> DrawViewPoses(const MeshQuery& mesh,
                                           const RenderOptions& options,
                                           uint64_t seed,
                                           const std::string& object_id,
                                           int cloud_index);

// Renders cloud `cloud_index`: its views, fused in the object frame, voxel-downsampled and
// resampled; the views themselves are kept in *views when it is not null. Throws
// std::runtime_error when no view sees the object.
ObservedCloud RenderFusedCloud(const MeshQuery& mesh,
                               const RenderOptions& options,
                               uint64_t seed,
                               const std::string& object_id,
                               int cloud_index,
                               std::vector<DepthView>* views = nullptr);

// Voxel-grid downsampling (PCL): one point per occupied voxel at the centroid of its points, with
// the most frequent part label among them (ties: the lower label). Output sorted by voxel.
void VoxelDownsample(double voxel_size,
                     std::vector<Eigen::Vector3f>* points,
                     std::vector<int32_t>* labels);

// Exactly `count` points: a random subset when there are more, all of them plus random repeats
// when there are fewer. Throws std::invalid_argument when there are none.
void ResampleToCount(int count,
                     Rng* rng,
                     std::vector<Eigen::Vector3f>* points,
                     std::vector<int32_t>* labels);

}  // namespace gf
