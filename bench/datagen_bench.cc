// Datagen benchmark: prefilter and simulation throughput, label fidelity, memory.
//
//   build/bin/gf-bench-datagen [--objects DIR] [--fidelity_trials 1000] [--threads 2]
//
// Without --objects it generates the demo object set (10 categories × 3) in a temporary folder.
// Prints: prefilter candidates/s/core, simulated trials/s/core (one thread), positives/s of a full
// 2-thread RunDatagen, peak RSS, and label fidelity = agreement of the default simulation settings
// with a high-fidelity reference (time step / 4, 4× solver iterations) on grasps that reach
// physics. Next to it, the ceiling any setting can reach: how often the reference (and the default)
// reproduces its own label when the grasp moves by --jitter (0.1 mm) along its frame's diagonal. A
// label that flips under a 0.1 mm shift is decided by the chaos of stick and slip at the pads, not
// by the step size, so no default agrees with one reference run more often than the reference
// agrees with itself.
#include "core/cli.h"
#include "core/manifest.h"
#include "core/mesh_io.h"
#include "core/mesh_query.h"
#include "core/options.h"
#include "core/transform.h"
#include "datagen/candidates.h"
#include "datagen/convex_decomposition.h"
#include "datagen/datagen.h"
#include "datagen/geometric_labels.h"
#include "datagen/grasp_sim.h"
#include "datasets/object_set.h"

#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

