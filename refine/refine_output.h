// gf-refine's output files (docs/refine.md, docs/formats.md-style field list there):
// - <out>.h5: the ACRONYM grasp layout (core/grasp_file.h; grasps ranked best first, labels 0 with
//   reason not_simulated, source perturbed) plus a group graspflow/refine/ with
//   classifiers (string, comma-separated), scores N×C and initial_scores N×C (pᵢ after / before,
//   float64), p and initial_p (N, ∏ᵢ pᵢ), initial_index (N, int64).
// - <out>.csv: one line per ranked grasp: rank, initial_index, p, p_<C>..., initial_p,
//   initial_p_<C>..., tx, ty, tz, roll, pitch, yaw, T00..T33 (row-major T_obj_grasp).
// - <out>_base.csv (from a scan): the same lines with the poses T_base_grasp in the robot's base
//   frame; the h5 then also holds graspflow/refine/T_base_obj (4×4).
// - <out>_options.json: the effective options (loadable with --config).
// - <out>_trajectory.csv (--trajectories): step, grasp (initial index), tx, ty, tz, roll, pitch,
// yaw.
// - <out>_trace.csv (--trace): one line per step and grasp — step (-1: before E's projection,
//   0: the flow's start), grasp (initial index), tx … yaw, d, then per classifier C: l_C (logit),
//   w_C (its weight in ∇d = Σ w_C ∇l_C), gt_C = ‖∂l_C/∂t‖ (logit/m) and gr_C = ‖∂l_C/∂rpy‖
//   (logit/rad); weights and norms are empty where no gradient was taken (step -1, the last step).
#pragma once

#include "refine/classifier.h"
#include "refine/refine.h"

#include <string>
#include <vector>

namespace gf {

std::string CsvPath(const std::string& out_h5);
std::string BaseCsvPath(const std::string& out_h5);
std::string TrajectoryPath(const std::string& out_h5);
std::string OptionsPath(const std::string& out_h5);
std::string TracePath(const std::string& out_h5);

void WriteRefinedGrasps(const RefineOptions& options,
                        const RefineSummary& summary,
                        const std::string& object_id);
// trajectory[step][k] for the k-th refined grasp, whose initial index is initial_index[k].
void WriteTrajectoryCsv(const std::string& path,
                        const std::vector<std::vector<Vector6d>>& trajectory,
                        const std::vector<int>& initial_index);
void WriteTraceCsv(const std::string& path,
                   const std::vector<std::string>& classifiers,
                   const RefineTrace& trace);
// The summary line and the best `count` grasps as a table, through the logger.
void LogRefinedGrasps(const RefineSummary& summary, int count);

}  // namespace gf
