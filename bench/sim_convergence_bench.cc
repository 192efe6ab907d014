// Does the grasp label converge as the simulation gets finer? Labels the same grasps with several
// simulation settings (time step dt/f, solver iterations) and prints the agreement of every pair
// and each setting's trial rate on one core.
//
//   build/bin/gf-bench-sim-convergence [--objects DIR] [--trials 600]
//       [--divisors 1,2,4,8 --iterations 20,40,80,160]
//
// The defaults are dt/f with f× iterations for f = 1, 2, 4, 8. If labels converged, agreement with
// the finest setting would rise towards 100 % as f grows; where it stays flat, the label of those
// grasps is decided by chaotic contact events rather than by the step size, and no step size
// reproduces a finer reference. Without --objects it generates the demo object set.
#include "core/cli.h"
#include "core/errors.h"
#include "core/manifest.h"
#include "core/mesh_io.h"
#include "core/mesh_query.h"
#include "core/transform.h"
#include "datagen/candidates.h"
#include "datagen/convex_decomposition.h"
#include "datagen/geometric_labels.h"
#include "datagen/grasp_sim.h"
#include "datasets/object_set.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

namespace gf {
namespace {

struct BenchOptions {
  std::string objects_dir;
  int trials = 600;
  uint64_t seed = 1;
  std::vector<std::string> divisors = {"1", "2", "4", "8"};
  std::vector<std::string> iterations = {"20", "40", "80", "160"};
  std::string csv_path;
  GraspSimOptions sim;  // the base settings, each divided by a divisor
  double pose_jitter = 0.0;
  void Register(OptionRegistry* r) {
    sim.Register(r);
    r->Add("pose_jitter",
           &pose_jitter,
           "shift every grasp by this distance (m) along its frame's (1,1,1) diagonal, to measure "
           "how much a label depends on the exact pose (compare the --csv of two runs)");
    r->Add("csv", &csv_path, "also write every trial of every setting to this CSV file");
    r->Add("divisors", &divisors, "time-step divisors f of the settings (dt/f)");
    r->Add("iterations", &iterations, "solver iterations of the settings, one per divisor");
    r->Add("objects", &objects_dir, "object set folder (empty: generate the demo set)");
    r->Add("trials", &trials, "grasps reaching physics, spread over the objects");
    r->Add("seed", &seed, "candidate seed");
  }
};

int Run(const BenchOptions& options) {
  std::string objects = options.objects_dir;
  if (objects.empty()) {
    objects = std::filesystem::temp_directory_path() / "gf-bench-sim-convergence/objects";
    std::filesystem::remove_all(objects);
    GenerateObjectsOptions generate;
    generate.output_dir = objects;
    RunGenerateObjects(generate);
  }
  const ObjectManifest manifest = ReadManifest(objects + "/manifest.json");
  const GripperModel gripper = LoadGripper(ResolveGripperPath("franka_panda"));
  if (options.divisors.size() != options.iterations.size() || options.divisors.empty()) {
    throw OptionError("option 'iterations': expected one entry per divisor");
  }
  const size_t m = options.divisors.size();
  std::vector<GraspSimOptions> sims(m, options.sim);
  for (size_t k = 0; k < m; ++k) {
    sims[k].time_step /= std::stod(options.divisors[k]);
    sims[k].solver_iterations = std::stoi(options.iterations[k]);
    sims[k].Check();
  }
  const int per_object = (options.trials + static_cast<int>(manifest.objects.size()) - 1) /
                         static_cast<int>(manifest.objects.size());
  std::vector<std::vector<int64_t>> agree(m, std::vector<int64_t>(m, 0));
  std::vector<int64_t> held(m, 0);
  std::vector<double> seconds(m, 0.0);
  int64_t compared = 0;
  const Eigen::Matrix4d T_grasp_shifted = MakeTransform(
      Eigen::Matrix3d::Identity(), Eigen::Vector3d::Constant(options.pose_jitter / std::sqrt(3.0)));
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> csv(nullptr, &std::fclose);
  if (!options.csv_path.empty()) {
    csv.reset(std::fopen(options.csv_path.c_str(), "w"));
    if (!csv) throw InputError(options.csv_path + ": cannot open for writing");
    std::fprintf(csv.get(),
                 "object,candidate,setting,held,reason,closing_linear,closing_angular,"
                 "shaking_linear,shaking_angular,final_width,contact_count,steps\n");
  }
  for (const ObjectRecord& record : manifest.objects) {
    const TriangleMesh mesh = ReadObjectPly(objects + "/" + record.mesh);
    const MeshQuery query(mesh);
    const CandidateSampler sampler(query, gripper, CandidateOptions{}, options.seed, record.id);
    const std::vector<HullPoints> hulls = DecomposeConvex(mesh, ConvexDecompositionOptions{});
    std::vector<std::unique_ptr<GraspSimulator>> simulators;
    for (const GraspSimOptions& s : sims) {
      simulators.push_back(std::make_unique<GraspSimulator>(gripper, s));
      simulators.back()->SetObject(hulls, query.properties(), record.mass, record.friction);
    }
    int done = 0;
    for (int64_t i = 0; i < sampler.size() && done < per_object; ++i) {
      const GraspCandidate c = sampler.Get(i);
      if (LabelGeometry(query, gripper, c.T_obj_grasp) != GeometricLabel::kCandidate) continue;
      const Eigen::Matrix4d T_obj_grasp = c.T_obj_grasp * T_grasp_shifted;
      std::vector<bool> labels(m);
      for (size_t k = 0; k < m; ++k) {
        const auto t0 = std::chrono::steady_clock::now();
        const GraspTrialResult r = simulators[k]->Run(T_obj_grasp);
        seconds[k] += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        labels[k] = r.held;
        if (csv) {
          std::fprintf(csv.get(),
                       "%s,%lld,%zu,%d,%d,%.6g,%.6g,%.6g,%.6g,%.6g,%d,%d\n",
                       record.id.c_str(),
                       static_cast<long long>(i),
                       k,
                       r.held ? 1 : 0,
                       r.reason,
                       r.closing_linear,
                       r.closing_angular,
                       r.shaking_linear,
                       r.shaking_angular,
                       r.final_width,
                       r.contact_count,
                       r.steps);
        }
      }
      for (size_t a = 0; a < m; ++a) {
        held[a] += labels[a];
        for (size_t b = 0; b < m; ++b) agree[a][b] += labels[a] == labels[b];
      }
      ++compared, ++done;
    }
  }
  std::printf("label agreement over %lld grasps reaching physics (%zu objects)\n",
              static_cast<long long>(compared),
              manifest.objects.size());
  std::printf("  %-16s", "dt/f : iters");
  for (size_t b = 0; b < m; ++b) std::printf("  %8zu", b);
  std::printf("     held  trials/s\n");
  for (size_t a = 0; a < m; ++a) {
    const std::string name = "dt/" + options.divisors[a] + " : " + options.iterations[a];
    std::printf("  %zu %-14s", a, name.c_str());
    for (size_t b = 0; b < m; ++b) std::printf("  %7.1f%%", 100.0 * agree[a][b] / compared);
    std::printf("  %6.1f%%  %8.0f\n", 100.0 * held[a] / compared, compared / seconds[a]);
  }
  return 0;
}

}  // namespace
}  // namespace gf

int main(int argc, char** argv) {
  gf::BenchOptions options;
  return gf::RunCommandLine(
      "gf-bench-sim-convergence",
      "Label agreement between simulation settings (time step, solver iterations).",
      argc,
      argv,
      1,
      [&](gf::OptionRegistry* r) { options.Register(r); },
      [&] { return Run(options); });
}
