// Pictures of grasps on an observed cloud, for the report: the cloud seen along its first camera
// view (orthographic, points coloured by part and shaded by depth, far points drawn first) with
// each grasp drawn as the gripper's collision boxes at full opening — translucent, shaded by depth
// and outlined, drawn far to near together with the points — its rank and score beside it, and the
// ranks with their labels (score, verdict) listed in the panel's lower left. Drawn with OpenCV
// through core/png_plot.
#pragma once

#include "core/gripper.h"
#include "core/observation_file.h"
#include "core/png_plot.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace gf {

struct GraspDrawing {
  Eigen::Matrix4d T_obj_grasp;
  uint32_t rgb = 0xd62728;
  double score = -1.0;  // ∏pᵢ, drawn beside the gripper after its rank (< 0: rank only)
  std::string label;    // listed after the grasp's rank ("" : not listed), e.g. "p 0.83  held"
};

struct GraspPanel {
  std::string title;
  std::vector<GraspDrawing> grasps;
};

// One panel per entry, side by side, each `panel_size` pixels square, sharing one view and scale
// so the panels compare directly.
RgbImage RenderGraspPanels(const ObservedCloud& cloud,
                           const GripperModel& gripper,
                           const std::vector<GraspPanel>& panels,
                           int panel_size = 400);

}  // namespace gf
