#include "datasets/observation_renderer.h"

#include "core/rng.h"
#include "core/transform.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace gf {
namespace {

// Salts of the independent random streams of one cloud.
uint64_t ObjectStream(const std::string& object_id, const char* purpose) {
  return HashString(object_id + "/" + purpose);
}

struct PixelRect {
  int u0 = 0, v0 = 0, u1 = 0, v1 = 0;  // [u0, u1) × [v0, v1)
  int width() const { return u1 - u0; }
  int height() const { return v1 - v0; }
};

// The pixels that can see the mesh: the bounding rectangle of its projected vertices (the mesh
// lies in their convex hull, whose projection is that of the vertices), or the whole image when a
// vertex is behind the camera.
PixelRect MeshPixels(const CameraIntrinsics& camera,
                     const Eigen::Matrix4d& T_camera_obj,
                     const std::vector<Eigen::Vector3d>& vertices) {
  PixelRect rect{0, 0, camera.width, camera.height};
  double u_min = std::numeric_limits<double>::infinity(), u_max = -u_min;
  double v_min = u_min, v_max = -u_min;
  const Eigen::Matrix3d R = T_camera_obj.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = T_camera_obj.topRightCorner<3, 1>();
  for (const Eigen::Vector3d& vertex : vertices) {
    const Eigen::Vector3d p = R * vertex + t;
    if (p.z() <= 1e-6) return rect;
    const double u = camera.cx + camera.fx * p.x() / p.z();
    const double v = camera.cy + camera.fy * p.y() / p.z();
    u_min = std::min(u_min, u), u_max = std::max(u_max, u);
    v_min = std::min(v_min, v), v_max = std::max(v_max, v);
  }
  // Pixel (u, v) casts through (u + 0.5, v + 0.5): keep every pixel whose centre can see the mesh.
  rect.u0 = std::clamp(static_cast<int>(std::floor(u_min - 0.5)), 0, camera.width);
  rect.u1 = std::clamp(static_cast<int>(std::ceil(u_max + 0.5)), 0, camera.width);
  rect.v0 = std::clamp(static_cast<int>(std::floor(v_min - 0.5)), 0, camera.height);
  rect.v1 = std::clamp(static_cast<int>(std::ceil(v_max + 0.5)), 0, camera.height);
  return rect;
}

}  // namespace

void DepthNoiseOptions::Check() const {
  CheckOption(base >= 0.0 && std::isfinite(base), "noise_base", "a length >= 0 in metres");
  CheckOption(quadratic >= 0.0 && std::isfinite(quadratic), "noise_quadratic", "a value >= 0, 1/m");
  CheckOption(grazing_angle > 0.0 && grazing_angle <= kPi / 2,
              "noise_grazing_angle",
              "an angle in (0, pi/2] radians");
  CheckOption(edge_dropout >= 0.0 && edge_dropout <= 1.0, "noise_edge_dropout", "a probability");
  CheckOption(edge_jump > 0.0, "noise_edge_jump", "a positive length in metres");
}

void DepthNoiseOptions::Register(OptionRegistry* r) {
  r->Add("noise", &enabled, "simulate depth-sensor noise and dropout");
  r->Add("noise_base", &base, "depth noise sigma at zero range, m");
  r->Add("noise_quadratic", &quadratic, "depth noise sigma growth: + quadratic * z^2, 1/m");
  r->Add("noise_grazing_angle", &grazing_angle, "dropout starts at this ray/normal angle, rad");
  r->Add("noise_edge_dropout", &edge_dropout, "dropout probability at depth edges");
  r->Add("noise_edge_jump", &edge_jump, "depth jump between neighbours that makes an edge, m");
}

void RenderOptions::Check() const {
  CheckOption(camera.width >= 1 && camera.height >= 1, "width", "image size >= 1 pixel");
  CheckOption(camera.fx > 0 && camera.fy > 0, "fx", "focal lengths > 0 pixels");
  CheckOption(views_per_cloud >= 1, "views", "at least 1 view per cloud");
  CheckOption(distance_min > 0 && distance_max >= distance_min,
              "distance_min",
              "0 < distance_min <= distance_max, m");
  CheckOption(
      elevation_min >= -kPi / 2 && elevation_max <= kPi / 2 && elevation_min <= elevation_max,
      "elevation_min",
      "-pi/2 <= elevation_min <= elevation_max <= pi/2");
  CheckOption(azimuth_jitter >= 0, "azimuth_jitter", "an angle >= 0");
  CheckOption(voxel_size >= 0, "voxel_size", "a length >= 0 in metres (0: off)");
  CheckOption(points_per_cloud >= 1, "points", "at least 1 point per cloud");
  noise.Check();
}

