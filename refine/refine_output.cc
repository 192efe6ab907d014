#include "refine/refine_output.h"

#include "core/file_utils.h"
#include "core/grasp_file.h"
#include "core/options.h"
#include "core/transform.h"

#include <spdlog/spdlog.h>

#include <sstream>

namespace gf {
namespace {

std::string WithoutExtension(const std::string& path) {
  const size_t dot = path.rfind('.');
  const size_t slash = path.rfind('/');
  return dot == std::string::npos || (slash != std::string::npos && dot < slash)
             ? path
             : path.substr(0, dot);
}

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& name : names) out += (out.empty() ? "" : ",") + name;
  return out;
}

}  // namespace

std::string CsvPath(const std::string& out_h5) { return WithoutExtension(out_h5) + ".csv"; }
std::string BaseCsvPath(const std::string& out_h5) {
  return WithoutExtension(out_h5) + "_base.csv";
}
std::string TrajectoryPath(const std::string& out_h5) {
  return WithoutExtension(out_h5) + "_trajectory.csv";
}

std::string TracePath(const std::string& out_h5) { return WithoutExtension(out_h5) + "_trace.csv"; }
std::string OptionsPath(const std::string& out_h5) {
  return WithoutExtension(out_h5) + "_options.json";
}

namespace {

// One line per ranked grasp, its pose T_frame_grasp = T_frame_obj · T_obj_grasp.
std::string GraspCsv(const RefineSummary& summary, const Eigen::Matrix4d& T_frame_obj) {
  std::ostringstream csv;
  csv.precision(10);
  csv << "rank,initial_index,p";
  for (const std::string& name : summary.classifiers) csv << ",p_" << name;
  csv << ",initial_p";
  for (const std::string& name : summary.classifiers) csv << ",initial_p_" << name;
  csv << ",tx,ty,tz,roll,pitch,yaw";
  for (int k = 0; k < 16; ++k) csv << ",T" << k / 4 << k % 4;
  csv << '\n';
  for (size_t r = 0; r < summary.ranked.size(); ++r) {
    const RefinedGrasp& grasp = summary.ranked[r];
    csv << r << ',' << grasp.initial_index << ',' << grasp.p;
    for (double s : grasp.scores) csv << ',' << s;
    csv << ',' << grasp.initial_p;
    for (double s : grasp.initial_scores) csv << ',' << s;
    const Eigen::Matrix4d T = T_frame_obj * grasp.T_obj_grasp;
    const Vector6d g = GraspCoordinates(T);
    for (int k = 0; k < 6; ++k) csv << ',' << g[k];
    for (int k = 0; k < 16; ++k) csv << ',' << T(k / 4, k % 4);
    csv << '\n';
  }
  return csv.str();
}

}  // namespace

void WriteRefinedGrasps(const RefineOptions& options,
                        const RefineSummary& summary,
                        const std::string& object_id) {
  const size_t n = summary.ranked.size();
  const size_t c = summary.classifiers.size();
  const std::string options_json = OptionsToJson(options);
  GraspSet set;
  set.object.file = object_id;
  set.gripper_configuration = {};
  for (const RefinedGrasp& grasp : summary.ranked) {
    set.T_obj_grasp.push_back(grasp.T_obj_grasp);
    set.object_in_gripper.push_back(0);
    set.reason.push_back(static_cast<uint8_t>(GraspReason::kNotSimulated));
    set.source.push_back(static_cast<uint8_t>(GraspSource::kPerturbed));
    set.candidate_index.push_back(grasp.initial_index);
  }
  set.options_json = options_json;
  set.seed = options.flow.seed;
  set.producer = "gf-refine 0.1.0";

  // The scores go beside the grasps, in the same file (docs/formats.md, graspflow/refine/).
  ExtraDatasets scores;
  scores.groups = {"graspflow/refine"};
  const std::string g = "graspflow/refine/";
  scores.strings = {{g + "classifiers", Join(summary.classifiers)}};
  std::vector<double> p, initial_p, per_classifier, initial_per_classifier;
  std::vector<int64_t> initial_index;
  for (const RefinedGrasp& grasp : summary.ranked) {
    per_classifier.insert(per_classifier.end(), grasp.scores.begin(), grasp.scores.end());
    initial_per_classifier.insert(
        initial_per_classifier.end(), grasp.initial_scores.begin(), grasp.initial_scores.end());
    p.push_back(grasp.p);
    initial_p.push_back(grasp.initial_p);
    initial_index.push_back(grasp.initial_index);
  }
  scores.doubles = {{g + "scores", {n, c}, per_classifier},
                    {g + "initial_scores", {n, c}, initial_per_classifier},
                    {g + "p", {n}, p},
                    {g + "initial_p", {n}, initial_p}};
  scores.integers = {{g + "initial_index", initial_index}};
  if (summary.T_base_obj) {
    std::vector<double> T(16);
    for (int k = 0; k < 16; ++k) T[k] = (*summary.T_base_obj)(k / 4, k % 4);
    scores.doubles.push_back({g + "T_base_obj", {4, 4}, T});
  }
  WriteGraspFile(options.out, set, scores);

  WriteFileAtomically(CsvPath(options.out), GraspCsv(summary, Eigen::Matrix4d::Identity()));
  if (summary.T_base_obj) {
    WriteFileAtomically(BaseCsvPath(options.out), GraspCsv(summary, *summary.T_base_obj));
  }
  WriteFileAtomically(OptionsPath(options.out), options_json + "\n");
}

