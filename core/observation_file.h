// Per-object observation files (observations/<object>.h5): rendered partial point clouds, as a
// robot's depth cameras would see the object, with the part label of every point.
//
// Each cloud fuses several camera views (the paper uses 4) into the object frame and is resampled
// to a fixed point count, so the clouds of a file stack into one C×N×3 array. The files sit beside
// the grasp files (same object id, same folder layout), in a group `observations/` that a grasp
// file may also carry: ReadObservationFile reads the group from either. docs/formats.md lists every
// field.
//
// Kept free of HDF5 headers on purpose: only observation_file.cc talks to the HDF5 library.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace gf {

// A pinhole depth camera (no distortion). Defaults: an Intel RealSense D435 depth stream at
// 640×480 (≈ 87°×58° field of view).
struct CameraIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 383.0;  // pixels
  double fy = 383.0;
  double cx = 320.0;
  double cy = 240.0;
};

// One fused cloud: the points of all its views in the object frame.
struct ObservedCloud {
  // points_obj[i]: a surface point in the object (mesh) frame, m.
  std::vector<Eigen::Vector3f> points_obj;
  // part_labels[i]: index into ObservationSet::part_names of the face the point came from; -1 if
  // the object has no part labels. Same size as points_obj.
  std::vector<int32_t> part_labels;
  // The views fused into this cloud: camera frame (x right, y down, z forward, OpenCV) in the
  // object frame.
  std::vector<Eigen::Matrix4d> T_obj_camera;
};

// All observations of one object.
struct ObservationSet {
  std::string object_id;
  std::vector<std::string> part_names;  // e.g. {"body", "handle"}; may be empty
  CameraIntrinsics camera;
  // Every cloud has the same number of points and the same number of views.
  std::vector<ObservedCloud> clouds;

  // Run metadata.
  std::string options_json;  // the effective options of the run that wrote the file (JSON text)
  uint64_t seed = 0;
  std::string producer;  // e.g. "gf-datasets render 0.1.0"

  size_t size() const { return clouds.size(); }
  size_t points_per_cloud() const { return clouds.empty() ? 0 : clouds[0].points_obj.size(); }
  size_t views_per_cloud() const { return clouds.empty() ? 0 : clouds[0].T_obj_camera.size(); }

  // Throws std::invalid_argument naming the field unless all clouds have the same point and view
  // counts, labels are -1 or valid part indices, every number is finite and camera poses are rigid.
  void Check() const;
};

// Writes `set` atomically (a temporary in the same folder, renamed when complete; parent folders
// are created). The same set always gives the same bytes. Throws std::invalid_argument if
// set.Check() fails, std::runtime_error naming the file on I/O errors.
void WriteObservationFile(const std::string& path, const ObservationSet& set);

// Reads the `observations/` group of a file written by WriteObservationFile (or of any HDF5 file
// carrying that group). Throws InputError naming the file and the dataset on anything missing or
// malformed.
ObservationSet ReadObservationFile(const std::string& path);

}  // namespace gf
