#include "evaluate/grasp_render.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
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

// The convex hull of points in the image plane (Andrew's monotone chain), counter-clockwise.
std::vector<std::pair<double, double>> ConvexHull(std::vector<std::pair<double, double>> points) {
  std::sort(points.begin(), points.end());
  if (points.size() < 3) return points;
  const auto cross = [](const auto& o, const auto& a, const auto& b) {
    return (a.first - o.first) * (b.second - o.second) -
           (a.second - o.second) * (b.first - o.first);
  };
  std::vector<std::pair<double, double>> hull(2 * points.size());
  size_t k = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  for (size_t i = points.size() - 1, lower = k + 1; i > 0; --i) {
    while (k >= lower && cross(hull[k - 2], hull[k - 1], points[i - 1]) <= 0) --k;
    hull[k++] = points[i - 1];
  }
  hull.resize(k - 1);
  return hull;
}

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
  const std::vector<OrientedBox> boxes = gripper.CollisionBoxes(gripper.max_opening);
  const auto gripper_points = [&](const Eigen::Matrix4d& T) {
    std::vector<Eigen::Vector3d> points;
    for (const OrientedBox& box : boxes) {
      for (const Eigen::Vector3d& c : box.Corners()) {
        points.push_back((T * c.homogeneous()).head<3>());
      }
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
    // Every box of every gripper of the panel, with its depth: boxes and points are drawn far to
    // near together, so the cloud hides what is behind it and a near gripper lies over the cloud.
    struct BoxShape {
      double depth;
      std::vector<std::pair<double, double>> outline;
      uint32_t rgb;
    };
    std::vector<BoxShape> shapes;
    for (const GraspDrawing& g : panels[p].grasps) {
      const std::vector<Eigen::Vector3d> corners = gripper_points(g.T_obj_grasp);
      for (size_t b = 0; b < boxes.size(); ++b) {
        std::vector<std::pair<double, double>> projected;
        double depth_sum = 0.0;
        for (size_t k = 8 * b; k < 8 * b + 8; ++k) {
          const Eigen::Vector2d uv = project(corners[k], static_cast<int>(p));
          projected.emplace_back(uv.x(), uv.y());
          depth_sum += (R_camera_obj * corners[k]).z();
        }
        const double box_depth = depth_sum / 8.0;
        const double near =
            z_hi > z_lo ? std::clamp((z_hi - box_depth) / (z_hi - z_lo), 0.0, 1.0) : 1.0;
        shapes.push_back({box_depth, ConvexHull(projected), Shade(g.rgb, 0.7 + 0.3 * near)});
      }
    }
    std::stable_sort(shapes.begin(), shapes.end(), [](const BoxShape& a, const BoxShape& b) {
      return a.depth > b.depth;
    });
    size_t next_shape = 0;
    const auto draw_shapes_behind = [&](double depth_limit) {
      for (; next_shape < shapes.size() && shapes[next_shape].depth > depth_limit; ++next_shape) {
        const BoxShape& shape = shapes[next_shape];
        FillPolygon(&image, shape.outline, shape.rgb, 0.3, Shade(shape.rgb, 0.5));
      }
    };
    for (size_t i : order) {
      draw_shapes_behind(depth[i]);
      const Eigen::Vector2d uv = project(cloud.points_obj[i].cast<double>(), static_cast<int>(p));
      const double near = z_hi > z_lo ? (z_hi - depth[i]) / (z_hi - z_lo) : 1.0;
      const uint32_t rgb = Shade(PartColor(cloud.part_labels[i]), 0.55 + 0.45 * near);
      const int u = static_cast<int>(std::lround(uv.x())),
                v = static_cast<int>(std::lround(uv.y()));
      FillRect(&image, u - 1, v - 1, u + 1, v + 1, rgb);
    }
    draw_shapes_behind(-1e300);
    // The rank beside each gripper's palm; rank, score and verdict listed in the lower left.
    const int left = static_cast<int>(p) * panel_size;
    int list_y = panel_size - 8 - 16 * static_cast<int>(panels[p].grasps.size());
    for (size_t k = 0; k < panels[p].grasps.size(); ++k) {
      const GraspDrawing& g = panels[p].grasps[k];
      const std::string rank = std::to_string(k + 1);
      char beside[32];
      std::snprintf(beside, sizeof(beside), "%s %.2f", rank.c_str(), g.score);
      const Eigen::Vector2d palm =
          project(g.T_obj_grasp.topRightCorner<3, 1>(), static_cast<int>(p));
      const std::string text = g.score >= 0.0 ? beside : rank;
      const int x = std::clamp(
          static_cast<int>(palm.x()) - 4, left + 2, left + panel_size - TextWidth(text) - 2);
      const int y = std::clamp(static_cast<int>(palm.y()) - 6, 30, panel_size - 14);
      DrawText(&image, x, y, text, Shade(g.rgb, 0.5));
      if (g.label.empty()) continue;
      FillRect(&image, left + 8, list_y + 2, left + 16, list_y + 10, g.rgb);
      DrawText(&image, left + 22, list_y, rank + "  " + g.label, 0x202020);
      list_y += 16;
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