void WriteTrajectoryCsv(const std::string& path,
                        const std::vector<std::vector<Vector6d>>& trajectory,
                        const std::vector<int>& initial_index) {
  std::ostringstream csv;
  csv.precision(10);
  csv << "step,grasp,tx,ty,tz,roll,pitch,yaw\n";
  for (size_t step = 0; step < trajectory.size(); ++step) {
    for (size_t k = 0; k < trajectory[step].size(); ++k) {
      csv << step << ',' << initial_index[k];
      for (int j = 0; j < 6; ++j) csv << ',' << trajectory[step][k][j];
      csv << '\n';
    }
  }
  WriteFileAtomically(path, csv.str());
}

void WriteTraceCsv(const std::string& path,
                   const std::vector<std::string>& classifiers,
                   const RefineTrace& trace) {
  std::ostringstream csv;
  csv.precision(10);
  csv << "step,grasp,tx,ty,tz,roll,pitch,yaw,d";
  for (const std::string& c : classifiers)
    csv << ",l_" << c << ",w_" << c << ",gt_" << c << ",gr_" << c;
  csv << '\n';
  const auto line = [&](int step, size_t k, const Vector6d& g, const ScoreBatch& scores) {
    const Combined combined = Combine(scores, k);
    csv << step << ',' << trace.initial_index[k];
    for (int j = 0; j < 6; ++j) csv << ',' << g[j];
    csv << ',' << combined.d;
    for (size_t c = 0; c < scores.logits.size(); ++c) {
      csv << ',' << scores.logits[c][k];
      if (scores.gradients.empty()) {
        csv << ",,,";
      } else {
        const Vector6d& grad = scores.gradients[c][k];
        csv << ',' << combined.weights[c] << ',' << grad.head<3>().norm() << ','
            << grad.tail<3>().norm();
      }
    }
    csv << '\n';
  };
  for (size_t k = 0; k < trace.before_projection.size(); ++k) {
    line(-1, k, trace.before_projection[k], trace.before_projection_scores);
  }
  // The scores end-aligned with the poses: MH records only its final scores.
  const size_t skipped = trace.grasps.size() - std::min(trace.grasps.size(), trace.steps.size());
  for (size_t step = skipped; step < trace.grasps.size(); ++step) {
    for (size_t k = 0; k < trace.grasps[step].size(); ++k) {
      line(static_cast<int>(step), k, trace.grasps[step][k], trace.steps[step - skipped]);
    }
  }
  WriteFileAtomically(path, csv.str());
}

void LogRefinedGrasps(const RefineSummary& summary, int count) {
  spdlog::info("{} initial grasps, {} refined in {:.3f} s; mean p {:.3f} -> {:.3f}",
               summary.initial,
               summary.ranked.size(),
               summary.refine_seconds,
               summary.mean_p_before,
               summary.mean_p_after);
  std::string header = fmt::format("{:>4} {:>6} {:>7}", "rank", "init", "p");
  for (const std::string& name : summary.classifiers) header += fmt::format(" {:>7}", "p_" + name);
  spdlog::info("{} {:>7} {:>9} {:>9} {:>9}", header, "p_init", "tx", "ty", "tz");
  for (int r = 0; r < count && r < static_cast<int>(summary.ranked.size()); ++r) {
    const RefinedGrasp& g = summary.ranked[r];
    std::string line = fmt::format("{:4d} {:6d} {:7.4f}", r, g.initial_index, g.p);
    for (double s : g.scores) line += fmt::format(" {:7.4f}", s);
    spdlog::info("{} {:7.4f} {:9.4f} {:9.4f} {:9.4f}",
                 line,
                 g.initial_p,
                 g.T_obj_grasp(0, 3),
                 g.T_obj_grasp(1, 3),
                 g.T_obj_grasp(2, 3));
  }
}

}  // namespace gf
