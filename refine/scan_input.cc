#include "refine/scan_input.h"

#include "core/depth_image.h"
#include "core/errors.h"
#include "core/file_utils.h"
#include "core/json_utils.h"
#include "core/options.h"
#include "core/transform.h"

#include <pcl/ModelCoefficients.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

namespace gf {
namespace {

Eigen::Matrix4d PoseFromJson(const std::string& path) {
  const nlohmann::json json = ReadJsonFile(path);
  const JsonObject root(json, path);
  root.RejectUnknownKeys({"T_base_camera", "translation", "rpy", "quaternion", "frame"});
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  if (root.Has("T_base_camera")) {
    if (!Matrix4FromJson(json.at("T_base_camera"), &T)) {
      root.Fail("T_base_camera", "expected a 4x4 array of finite numbers");
    }
  } else {
    T.topRightCorner<3, 1>() = root.Vector3("translation");
    if (root.Has("quaternion")) {
      const nlohmann::json& q = json.at("quaternion");
      if (!q.is_array() || q.size() != 4 ||
          !std::all_of(q.begin(), q.end(), [](const auto& v) { return v.is_number(); })) {
        root.Fail("quaternion", "expected [w, x, y, z]");
      }
      Eigen::Quaterniond quaternion(
          q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>());
      if (!(std::abs(quaternion.norm() - 1.0) < 1e-3)) {
        root.Fail("quaternion", "expected a unit quaternion [w, x, y, z]");
      }
      T.topLeftCorner<3, 3>() = quaternion.normalized().toRotationMatrix();
    } else if (root.Has("rpy")) {
      T.topLeftCorner<3, 3>() = RpyToRotation(root.Vector3("rpy"));
    } else {
      root.Fail("rpy", "expected T_base_camera, or translation with rpy or quaternion");
    }
  }
  CheckRigidPose(T, path);
  return T;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr ToPcl(const std::vector<Eigen::Vector3f>& points) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->reserve(points.size());
  for (const Eigen::Vector3f& p : points) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  return cloud;
}

// A frame with z = `up`, x = `x_hint` laid onto the plane ⟂ up, at `origin`.
Eigen::Matrix4d FrameOnPlane(const Eigen::Vector3d& origin,
                             const Eigen::Vector3d& up,
                             const Eigen::Vector3d& x_hint) {
  Eigen::Vector3d x = x_hint - x_hint.dot(up) * up;
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitY() - up.y() * up;
  Eigen::Matrix3d R;
  R.col(0) = x.normalized();
  R.col(2) = up;
  R.col(1) = up.cross(R.col(0));
  return MakeTransform(R, origin);
}

}  // namespace

void ScanOptions::Check() const {
  CheckOption(camera_pose.empty() || T_base_camera.empty(),
              "camera_pose",
              "one of --camera_pose and --T_base_camera, not both");
  CheckOption(plane_distance > 0.0 && plane_distance < 0.1, "plane_distance", "(0, 0.1) m");
  CheckOption(plane_iterations >= 10, "plane_iterations", "an integer >= 10");
  CheckOption(plane_max_tilt > 0.0 && plane_max_tilt < 1.5, "plane_max_tilt", "(0, 1.5) rad");
  CheckOption(min_height >= 0.0 && min_height < max_height,
              "min_height",
              "0 <= min_height < max_height (m above the table)");
  CheckOption(
      cluster_tolerance > 0.0 && cluster_tolerance < 0.2, "cluster_tolerance", "(0, 0.2) m");
  CheckOption(min_cluster_points >= 1, "min_cluster_points", "an integer >= 1");
  const bool index = !object.empty() && std::all_of(object.begin(), object.end(), ::isdigit);
  CheckOption(object == "largest" || object == "nearest" || index,
              "object",
              "largest, nearest or a cluster index (0: the largest)");
}

void ScanOptions::Register(OptionRegistry* r) {
  r->Add("camera_pose", &camera_pose, "scan: camera pose JSON (T_base_camera, or translation+rpy)");
  r->Add("T_base_camera", &T_base_camera, "scan: camera pose, 16 numbers row-major");
  r->Add("camera_intrinsics",
         &camera_intrinsics,
         "depth-image scan (.png, 16-bit mm): the camera JSON (width, height, fx, fy, cx, cy)");
  r->Add("plane_distance", &plane_distance, "scan: RANSAC table-plane inlier distance, m");
  r->Add("plane_iterations", &plane_iterations, "scan: RANSAC iterations");
  r->Add("plane_max_tilt", &plane_max_tilt, "scan: the table's largest tilt off the base z, rad");
  r->Add("min_height", &min_height, "scan: points lower above the table belong to it, m");
  r->Add("max_height", &max_height, "scan: points higher above the table are ignored, m");
  r->Add("cluster_tolerance", &cluster_tolerance, "scan: Euclidean clustering distance, m");
  r->Add("min_cluster_points", &min_cluster_points, "scan: smallest object cluster");
  r->Add("object", &object, "scan: which cluster: largest | nearest | INDEX (0: largest)");
}

bool IsScanFile(const std::string& path) {
  const std::string extension = LowerExtension(path);
  return extension == "pcd" || extension == "ply" || extension == "png";
}

Eigen::Matrix4d ReadCameraPose(const ScanOptions& options) {
  if (!options.camera_pose.empty()) {
    if (!FileExists(options.camera_pose)) throw InputError(options.camera_pose + ": no such file");
    return PoseFromJson(options.camera_pose);
  }
  if (options.T_base_camera.empty()) {
    throw InputError(
        "--camera_pose / --T_base_camera: a scan needs the camera's pose in the "
        "robot's base frame");
  }
  std::string text = options.T_base_camera;
  std::replace(text.begin(), text.end(), ',', ' ');
  std::istringstream in(text);
  std::vector<double> values;
  for (std::string token; in >> token;) {
    char* end = nullptr;
    const double value = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0') {
      throw InputError("--T_base_camera: '" + token + "' is not a number");
    }
    values.push_back(value);
  }
  if (values.size() != 16) {
    throw InputError("--T_base_camera: expected 16 numbers (a row-major 4x4), got " +
                     std::to_string(values.size()));
  }
  Eigen::Matrix4d T;
  for (int k = 0; k < 16; ++k) T(k / 4, k % 4) = values[k];
  CheckRigidPose(T, "--T_base_camera");
  return T;
}

