// Does the grasp label converge as the simulation gets finer? Labels the same grasps at time step
// dt/f and f× solver iterations for f = 1, 2, 4, 8 and prints the agreement of every pair.
//
//   build/bin/gf-bench-sim-convergence [--objects DIR] [--trials 600]
//
// If labels converged, agreement with f = 8 would rise towards 100 % as f grows; where it stays
// flat, the label of those grasps is decided by chaotic contact events, not by the step size, and
// no step size reproduces a finer reference. Without --objects it generates the demo object set.
#include "core/cli.h"
#include "core/mesh_io.h"
#include "core/mesh_query.h"
#include "datagen/candidates.h"
#include "datagen/convex_decomposition.h"
#include "datagen/geometric_labels.h"
#include "datagen/grasp_sim.h"
#include "datasets/manifest.h"
#include "datasets/object_set.h"

#include <cstdio>
#include <filesystem>

namespace gf {
namespace {

struct BenchOptions {
  std::string objects_dir;
  int trials = 600;
  uint64_t seed = 1;
  void Register(OptionRegistry* r) {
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
  const int factors[4] = {1, 2, 4, 8};
  std::vector<GraspSimOptions> sims(4);
  for (int k = 0; k < 4; ++k) {
    sims[k].time_step /= factors[k];
    sims[k].solver_iterations *= factors[k];
  }
  const int per_object = (options.trials + static_cast<int>(manifest.objects.size()) - 1) /
                         static_cast<int>(manifest.objects.size());
  int64_t agree[4][4] = {}, held[4] = {}, compared = 0;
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
      bool labels[4];
      for (int k = 0; k < 4; ++k) labels[k] = simulators[k]->Run(c.T_obj_grasp).held;
      for (int a = 0; a < 4; ++a) {
        held[a] += labels[a];
        for (int b = 0; b < 4; ++b) agree[a][b] += labels[a] == labels[b];
      }
      ++compared, ++done;
    }
  }
  std::printf("label agreement over %lld grasps reaching physics (%zu objects)\n",
              static_cast<long long>(compared),
              manifest.objects.size());
  std::printf("  %-18s", "dt/f, f x iters");
  for (int f : factors) std::printf("   f=%d ", f);
  std::printf("  held\n");
  for (int a = 0; a < 4; ++a) {
    std::printf("  f=%-16d", factors[a]);
    for (int b = 0; b < 4; ++b) std::printf(" %5.1f%%", 100.0 * agree[a][b] / compared);
    std::printf(" %5.1f%%\n", 100.0 * held[a] / compared);
  }
  return 0;
}

}  // namespace
}  // namespace gf

int main(int argc, char** argv) {
  gf::BenchOptions options;
  return gf::RunCommandLine(
      "gf-bench-sim-convergence",
      "Label agreement between simulation step sizes dt/f (f = 1, 2, 4, 8).",
      argc,
      argv,
      1,
      [&](gf::OptionRegistry* r) { options.Register(r); },
      [&] { return Run(options); });
}
