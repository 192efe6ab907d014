#include "evaluate/grasp_render.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace gf {
namespace {

// Part colours (label 0, 1, 2, …; −1 grey).
uint32_t PartColor(int32_t label) {
  static const uint32_t palette[] = {0x4c72b0, 0xdd8452, 0x55a868, 0x8172b3, 0x937860};
  return label < 0 ? 0x909090 : palette[label % 5];
}

uint32_t Shade(uint32_t rgb, double factor) {
  const auto channel = [&](int shift) {
    return static_cast<uint32_t>(std::clamp(((rgb >> shift) & 0xff) * factor, 0.0, 255.0)) << shift;
  };
  return channel(16) | channel(8) | channel(0);
}

// The skeleton's segments as pairs of control-point indices: origin → palm centre (drawn from 0
// to the midpoint of 2 and 3), the palm bar 2–3 and the fingers 2–4, 3–5.
constexpr int kSegments[3][2] = {{2, 3}, {2, 4}, {3, 5}};

}  // namespace

RgbImage RenderGraspPanels(const ObservedCloud& cloud,
                           const GripperModel& gripper,
                           const std::vector<GraspPanel>& panels,
                           int panel_size) {
  // The view: the first camera's axes (x right, y down, z away from the viewer).
  const Eigen::Matrix3d R_obj_camera = cloud.T_obj_camera.empty()
                                           ? Eigen::Matrix3d::Identity()
                                           : cloud.T_obj_camera[0].topLeftCorner<3, 3>().eval();
  const Eigen::Matrix3d R_camera_obj = R_obj_camera.transpose();
  // One scale for all panels: fit the cloud and every drawn gripper point.
  std::vector<Eigen::Vector3d> extent_points;
  for (const Eigen::Vector3f& p : cloud.points_obj) extent_points.push_back(p.cast<double>());
  const auto gripper_points = [&](const Eigen::Matrix4d& T) {
    std::vector<Eigen::Vector3d> points;
    for (const Eigen::Vector3d& c : gripper.control_points) {
      points.push_back((T * c.homogeneous()).head<3>());
    }
    return points;
  };
  for (const GraspPanel& panel : panels) {
    for (const GraspDrawing& g : panel.grasps) {
      for (const Eigen::Vector3d& p : gripper_points(g.T_obj_grasp)) extent_points.push_back(p);
    }
  }
  Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
  double z_lo = 1e9, z_hi = -1e9;
  for (const Eigen::Vector3d& p : extent_points) {
    const Eigen::Vector3d c = R_camera_obj * p;
    lo = lo.cwiseMin(c.head<2>());
    hi = hi.cwiseMax(c.head<2>());
    z_lo = std::min(z_lo, c.z()), z_hi = std::max(z_hi, c.z());
  }
  if (extent_points.empty()) lo.setZero(), hi.setOnes(), z_lo = 0, z_hi = 1;
  const double margin = 24.0;
  const double scale = (panel_size - 2 * margin) / std::max((hi - lo).maxCoeff(), 1e-6);
  const Eigen::Vector2d center = 0.5 * (lo + hi);
  const auto project = [&](const Eigen::Vector3d& p_obj, int panel) {
    const Eigen::Vector3d c = R_camera_obj * p_obj;
    return Eigen::Vector2d(panel * panel_size + panel_size / 2.0 + scale * (c.x() - center.x()),
                           panel_size / 2.0 + scale * (c.y() - center.y()));
  };

  RgbImage image =
      BlankImage(panel_size * static_cast<int>(std::max<size_t>(panels.size(), 1)), panel_size);
  // Far points first, so near ones cover them.
  std::vector<size_t> order(cloud.points_obj.size());
  std::iota(order.begin(), order.end(), 0);
  std::vector<double> depth(order.size());
  for (size_t i = 0; i < order.size(); ++i) {
    depth[i] = (R_camera_obj * cloud.points_obj[i].cast<double>()).z();
  }
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return depth[a] > depth[b]; });
  for (size_t p = 0; p < panels.size(); ++p) {
    for (size_t i : order) {
      const Eigen::Vector2d uv = project(cloud.points_obj[i].cast<double>(), static_cast<int>(p));
      const double near = z_hi > z_lo ? (z_hi - depth[i]) / (z_hi - z_lo) : 1.0;
      const uint32_t rgb = Shade(PartColor(cloud.part_labels[i]), 0.55 + 0.45 * near);
      const int u = static_cast<int>(std::lround(uv.x())),
                v = static_cast<int>(std::lround(uv.y()));
      FillRect(&image, u - 1, v - 1, u + 1, v + 1, rgb);
    }
    for (const GraspDrawing& g : panels[p].grasps) {
      const std::vector<Eigen::Vector3d> c = gripper_points(g.T_obj_grasp);
      if (c.size() < 6) continue;
      const Eigen::Vector2d base = project(c[0], static_cast<int>(p));
      const Eigen::Vector2d palm = project(0.5 * (c[2] + c[3]), static_cast<int>(p));
      DrawLine(&image, base.x(), base.y(), palm.x(), palm.y(), g.rgb, 2);
      for (const auto& s : kSegments) {
        const Eigen::Vector2d a = project(c[s[0]], static_cast<int>(p));
        const Eigen::Vector2d b = project(c[s[1]], static_cast<int>(p));
        DrawLine(&image, a.x(), a.y(), b.x(), b.y(), g.rgb, 2);
      }
    }
    DrawText(&image, static_cast<int>(p) * panel_size + 8, 8, panels[p].title, 0x202020, 2);
    if (p > 0)
      FillRect(&image,
               static_cast<int>(p) * panel_size,
               0,
               static_cast<int>(p) * panel_size,
               panel_size - 1,
               0xc0c0c0);
  }
  return image;
}

}  // namespace gf