SegmentedScan SegmentScan(const std::string& path, const ScanOptions& options) {
  options.Check();
  SegmentedScan out;
  out.T_base_camera = ReadCameraPose(options);
  ObjectCloud scan;
  if (LowerExtension(path) == "png") {
    if (options.camera_intrinsics.empty()) {
      throw InputError(path +
                       ": a depth image needs its camera: pass --camera_intrinsics "
                       "camera.json (width, height, fx, fy, cx, cy)");
    }
    scan.source = path;
    scan.points =
        ReadDepthPng(path, ReadCameraJson(options.camera_intrinsics), &scan.removed_non_finite);
    if (scan.points.empty()) throw InputError(path + ": no pixel has a depth");
  } else {
    scan = LoadObjectCloud(path, 0);  // NaN / inf pixels removed and counted
  }
  std::vector<Eigen::Vector3f> points_base;
  points_base.reserve(scan.points.size());
  const Eigen::Matrix4f T = out.T_base_camera.cast<float>();
  for (const Eigen::Vector3f& p : scan.points) {
    points_base.push_back(T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>());
  }
  const pcl::PointCloud<pcl::PointXYZ>::Ptr cloud = ToPcl(points_base);

  // The table: the largest plane within plane_max_tilt of horizontal.
  pcl::SACSegmentation<pcl::PointXYZ> ransac;
  ransac.setOptimizeCoefficients(true);
  ransac.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
  ransac.setAxis(Eigen::Vector3f::UnitZ());
  ransac.setEpsAngle(options.plane_max_tilt);
  ransac.setMethodType(pcl::SAC_RANSAC);
  ransac.setDistanceThreshold(options.plane_distance);
  ransac.setMaxIterations(options.plane_iterations);
  ransac.setInputCloud(cloud);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
  ransac.segment(inliers, coefficients);
  if (inliers.indices.size() < 3 || coefficients.values.size() != 4) {
    throw InputError(path + ": no table plane found (RANSAC: no plane within " +
                     std::to_string(options.plane_max_tilt) +
                     " rad of horizontal in the base frame)");
  }
  Eigen::Vector4d plane(coefficients.values[0],
                        coefficients.values[1],
                        coefficients.values[2],
                        coefficients.values[3]);
  plane /= plane.head<3>().norm();
  if (plane.z() < 0.0) plane = -plane;
  out.plane_base = plane;
  out.table_points = static_cast<int>(inliers.indices.size());

  // What stands on it, clustered.
  pcl::PointCloud<pcl::PointXYZ>::Ptr above(new pcl::PointCloud<pcl::PointXYZ>);
  for (const Eigen::Vector3f& p : points_base) {
    const double height = plane.head<3>().dot(p.cast<double>()) + plane.w();
    if (height > options.min_height && height < options.max_height) {
      above->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
    }
  }
  std::vector<pcl::PointIndices> clusters;
  if (!above->empty()) {
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
    tree->setInputCloud(above);
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> extraction;
    extraction.setClusterTolerance(options.cluster_tolerance);
    extraction.setMinClusterSize(options.min_cluster_points);
    extraction.setMaxClusterSize(std::numeric_limits<int>::max());
    extraction.setSearchMethod(tree);
    extraction.setInputCloud(above);
    extraction.extract(clusters);
  }
  if (clusters.empty()) {
    throw InputError(path + ": no object on the table (" + std::to_string(above->size()) +
                     " points above it, no cluster of >= " +
                     std::to_string(options.min_cluster_points) + " points)");
  }
  std::stable_sort(clusters.begin(), clusters.end(), [](const auto& a, const auto& b) {
    return a.indices.size() > b.indices.size();
  });
  std::vector<Eigen::Vector3d> centroids;
  for (const pcl::PointIndices& c : clusters) {
    out.cluster_sizes.push_back(static_cast<int>(c.indices.size()));
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (int i : c.indices) centroid += above->at(i).getVector3fMap().cast<double>();
    centroids.push_back(centroid / static_cast<double>(c.indices.size()));
  }
  if (options.object == "nearest") {
    for (size_t k = 1; k < centroids.size(); ++k) {
      if (centroids[k].head<2>().norm() < centroids[out.chosen].head<2>().norm()) {
        out.chosen = static_cast<int>(k);
      }
    }
  } else if (options.object != "largest") {
    out.chosen = std::stoi(options.object);
    if (out.chosen >= static_cast<int>(clusters.size())) {
      throw InputError(path + ": --object " + options.object + ": the scan has " +
                       std::to_string(clusters.size()) + " object cluster(s) (0 is the largest)");
    }
  }

  // Frames: the object's on the table below its centroid, the world the table's below the base.
  const Eigen::Vector3d up = plane.head<3>();
  const Eigen::Vector3d centroid = centroids[out.chosen];
  out.T_base_obj =
      FrameOnPlane(centroid - (up.dot(centroid) + plane.w()) * up, up, Eigen::Vector3d::UnitX());
  const Eigen::Matrix4d T_base_table =
      FrameOnPlane(-plane.w() * up, up, Eigen::Vector3d::UnitX());  // the base origin's foot
  const Eigen::Matrix4d T_obj_base = InvertRigid(out.T_base_obj);
  ObjectCloud& object = out.object;
  object.source = path + " (cluster " + std::to_string(out.chosen) + ")";
  object.object_id = std::filesystem::path(path).stem().string();
  object.removed_non_finite = scan.removed_non_finite;
  const Eigen::Matrix4f T_obj_base_f = T_obj_base.cast<float>();
  for (int i : clusters[out.chosen].indices) {
    const Eigen::Vector3f p = above->at(i).getVector3fMap();
    object.points.push_back(T_obj_base_f.topLeftCorner<3, 3>() * p +
                            T_obj_base_f.topRightCorner<3, 1>());
  }
  object.T_obj_camera = {T_obj_base * out.T_base_camera};

  out.scene.name = "scan";
  out.scene.source_file = path;
  out.scene.T_world_base = InvertRigid(T_base_table);
  out.scene.table_height = 0.0;
  out.scene.T_world_obj = out.scene.T_world_base * out.T_base_obj;
  out.scene.place_on_table = false;
  return out;
}

}  // namespace gf