void RenderOptions::Register(OptionRegistry* r) {
  r->Add("width", &camera.width, "image width, pixels");
  r->Add("height", &camera.height, "image height, pixels");
  r->Add("fx", &camera.fx, "focal length x, pixels");
  r->Add("fy", &camera.fy, "focal length y, pixels");
  r->Add("cx", &camera.cx, "principal point x, pixels");
  r->Add("cy", &camera.cy, "principal point y, pixels");
  r->Add("views", &views_per_cloud, "camera views fused into one cloud");
  r->Add("distance_min", &distance_min, "camera distance from the object centroid, m");
  r->Add("distance_max", &distance_max, "camera distance from the object centroid, m");
  r->Add("elevation_min", &elevation_min, "camera elevation above the object's xy plane, rad");
  r->Add("elevation_max", &elevation_max, "camera elevation above the object's xy plane, rad");
  r->Add("azimuth_jitter", &azimuth_jitter, "random azimuth offset of each view, rad");
  r->Add("voxel_size", &voxel_size, "voxel grid cell for downsampling, m (0: off)");
  r->Add("points", &points_per_cloud, "points per fused cloud after resampling");
  noise.Register(r);
}

Eigen::Matrix4d LookAtCamera(const Eigen::Vector3d& eye,
                             const Eigen::Vector3d& target,
                             const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(up);
  // Looking straight along `up`: any right direction will do; take one that is fixed.
  if (x.norm() < 1e-9) x = z.cross(Eigen::Vector3d::UnitX());
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R << x, y, z;
  return MakeTransform(R, eye);
}

DepthView RenderDepthView(const MeshQuery& mesh,
                          const CameraIntrinsics& camera,
                          const Eigen::Matrix4d& T_obj_camera,
                          const DepthNoiseOptions& noise,
                          Rng* rng) {
  const TriangleMesh& m = mesh.mesh();
  const Eigen::Vector3d center = mesh.properties().centroid;
  double radius = 0.0;
  for (const Eigen::Vector3d& v : m.vertices) radius = std::max(radius, (v - center).norm());
  const Eigen::Matrix4d T_camera_obj = InvertRigid(T_obj_camera);
  const PixelRect rect = MeshPixels(camera, T_camera_obj, m.vertices);
  const Eigen::Matrix3d R = T_obj_camera.topLeftCorner<3, 3>();
  const Eigen::Vector3d eye = T_obj_camera.topRightCorner<3, 1>();
  const double max_distance =
      (eye - center).norm() + radius + 1.0;  // no hit can be farther than the far side

  // Pass 1: the depth image of the rectangle (NaN: no hit).
  const int w = rect.width(), h = rect.height();
  struct Pixel {
    float depth = std::numeric_limits<float>::quiet_NaN();
    float cos_incidence = 0.0f;
    int face = -1;
    Eigen::Vector3d ray_camera;
  };
  std::vector<Pixel> pixels(static_cast<size_t>(std::max(w, 0)) * std::max(h, 0));
  DepthView view;
  view.T_obj_camera = T_obj_camera;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      Pixel& px = pixels[static_cast<size_t>(v) * w + u];
      px.ray_camera = Eigen::Vector3d((rect.u0 + u + 0.5 - camera.cx) / camera.fx,
                                      (rect.v0 + v + 0.5 - camera.cy) / camera.fy,
                                      1.0);
      const Eigen::Vector3d dir_obj = (R * px.ray_camera).normalized();
      ++view.rays_cast;
      const std::optional<RayHit> hit = mesh.FirstHit(eye, dir_obj, max_distance);
      if (!hit) continue;
      // Depth along the optical axis: the hit's z in the camera frame.
      px.depth = static_cast<float>(hit->distance / px.ray_camera.norm());
      px.cos_incidence = static_cast<float>(std::abs(hit->normal.dot(dir_obj)));
      px.face = hit->face;
    }
  }

  // Pass 2: dropout and depth noise, pixels in raster order so draws are reproducible.
  const auto depth_at = [&](int u, int v) {
    if (u < 0 || v < 0 || u >= w || v >= h) return std::numeric_limits<float>::quiet_NaN();
    return pixels[static_cast<size_t>(v) * w + u].depth;
  };
  const double cos_grazing = std::cos(noise.grazing_angle);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const Pixel& px = pixels[static_cast<size_t>(v) * w + u];
      if (std::isnan(px.depth)) continue;
      double depth = px.depth;
      if (noise.enabled) {
        bool edge = false;
        for (const auto& [du, dv] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
          const float d = depth_at(u + du, v + dv);
          edge = edge || std::isnan(d) || std::abs(d - px.depth) > noise.edge_jump;
        }
        if (edge && rng->Bernoulli(noise.edge_dropout)) continue;
        if (px.cos_incidence < cos_grazing) {
          const double angle = std::acos(std::clamp<double>(px.cos_incidence, 0.0, 1.0));
          const double p = (angle - noise.grazing_angle) / (kPi / 2 - noise.grazing_angle);
          if (rng->Bernoulli(p)) continue;
        }
        depth += rng->Normal(0.0, noise.base + noise.quadratic * depth * depth);
        if (!(depth > 0.0)) continue;
      }
      view.points_camera.push_back((px.ray_camera * depth).cast<float>());
      view.part_labels.push_back(m.HasParts() ? m.face_parts[px.face] : -1);
    }
  }
  return view;
}

