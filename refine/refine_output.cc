#include "refine/refine_output.h"

#include "core/file_utils.h"
#include "core/grasp_file.h"
#include "core/hdf5_utils.h"
#include "core/options.h"
#include "core/transform.h"

#include <hdf5.h>

#include <sstream>
#include <stdexcept>

namespace gf {
namespace {

std::string WithoutExtension(const std::string& path) {
  const size_t dot = path.rfind('.');
  const size_t slash = path.rfind('/');
  return dot == std::string::npos || (slash != std::string::npos && dot < slash)
             ? path
             : path.substr(0, dot);
}

void WriteDataset(hid_t group,
                  const std::string& name,
                  hid_t mem_type,
                  hid_t file_type,
                  const std::vector<hsize_t>& shape,
                  const void* data,
                  const std::string& file) {
  const H5Handle space(H5Screate_simple(static_cast<int>(shape.size()), shape.data(), nullptr),
                       H5Sclose);
  const H5Handle dataset(
      H5Dcreate2(
          group, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
      H5Dclose);
  if (!dataset.valid()) throw std::runtime_error(file + ": cannot create graspflow/refine/" + name);
  bool empty = false;
  for (hsize_t extent : shape) empty |= extent == 0;
  if (!empty && H5Dwrite(dataset.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
    throw std::runtime_error(file + ": cannot write graspflow/refine/" + name);
  }
}

void WriteStringDataset(hid_t group,
                        const std::string& name,
                        const std::string& value,
                        const std::string& file) {
  const H5Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  const H5Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  const H5Handle dataset(
      H5Dcreate2(
          group, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
      H5Dclose);
  const char* text = value.c_str();
  if (!dataset.valid() ||
      H5Dwrite(dataset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &text) < 0) {
    throw std::runtime_error(file + ": cannot write graspflow/refine/" + name);
  }
}

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& name : names) out += (out.empty() ? "" : ",") + name;
  return out;
}

}  // namespace

std::string CsvPath(const std::string& out_h5) { return WithoutExtension(out_h5) + ".csv"; }
std::string TrajectoryPath(const std::string& out_h5) {
  return WithoutExtension(out_h5) + "_trajectory.csv";
}
std::string OptionsPath(const std::string& out_h5) {
  return WithoutExtension(out_h5) + "_options.json";
}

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

  AtomicFile file(options.out);
  WriteGraspFile(file.temp_path(), set);
  {
    const H5Handle h5(H5Fopen(file.temp_path().c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
    if (!h5.valid()) throw std::runtime_error(options.out + ": cannot reopen to add the scores");
    const hid_t root = h5.get();
    H5Handle graspflow(H5Gopen2(root, "graspflow", H5P_DEFAULT), H5Gclose);
    if (!graspflow.valid()) {
      graspflow =
          H5Handle(H5Gcreate2(root, "graspflow", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    }
    const H5Handle group(
        H5Gcreate2(graspflow.get(), "refine", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    if (!group.valid()) throw std::runtime_error(options.out + ": cannot create graspflow/refine");
    std::vector<double> scores, initial_scores, p, initial_p;
    std::vector<int64_t> initial_index;
    for (const RefinedGrasp& grasp : summary.ranked) {
      scores.insert(scores.end(), grasp.scores.begin(), grasp.scores.end());
      initial_scores.insert(
          initial_scores.end(), grasp.initial_scores.begin(), grasp.initial_scores.end());
      p.push_back(grasp.p);
      initial_p.push_back(grasp.initial_p);
      initial_index.push_back(grasp.initial_index);
    }
    const hid_t g = group.get();
    WriteStringDataset(g, "classifiers", Join(summary.classifiers), options.out);
    WriteDataset(
        g, "scores", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, {n, c}, scores.data(), options.out);
    WriteDataset(g,
                 "initial_scores",
                 H5T_NATIVE_DOUBLE,
                 H5T_IEEE_F64LE,
                 {n, c},
                 initial_scores.data(),
                 options.out);
    WriteDataset(g, "p", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, {n}, p.data(), options.out);
    WriteDataset(
        g, "initial_p", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, {n}, initial_p.data(), options.out);
    WriteDataset(g,
                 "initial_index",
                 H5T_NATIVE_INT64,
                 H5T_STD_I64LE,
                 {n},
                 initial_index.data(),
                 options.out);
  }
  file.Commit();

  std::ostringstream csv;
  csv.precision(10);
  csv << "rank,initial_index,p";
  for (const std::string& name : summary.classifiers) csv << ",p_" << name;
  csv << ",initial_p";
  for (const std::string& name : summary.classifiers) csv << ",initial_p_" << name;
  csv << ",tx,ty,tz,roll,pitch,yaw";
  for (int k = 0; k < 16; ++k) csv << ",T" << k / 4 << k % 4;
  csv << '\n';
  for (size_t r = 0; r < n; ++r) {
    const RefinedGrasp& grasp = summary.ranked[r];
    csv << r << ',' << grasp.initial_index << ',' << grasp.p;
    for (double s : grasp.scores) csv << ',' << s;
    csv << ',' << grasp.initial_p;
    for (double s : grasp.initial_scores) csv << ',' << s;
    const Vector6d g = GraspCoordinates(grasp.T_obj_grasp);
    for (int k = 0; k < 6; ++k) csv << ',' << g[k];
    for (int k = 0; k < 16; ++k) csv << ',' << grasp.T_obj_grasp(k / 4, k % 4);
    csv << '\n';
  }
  WriteFileAtomically(CsvPath(options.out), csv.str());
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

void PrintRefinedGrasps(const RefineSummary& summary, int count, std::FILE* out) {
  std::fprintf(out,
               "%d initial grasps, %zu refined in %.3f s; mean p %.3f -> %.3f\n",
               summary.initial,
               summary.ranked.size(),
               summary.refine_seconds,
               summary.mean_p_before,
               summary.mean_p_after);
  std::fprintf(out, "%4s %6s %7s", "rank", "init", "p");
  for (const std::string& name : summary.classifiers)
    std::fprintf(out, " %7s", ("p_" + name).c_str());
  std::fprintf(out, " %7s %9s %9s %9s\n", "p_init", "tx", "ty", "tz");
  for (int r = 0; r < count && r < static_cast<int>(summary.ranked.size()); ++r) {
    const RefinedGrasp& g = summary.ranked[r];
    std::fprintf(out, "%4d %6d %7.4f", r, g.initial_index, g.p);
    for (double s : g.scores) std::fprintf(out, " %7.4f", s);
    std::fprintf(out,
                 " %7.4f %9.4f %9.4f %9.4f\n",
                 g.initial_p,
                 g.T_obj_grasp(0, 3),
                 g.T_obj_grasp(1, 3),
                 g.T_obj_grasp(2, 3));
  }
}

}  // namespace gf
