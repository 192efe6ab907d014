// Depth images as a depth camera's driver writes them: 16-bit PNG, one unsigned integer per pixel
// in millimetres, 0 where the camera has no depth (librealsense and the ROS depth topics use this
// format). With them a camera JSON of the pinhole intrinsics:
//   {"width": 640, "height": 480, "fx": 383.0, "fy": 383.0, "cx": 320.0, "cy": 240.0,
//    "depth_unit": 0.001, "T_obj_camera": [[...4 rows...]] (optional, written by gf-datasets)}
// Pixel centres are at integer coordinates (OpenCV's and librealsense's convention): pixel (u, v)
// with depth z is the point ((u − cx)·z/fx, (v − cy)·z/fy, z) in the camera frame (x right, y
// down, z forward).
#pragma once

#include "core/observation_file.h"

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace gf {

// Writes the points (camera frame) as a depth image: each point to the pixel it projects to (the
// nearest one kept where several do), depth rounded to whole millimetres and clamped to 65.535 m;
// points behind the camera or outside the image are left out. Atomic; throws std::runtime_error
// naming the file when it cannot be written.
void WriteDepthPng(const std::string& path,
                   const CameraIntrinsics& camera,
                   const std::vector<Eigen::Vector3f>& points_camera);

// The points of a depth image in the camera frame, one per pixel with depth, in row-major pixel
// order; *missing (if not null) counts the pixels without depth. Throws InputError naming the file
// when it is not a 16-bit single-channel PNG or its size is not the camera's.
std::vector<Eigen::Vector3f> ReadDepthPng(const std::string& path,
                                          const CameraIntrinsics& camera,
                                          int64_t* missing = nullptr);

// The camera JSON above. Read throws InputError naming the file and the field; depth_unit must be
// 0.001 (millimetres) when present.
void WriteCameraJson(const std::string& path,
                     const CameraIntrinsics& camera,
                     const std::optional<Eigen::Matrix4d>& T_obj_camera = std::nullopt);
CameraIntrinsics ReadCameraJson(const std::string& path);

}  // namespace gf
