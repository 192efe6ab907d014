// gf-bench-refine: GraspFlow speed on CPU (grasp-steps per second for S, S+E, S+E+H), the time of
// the paper's real-robot setting (200 sampled, top 10 refined, 50 steps), and the gradient scales
// behind the default step sizes. S needs a gf-train model (--model); without one the S rows are
// skipped and the E/H rows are printed.
#include "core/cli.h"
#include "core/gripper.h"
#include "core/options.h"
#include "refine/cloud_input.h"
#include "refine/execution_classifier.h"
#include "refine/flow.h"
#include "refine/handover_classifier.h"
#include "refine/refine.h"
#include "refine/samplers.h"
#include "refine/stability_classifier.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace gf {
namespace {

struct BenchOptions {
  std::string cloud;
  std::string model;
  int batch = 10;
  int steps = 50;
  int threads = 0;
  std::string sampler = "gpd";
  void Register(OptionRegistry* r) {
    r->Add("cloud", &cloud, "observation .h5 (or .pcd/.ply) to refine on");
    r->Add("model", &model, "gf-train model for S (optional)");
    r->Add("batch", &batch, "grasps refined together in the speed rows");
    r->Add("steps", &steps, "flow steps in the speed rows");
    r->Add("threads", &threads, "threads (0: all cores)");
    r->Add("sampler", &sampler, "base sampler");
  }
};

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

int Run(const BenchOptions& options) {
  CheckOption(!options.cloud.empty(), "cloud", "an observation file");
  const GripperModel gripper = LoadGripper(ResolveGripperPath("franka_panda"));
  const ObjectCloud cloud = LoadObjectCloud(options.cloud, 0);
  std::unique_ptr<GraspClassifier> s, s_autograd, e, h;
  if (!options.model.empty()) {
    s = std::make_unique<StabilityClassifier>(options.model, gripper.name, cloud.points);
    StabilityOptions autograd;
    autograd.gradient = "autograd";
    s_autograd =
        std::make_unique<StabilityClassifier>(options.model, gripper.name, cloud.points, autograd);
  }
  Scene scene = LoadScene(ResolveScenePath("panda_table"));
  PlaceOnTable(cloud.points, &scene);
  ExecutionOptions execution;
  execution.threads = options.threads;
  e = std::make_unique<ExecutionClassifier>(scene, gripper, execution);
  HandoverOptions handover;
  std::string part = handover.PartFor(CategoryFromObjectId(cloud.object_id));
  if (part.empty() && !cloud.part_names.empty()) part = cloud.part_names.back();
  if (cloud.HasLabels() && !part.empty()) {
    h = std::make_unique<HandoverClassifier>(
        cloud.points, cloud.labels, cloud.part_names, part, gripper.tcp_depth, handover);
  }
  SamplerOptions sampler;
  sampler.sampler = options.sampler;
  sampler.count = 200;
  sampler.threads = options.threads;
  auto start = std::chrono::steady_clock::now();
  const std::vector<Eigen::Matrix4d> sampled =
      SampleGrasps(cloud.points, gripper, sampler, 0, cloud.object_id);
  const double sample_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::vector<Vector6d> grasps;
  for (const Eigen::Matrix4d& T : sampled) grasps.push_back(GraspCoordinates(T));
  std::printf("cloud %s: %zu points; %s sampler: %zu grasps in %.3f s\n",
              options.cloud.c_str(),
              cloud.points.size(),
              options.sampler.c_str(),
              grasps.size(),
              sample_seconds);

  // Gradient scales (calibration of the step sizes) over the sampled grasps.
  const FlowOptions defaults;
  std::printf("\n%-10s %14s %14s %14s %14s %12s\n",
              "cls",
              "med|dl/dt| 1/m",
              "med|dl/drpy|",
              "eta_t*med (m)",
              "eta_r*med(rad)",
              "us/grasp(+g)");
  const std::vector<std::pair<std::string, const GraspClassifier*>> rows = {
      {"S", s.get()}, {"S(autograd)", s_autograd.get()}, {"E", e.get()}, {"H", h.get()}};
  for (const auto& [label, c] : rows) {
    if (c == nullptr) continue;
    std::vector<double> logits;
    std::vector<Vector6d> gradients;
    start = std::chrono::steady_clock::now();
    c->Evaluate(grasps, &logits, &gradients);
    const double us =
        1e6 * std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() /
        std::max<size_t>(grasps.size(), 1);
    std::vector<double> nt, nr;
    for (const Vector6d& g : gradients) {
      nt.push_back(g.head<3>().norm());
      nr.push_back(g.tail<3>().norm());
    }
    std::printf("%-10s %14.3g %14.3g %14.3g %14.3g %12.1f\n",
                label.c_str(),
                Median(nt),
                Median(nr),
                defaults.eta_translation * Median(nt),
                defaults.eta_rotation * Median(nr),
                us);
  }

  // Speed rows.
  std::vector<std::pair<std::string, std::vector<const GraspClassifier*>>> sets;
  if (s) {
    sets.push_back({"S", {s.get()}});
    sets.push_back({"S(autograd)", {s_autograd.get()}});
    sets.push_back({"S,E", {s.get(), e.get()}});
    if (h) sets.push_back({"S,E,H", {s.get(), e.get(), h.get()}});
  }
  sets.push_back({"E", {e.get()}});
  if (h) sets.push_back({"E,H", {e.get(), h.get()}});
  std::vector<Vector6d> batch(grasps.begin(),
                              grasps.begin() + std::min<size_t>(options.batch, grasps.size()));
  std::printf("\n%-11s %8s %6s %10s %16s\n", "set", "grasps", "steps", "seconds", "grasp-steps/s");
  for (const auto& [name, classifiers] : sets) {
    FlowOptions flow;
    flow.steps = options.steps;
    const FlowResult result = RunGraspFlow(classifiers, batch, flow);
    std::printf("%-11s %8zu %6d %10.3f %16.1f\n",
                name.c_str(),
                batch.size(),
                flow.steps,
                result.seconds,
                batch.size() * flow.steps / result.seconds);
  }

  // The paper's real-robot setting: 200 sampled, top 10 refined, 50 steps.
  RefineOptions refine;
  refine.cloud = options.cloud;
  refine.model = options.model;
  refine.classifiers = s ? std::vector<std::string>{"S", "E"} : std::vector<std::string>{"E"};
  refine.sampler.sampler = options.sampler;
  refine.sampler.count = 200;
  refine.top = 10;
  refine.flow.steps = 50;
  refine.threads = options.threads;
  refine.quiet = true;
  refine.out = "/tmp/gf_bench_refine.h5";
  start = std::chrono::steady_clock::now();
  const RefineSummary summary = RunRefine(refine);
  const double total =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::string joined;
  for (const std::string& c : refine.classifiers) joined += (joined.empty() ? "" : ",") + c;
  std::printf(
      "\npaper setting (%s; %d sampled, top %zu refined, 50 steps): %.3f s total "
      "(sampling + initial scores %.3f s, refinement %.3f s); mean p %.3f -> %.3f\n",
      joined.c_str(),
      summary.initial,
      summary.ranked.size(),
      total,
      summary.sample_seconds,
      summary.refine_seconds,
      summary.mean_p_before,
      summary.mean_p_after);
  return 0;
}

}  // namespace
}  // namespace gf

int main(int argc, char** argv) {
  gf::BenchOptions options;
  return gf::RunCommandLine(
      "gf-bench-refine",
      "GraspFlow refinement speed and gradient scales.",
      argc,
      argv,
      1,
      [&](gf::OptionRegistry* r) { options.Register(r); },
      [&] { return gf::Run(options); });
}
