// A raw depth-camera scan as gf-refine's input (`--scene scan.pcd --camera_pose pose.json`, or a
// depth image: `--scene depth.png --camera_intrinsics camera.json --camera_pose pose.json`): the
// scan in the camera frame (organised or not; NaN / inf pixels, or pixels without depth, removed
// and counted), the camera in
// the robot's base frame, the table found by PCL's RANSAC plane fit (SACSegmentation, a plane
// within `plane_max_tilt` of horizontal in the base frame), what stands on it clustered
// (EuclideanClusterExtraction), one cluster chosen as the object.
//
// Frames: the object frame has its origin on the table below the cluster's centroid, z the table's
// up normal and x the base's x laid onto the table, like the object frames of our datasets (z up,
// resting on z = 0). The scene's world frame is the table's (origin below the base, z up), so its
// table is exactly z = 0 and E, the samplers and the judge see the plane RANSAC found.
#pragma once

#include "refine/cloud_input.h"
#include "refine/scene.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace gf {

class OptionRegistry;

struct ScanOptions {
  std::string camera_pose;    // JSON: {"T_base_camera": 4x4} or {"translation", "rpy"|"quaternion"}
  std::string T_base_camera;  // or 16 numbers, row-major (spaces or commas)
  // A depth-image scan (.png, 16-bit mm): its camera's intrinsics (core/depth_image.h's JSON).
  std::string camera_intrinsics;
  double plane_distance = 0.008;  // m, RANSAC inlier distance
  int plane_iterations = 2000;
  double plane_max_tilt = 0.35;      // rad (20°) off the base's z
  double min_height = 0.008;         // m above the plane: lower points are the table's
  double max_height = 0.6;           // m above the plane: higher points are ignored
  double cluster_tolerance = 0.012;  // m, Euclidean clustering
  int min_cluster_points = 50;
  std::string object = "largest";  // largest | nearest (to the base) | INDEX (0: the largest)
  void Check() const;
  void Register(OptionRegistry* registry);
};

struct SegmentedScan {
  ObjectCloud object;  // in the object frame, with the camera's pose
  Eigen::Matrix4d T_base_obj = Eigen::Matrix4d::Identity();
  Eigen::Matrix4d T_base_camera = Eigen::Matrix4d::Identity();
  Eigen::Vector4d plane_base = Eigen::Vector4d::Zero();  // n·p + d = 0, n up, base frame
  int table_points = 0;
  std::vector<int> cluster_sizes;  // largest first
  int chosen = 0;                  // index into cluster_sizes
  Scene scene;                     // world = the table frame; the object placed
};

// Whether `path` names a scan (.pcd / .ply cloud in the camera frame, or a .png depth image with
// --camera_intrinsics) rather than a scene config.
bool IsScanFile(const std::string& path);

// The camera pose of `options` (one of camera_pose, T_base_camera). Throws InputError naming the
// file or field: missing, non-finite, not rigid.
Eigen::Matrix4d ReadCameraPose(const ScanOptions& options);

// Segments the scan at `path`; `base_scene` gives the robot's name and the scene's name. Throws
// InputError naming the file: unreadable, no plane, nothing on it, a bad --object.
SegmentedScan SegmentScan(const std::string& path, const ScanOptions& options);

}  // namespace gf