std::vector<Eigen::Matrix4d> DrawViewPoses(const MeshQuery& mesh,
                                           const RenderOptions& options,
                                           uint64_t seed,
                                           const std::string& object_id,
                                           int cloud_index) {
  Rng rng(seed, ObjectStream(object_id, "views"), static_cast<uint64_t>(cloud_index));
  const Eigen::Vector3d target = mesh.properties().centroid;
  const double start = rng.Uniform(-kPi, kPi);
  std::vector<Eigen::Matrix4d> poses;
  for (int k = 0; k < options.views_per_cloud; ++k) {
    const double azimuth = start + 2.0 * kPi * k / options.views_per_cloud +
                           rng.Uniform(-options.azimuth_jitter, options.azimuth_jitter);
    const double elevation = rng.Uniform(options.elevation_min, options.elevation_max);
    const double distance = rng.Uniform(options.distance_min, options.distance_max);
    const Eigen::Vector3d direction(std::cos(elevation) * std::cos(azimuth),
                                    std::cos(elevation) * std::sin(azimuth),
                                    std::sin(elevation));
    poses.push_back(LookAtCamera(target + distance * direction, target));
  }
  return poses;
}

ObservedCloud RenderFusedCloud(const MeshQuery& mesh,
                               const RenderOptions& options,
                               uint64_t seed,
                               const std::string& object_id,
                               int cloud_index,
                               std::vector<DepthView>* views) {
  ObservedCloud cloud;
  if (views != nullptr) views->clear();
  cloud.T_obj_camera = DrawViewPoses(mesh, options, seed, object_id, cloud_index);
  for (size_t k = 0; k < cloud.T_obj_camera.size(); ++k) {
    Rng noise_rng(seed,
                  ObjectStream(object_id, "noise"),
                  static_cast<uint64_t>(cloud_index) * options.views_per_cloud + k);
    const DepthView view =
        RenderDepthView(mesh, options.camera, cloud.T_obj_camera[k], options.noise, &noise_rng);
    const Eigen::Matrix3f R = view.T_obj_camera.topLeftCorner<3, 3>().cast<float>();
    const Eigen::Vector3f t = view.T_obj_camera.topRightCorner<3, 1>().cast<float>();
    for (size_t i = 0; i < view.points_camera.size(); ++i) {
      cloud.points_obj.push_back(R * view.points_camera[i] + t);
      cloud.part_labels.push_back(view.part_labels[i]);
    }
    if (views != nullptr) views->push_back(view);
  }
  if (cloud.points_obj.empty()) {
    throw std::runtime_error("object " + object_id + ": cloud " + std::to_string(cloud_index) +
                             ": no view sees the object");
  }
  if (options.voxel_size > 0) {
    VoxelDownsample(options.voxel_size, &cloud.points_obj, &cloud.part_labels);
  }
  Rng resample_rng(seed, ObjectStream(object_id, "resample"), static_cast<uint64_t>(cloud_index));
  ResampleToCount(options.points_per_cloud, &resample_rng, &cloud.points_obj, &cloud.part_labels);
  return cloud;
}

void ResampleToCount(int count,
                     Rng* rng,
                     std::vector<Eigen::Vector3f>* points,
                     std::vector<int32_t>* labels) {
  const size_t n = points->size();
  if (n == 0) throw std::invalid_argument("ResampleToCount: no points to resample");
  const size_t target = static_cast<size_t>(count);
  std::vector<size_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = i;
  std::vector<size_t> picked;
  if (n >= target) {
    // Partial Fisher–Yates: the first `target` entries are a uniform random subset.
    for (size_t i = 0; i < target; ++i) {
      std::swap(order[i], order[i + static_cast<size_t>(rng->UniformInt(0, n - 1 - i))]);
    }
    picked.assign(order.begin(), order.begin() + target);
  } else {
    picked = order;
    while (picked.size() < target) picked.push_back(static_cast<size_t>(rng->UniformInt(0, n - 1)));
  }
  std::vector<Eigen::Vector3f> new_points;
  std::vector<int32_t> new_labels;
  new_points.reserve(target);
  new_labels.reserve(target);
  for (size_t i : picked) {
    new_points.push_back((*points)[i]);
    new_labels.push_back((*labels)[i]);
  }
  *points = std::move(new_points);
  *labels = std::move(new_labels);
}

}  // namespace gf
