// Grasp-trial throughput and labels on the demo objects (a box, a cylinder, a mug from
// datasets/procedural.h).
//
// Run:
//   cmake -S . -B build -DCMAKE_BUILD_TYPE=Release && cmake --build build --target
//   gf-bench-grasp-sim build/bin/gf-bench-grasp-sim [--gripper franka_panda] [--seconds 1.0]
//   [--threads 2]
//                                [--sim_* / --decomp_* options of GraspSimOptions / ...; --help]
//
// For each object: its convex decomposition (hull count, time), then a fixed set of centred grasps
// (26 approach directions towards the object's centre x 8 rolls, the TCP 1.5 cm inside the surface
// along the approach), of which the open-gripper-collision-free, non-empty ones (datagen/
// geometric_labels.h) are simulated repeatedly on one GraspSimulator for --seconds. Prints trials/s
// on one core, steps per trial, µs per step, the positive rate and the reasons; then the same
// trials on
// --threads simulators in parallel (one per thread) and whether their labels match the serial run.
#include "core/gripper.h"
#include "core/mesh_query.h"
#include "core/options.h"
#include "datagen/convex_decomposition.h"
#include "datagen/geometric_labels.h"
#include "datagen/grasp_sim.h"
#include "datasets/procedural.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

namespace gf {
namespace {

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Grasp frames whose approach (+z) points at the object's centre from 26 directions, rolled 8 ways,
// with the TCP 1.5 cm inside the surface point where the approach ray enters the object.
std::vector<Eigen::Matrix4d> CentredGrasps(const MeshQuery& query, const GripperModel& gripper) {
  const Eigen::Vector3d centre = 0.5 * (query.properties().bbox_min + query.properties().bbox_max);
  std::vector<Eigen::Matrix4d> grasps;
  for (int i = -1; i <= 1; ++i) {
    for (int j = -1; j <= 1; ++j) {
      for (int k = -1; k <= 1; ++k) {
        if (i == 0 && j == 0 && k == 0) continue;
        const Eigen::Vector3d approach = -Eigen::Vector3d(i, j, k).normalized();
        const auto hit = query.FirstHit(centre - approach, approach);
        if (!hit) continue;
        const Eigen::Vector3d tcp = centre - approach + hit->distance * approach + 0.015 * approach;
        const Eigen::Vector3d helper =
            std::abs(approach.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
        const Eigen::Vector3d x0 = helper.cross(approach).normalized();
        for (int roll = 0; roll < 8; ++roll) {
          const double angle = roll * 3.14159265358979 / 8;
          const Eigen::Vector3d x = Eigen::AngleAxisd(angle, approach) * x0;
          Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
          T.block<3, 1>(0, 0) = x;
          T.block<3, 1>(0, 1) = approach.cross(x);
          T.block<3, 1>(0, 2) = approach;
          T.block<3, 1>(0, 3) = tcp - gripper.tcp_depth * approach;
          grasps.push_back(T);
        }
      }
    }
  }
  return grasps;
}

struct Demo {
  std::string name;
  TriangleMesh mesh;
};

void Bench(const Demo& demo,
           const GripperModel& gripper,
           const GraspSimOptions& sim_options,
           const ConvexDecompositionOptions& decomposition,
           double seconds,
           int threads) {
  const MeshQuery query(demo.mesh);
  double t = Now();
  const std::vector<HullPoints> hulls = DecomposeConvex(demo.mesh, decomposition);
  const double decompose_ms = 1e3 * (Now() - t);
  std::vector<Eigen::Matrix4d> grasps;
  for (const Eigen::Matrix4d& T : CentredGrasps(query, gripper)) {
    if (LabelGeometry(query, gripper, T) == GeometricLabel::kCandidate) grasps.push_back(T);
  }
  if (grasps.empty()) {
    std::printf("%-9s no collision-free centred grasp\n", demo.name.c_str());
    return;
  }

  GraspSimulator sim(gripper, sim_options);
  sim.SetObject(hulls, query.properties());
  std::vector<GraspTrialResult> labels;
  int64_t trials = 0, steps = 0;
  t = Now();
  double elapsed = 0.0;
  while (elapsed < seconds || trials < static_cast<int64_t>(grasps.size())) {
    for (const Eigen::Matrix4d& T : grasps) {
      const GraspTrialResult r = sim.Run(T);
      if (labels.size() < grasps.size()) labels.push_back(r);
      ++trials;
      steps += r.steps;
    }
    elapsed = Now() - t;
  }
  int reasons[5] = {0, 0, 0, 0, 0};
  for (const GraspTrialResult& r : labels) ++reasons[std::min<int>(r.reason, 4)];

  // The same grasps on `threads` simulators at once: wall-clock throughput, and the same labels.
  std::vector<std::vector<GraspTrialResult>> per_thread(threads);
  t = Now();
  {
    std::vector<std::thread> pool;
    for (int k = 0; k < threads; ++k) {
      pool.emplace_back([&, k] {
        GraspSimulator own(gripper, sim_options);
        own.SetObject(hulls, query.properties());
        for (const Eigen::Matrix4d& T : grasps) per_thread[k].push_back(own.Run(T));
      });
    }
    for (std::thread& thread : pool) thread.join();
  }
  const double parallel_s = Now() - t;
  bool same = true;
  for (const auto& results : per_thread) same = same && results == labels;

  // Fidelity: the same labels from a finer simulation (a quarter of the step, 4x the iterations).
  GraspSimOptions fine = sim_options;
  fine.time_step /= 4;
  fine.solver_iterations *= 4;
  GraspSimulator reference(gripper, fine);
  reference.SetObject(hulls, query.properties());
  int agree = 0;
  for (size_t i = 0; i < grasps.size(); ++i)
    agree += reference.Run(grasps[i]).held == labels[i].held;

  std::printf(
      "%-9s %2zu hulls (%5.0f ms) | %3zu grasps | %6.0f trials/s/core | %5.1f steps/trial | %5.1f "
      "us/step | %5.1f %% held (closing %d, shaking %d) | %d threads: %6.0f trials/s, labels %s | "
      "%.0f %% agree with dt/4\n",
      demo.name.c_str(),
      hulls.size(),
      decompose_ms,
      grasps.size(),
      trials / elapsed,
      double(steps) / trials,
      1e6 * elapsed / steps,
      100.0 * reasons[0] / labels.size(),
      reasons[3],
      reasons[4],
      threads,
      threads * grasps.size() / parallel_s,
      same ? "identical" : "DIFFER",
      100.0 * agree / grasps.size());
}

int Main(int argc, char** argv) {
  std::string gripper_name = "franka_panda";
  double seconds = 1.0;
  int threads = 2;
  OptionRegistry registry("gf-bench-grasp-sim", "grasp-trial throughput on the demo objects");
  registry.Add("gripper", &gripper_name, "gripper config name or path");
  registry.Add("seconds", &seconds, "simulated wall time per object, s");
  registry.Add("threads", &threads, "simulators run in parallel for the scaling line");
  GraspSimOptions sim_options;
  ConvexDecompositionOptions decomposition;
  sim_options.Register(&registry);
  decomposition.Register(&registry);
  if (registry.Parse(argc, argv) == OptionRegistry::ParseResult::kHelp) {
    std::printf("%s", registry.Help().c_str());
    return 0;
  }
  sim_options.Check();
  decomposition.Check();
  const GripperModel gripper = LoadGripper(ResolveGripperPath(gripper_name));
  // Seeds chosen once so that every demo object fits the Panda's 8 cm opening somewhere.
  const std::vector<Demo> demos = {
      {"box", GenerateProceduralObject(ObjectCategory::kBox, 1, {}).mesh},  // 4.5 x 13 x 19 cm
      {"cylinder",
       GenerateProceduralObject(ObjectCategory::kCylinder, 3, {}).mesh},  // 4.7 x 9.4 cm
      {"mug", GenerateProceduralObject(ObjectCategory::kMug, 1, {}).mesh},
  };
  std::printf("gripper %s, dt %.4f s, %d solver iterations, shake %.2f + %.2f s, max %d hulls\n",
              gripper.name.c_str(),
              sim_options.time_step,
              sim_options.solver_iterations,
              sim_options.shake_period,
              sim_options.shake_rotation_period,
              decomposition.max_hulls);
  for (const Demo& demo : demos) Bench(demo, gripper, sim_options, decomposition, seconds, threads);
  return 0;
}

}  // namespace
}  // namespace gf

int main(int argc, char** argv) { return gf::Main(argc, argv); }
