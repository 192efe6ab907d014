// Base samplers q0 on an observed cloud (object frame): GPD-style hand search, antipodal pairs
// of the cloud, and uniform poses.
//
// - gpd: GPD's candidate generation (ten Pas et al.) on our gripper model. Surface normals from
//   PCL (NormalEstimation, radius `normal_radius`, facing the cameras); neighbours from PCL's
//   KdTree; at a random point, a local frame from the normals within `frame_radius` (M = Σ n nᵀ:
//   the normal is the eigenvector of the largest eigenvalue, the curvature axis that of the
//   smallest); hands rotated about the curvature axis over `orientations` angles in [−π/2, π/2);
//   finger placement by sliding the hand along the closing axis and pushing it forward from
//   `init_bite` (less on a table, so the fingertips stay above it) in 5 mm steps while the
//   gripper's collision boxes stay free of cloud points and the table; the antipodal check (points
//   near both inner faces whose normals lie within `friction_angle` of the closing axis, at least
//   `min_contact_points` per side) is preferred, GPD's own rule (a free hand with points between
//   the fingers) accepted unless `require_antipodal`.
// - antipodal: a point and its normal; the closing axis is the inward normal, the opposite finger
//   goes to the farthest cloud point within `pair_radius` of that line (closer than the opening)
//   whose normal points out along the axis; a random roll about the axis; collision-free hands.
// - uniform: positions uniform in the cloud's box grown by the gripper's reach, uniform rotations.
// - vae: the 6-DoF GraspNet VAE trained by gf-train --model vae (`vae_model`): attempt i decodes
//   z_i ~ N(0, I) on the cloud (train/grasp_vae_sampler.h); its raw samples, only the scene's rules
//   apply. "auto" (the default) is vae when a VAE model is given, else gpd.
// Every sampler knows the scene when it is given one (refine/sampler_scene.h): normals face the
// cameras, and grasps into the table, from an unobserved side or whose hand strikes the cloud on
// the way in are dropped and counted.
// Sample i depends only on (seed, object id, i): same seed → same grasps for any thread count.
#pragma once

#include "core/gripper.h"
#include "refine/sampler_scene.h"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace gf {

class OptionRegistry;

struct SamplerOptions {
  std::string sampler = "auto";  // auto | vae | gpd | antipodal | uniform; chains in RunRefine
  std::string vae_model;         // gf-train --model vae output (model.pt or its folder)
  int count = 200;               // grasps to return (fewer if the attempts run out)
  int max_attempts_per_grasp = 30;
  // VAE samples drawn per requested grasp. They cost microseconds, but drawing more does not pay:
  // on a table, the rare samples of a flat object that clear it are the model's tail, and with 200
  // the study's robot Base fell from 38.5 % to 31.8 % success (GPD, next in the chain, places those
  // objects better).
  int vae_attempts_per_grasp = 30;
  double normal_radius = 0.02;  // m, PCL normal estimation
  double frame_radius = 0.015;  // m, GPD local frame
  int orientations = 8;         // GPD hand rotations about the curvature axis
  int finger_placements = 10;   // GPD lateral placements
  double init_bite = 0.01;      // m the fingertips reach past the sampled point at first
  // GPD: a hand orientation passing the antipodal test is preferred; without one, the first free
  // hand with points between the fingers is kept (GPD's own candidate rule; counted) unless this
  // is set.
  bool require_antipodal = false;
  double friction_angle = 0.35;  // rad (20°), antipodal test
  // Rendered observations hold ~1000 points (about 1 cm apart on a hammer), so the defaults are
  // looser than GPD's (6 points within 3 mm) and the radii wider than for a dense camera cloud.
  int min_contact_points = 1;       // per finger side
  double contact_band = 0.005;      // m: contact points lie this close to the extreme of their side
  double pair_radius = 0.008;       // m, antipodal sampler: opposite point off the closing line
  double collision_margin = 0.001;  // m
  int threads = 1;
  SceneRuleOptions scene_rules;  // the table and view rules (refine/sampler_scene.h)
  void Check() const;
  void Register(OptionRegistry* registry);
  // The sampler chain with "auto" resolved (vae with a VAE model, else gpd) and repeats dropped.
  std::string Resolved() const;
};

// "gpd,uniform" → {"gpd", "uniform"}: RunRefine asks each sampler in turn for the grasps the ones
// before it did not find (and says so on the console).
std::vector<std::string> SamplerChain(const std::string& text);

// Unit normals of `points` (PCL; radius search), facing the cameras (OrientNormalsToCameras) or,
// without cameras, pointing away from the centroid. A point without enough neighbours gets the
// direction away from the centroid.
std::vector<Eigen::Vector3f> EstimateNormals(const std::vector<Eigen::Vector3f>& points,
                                             double radius,
                                             const std::vector<Eigen::Vector3d>& cameras_obj = {});

// T_obj_grasp samples that pass the scene's rules (refine/sampler_scene.h; an empty scene has
// none). `counts`, when given, is increased by what the attempts found and each rule dropped.
// Throws std::invalid_argument for an empty cloud or an unknown sampler.
std::vector<Eigen::Matrix4d> SampleGrasps(const std::vector<Eigen::Vector3f>& points,
                                          const GripperModel& gripper,
                                          const SamplerOptions& options,
                                          uint64_t seed,
                                          const std::string& object_id,
                                          const SamplerScene& scene = {},
                                          SamplerCounts* counts = nullptr);

// Cloud points inside the gripper's collision boxes (open) at T_obj_grasp, grown by `margin`.
int CountGripperCollisions(const std::vector<Eigen::Vector3f>& points,
                           const GripperModel& gripper,
                           const Eigen::Matrix4d& T_obj_grasp,
                           double margin);

}  // namespace gf