namespace gf {
namespace {

struct BenchOptions {
  std::string objects_dir;  // empty: generate the demo set
  int fidelity_trials = 1000;
  int threads = 2;
  uint64_t seed = 1;
  double jitter = 1e-4;  // m
  void Register(OptionRegistry* r) {
    r->Add("jitter",
           &jitter,
           "pose shift (m) of the reproducibility check: the reference against itself");
    r->Add("objects", &objects_dir, "object set folder (empty: generate the demo set)");
    r->Add(
        "fidelity_trials", &fidelity_trials, "grasps reaching physics compared with the reference");
    r->Add("threads", &threads, "threads of the full-run part");
    r->Add("seed", &seed, "candidate seed");
  }
};

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double PeakRssMiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;
}

int Run(const BenchOptions& options) {
  std::string objects = options.objects_dir;
  const std::string scratch = std::filesystem::temp_directory_path() / "gf-bench-datagen";
  if (objects.empty()) {
    objects = scratch + "/objects";
    std::filesystem::remove_all(scratch);
    GenerateObjectsOptions generate;
    generate.output_dir = objects;
    generate.objects_per_category = 3;
    RunGenerateObjects(generate);
  }
  const ObjectManifest manifest = ReadManifest(objects + "/manifest.json");
  const GripperModel gripper = LoadGripper(ResolveGripperPath("franka_panda"));
  CandidateOptions candidate_options;  // the defaults: 2000 antipodal, 500 random, 50 far
  GraspSimOptions fast;
  GraspSimOptions reference = fast;
  reference.time_step = fast.time_step / 4;
  reference.solver_iterations = fast.solver_iterations * 4;
  ConvexDecompositionOptions decomposition;

  int64_t prefiltered = 0, survivors = 0, trials = 0, agree = 0, compared = 0, positives = 0;
  int64_t reference_repeats = 0, default_repeats = 0;
  const Eigen::Matrix4d T_grasp_shifted = MakeTransform(
      Eigen::Matrix3d::Identity(), Eigen::Vector3d::Constant(options.jitter / std::sqrt(3.0)));
  int64_t steps = 0;
  double prefilter_seconds = 0, sim_seconds = 0, decompose_seconds = 0;
  const int per_object_fidelity =
      (options.fidelity_trials + static_cast<int>(manifest.objects.size()) - 1) /
      static_cast<int>(manifest.objects.size());
  for (const ObjectRecord& record : manifest.objects) {
    const TriangleMesh mesh = ReadObjectPly(objects + "/" + record.mesh);
    const MeshQuery query(mesh);
    const CandidateSampler sampler(query, gripper, candidate_options, options.seed, record.id);
    double t = Now();
    const std::vector<HullPoints> hulls = DecomposeConvex(mesh, decomposition);
    decompose_seconds += Now() - t;
    GraspSimulator sim(gripper, fast);
    sim.SetObject(hulls, query.properties(), record.mass, record.friction);
    GraspSimulator ref(gripper, reference);
    ref.SetObject(hulls, query.properties(), record.mass, record.friction);
    int object_compared = 0;
    for (int64_t i = 0; i < sampler.size(); ++i) {
      const GraspCandidate c = sampler.Get(i);
      t = Now();
      const GeometricLabel label = LabelGeometry(query, gripper, c.T_obj_grasp);
      prefilter_seconds += Now() - t;
      ++prefiltered;
      if (label != GeometricLabel::kCandidate) continue;
      ++survivors;
      t = Now();
      const GraspTrialResult result = sim.Run(c.T_obj_grasp);
      sim_seconds += Now() - t;
      ++trials;
      steps += result.steps;
      positives += result.held;
      if (object_compared < per_object_fidelity) {
        const bool reference_held = ref.Run(c.T_obj_grasp).held;
        const Eigen::Matrix4d T_obj_shifted = c.T_obj_grasp * T_grasp_shifted;
        agree += reference_held == result.held;
        reference_repeats += ref.Run(T_obj_shifted).held == reference_held;
        default_repeats += sim.Run(T_obj_shifted).held == result.held;
        ++compared;
        ++object_compared;
      }
    }
  }
  std::printf("objects: %zu from %s\n", manifest.objects.size(), objects.c_str());
  std::printf("convex decomposition: %.1f ms/object\n",
              1000 * decompose_seconds / manifest.objects.size());
  std::printf("prefilter: %lld candidates, %.0f candidates/s/core, %.1f %% reach physics\n",
              static_cast<long long>(prefiltered),
              prefiltered / prefilter_seconds,
              100.0 * survivors / prefiltered);
  std::printf(
      "simulation: %lld trials, %.0f trials/s/core, %.0f steps/trial, %.1f us/step, %.1f %% held\n",
      static_cast<long long>(trials),
      trials / sim_seconds,
      double(steps) / trials,
      1e6 * sim_seconds / steps,
      100.0 * positives / trials);
  std::printf("fidelity vs dt/4, 4x iterations: %.1f %% agreement on %lld trials\n",
              100.0 * agree / compared,
              static_cast<long long>(compared));
  std::printf(
      "reproducibility under a %.2f mm pose shift: reference %.1f %%, default %.1f %% (the ceiling "
      "of the fidelity)\n",
      1000 * options.jitter,
      100.0 * reference_repeats / compared,
      100.0 * default_repeats / compared);

  DatagenOptions run;
  run.objects_dir = objects;
  run.output_dir = scratch + "/grasps";
  std::filesystem::remove_all(run.output_dir);
  run.threads = options.threads;
  run.progress = false;
  run.seed = options.seed;
  const double t = Now();
  const DatagenSummary summary = RunDatagen(run);
  const double seconds = Now() - t;
  std::printf(
      "full run (%d threads): %lld candidates, %lld simulated, %lld positive in %.1f s: %.0f "
      "positives/s, "
      "%.0f candidates/s\n",
      options.threads,
      static_cast<long long>(summary.candidates),
      static_cast<long long>(summary.simulated),
      static_cast<long long>(summary.positives()),
      seconds,
      summary.positives() / seconds,
      summary.candidates / seconds);
  std::printf("peak RSS: %.0f MiB\n", PeakRssMiB());
  return 0;
}

}  // namespace
}  // namespace gf

int main(int argc, char** argv) {
  gf::BenchOptions options;
  return gf::RunCommandLine(
      "gf-bench-datagen",
      "Datagen throughput, fidelity and memory.",
      argc,
      argv,
      1,
      [&](gf::OptionRegistry* r) { options.Register(r); },
      [&] { return gf::Run(options); });
}
