// gf-bench-refine: GraspFlow speed on CPU (grasp-steps per second for S, S+E, S+E+H), the time of
// the paper's real-robot setting (200 sampled, top 10 refined, 50 steps), and the gradient scales
// behind the default step sizes. S needs a gf-train model (--model); without one the S rows are
// skipped and the E/H rows are printed.
#include "core/cli.h"
#include "core/gripper.h"
#include "core/options.h"
#include "core/progress.h"
#include "refine/cloud_input.h"
#include "refine/execution_classifier.h"
#include "refine/flow.h"
#include "refine/handover_classifier.h"
#include "refine/refine.h"
#include "refine/samplers.h"
#include "refine/stability_classifier.h"
#include "refine/table_classifier.h"
#include "train/compute_threads.h"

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

// The classifiers benchmarked: S (smoothed and autograd) when a model is given, E and T on the
// default table scene, and H when the cloud has part labels.
struct BenchClassifiers {
  std::unique_ptr<GraspClassifier> s, s_autograd, e, h, t;
};

BenchClassifiers BuildClassifiers(const BenchOptions& options,
                                  const ObjectCloud& cloud,
                                  const GripperModel& gripper) {
  BenchClassifiers c;
  if (!options.model.empty()) {
    StabilityOptions smoothed;
    smoothed.threads = options.threads;
    c.s = std::make_unique<StabilityClassifier>(options.model, gripper, cloud.points, smoothed);
    StabilityOptions autograd = smoothed;
    autograd.gradient = "autograd";
    autograd.score = "point";
    c.s_autograd =
        std::make_unique<StabilityClassifier>(options.model, gripper, cloud.points, autograd);
  }
  Scene scene = LoadScene(ResolveScenePath("panda_table"));
  PlaceOnTable(cloud.points, &scene);
  ExecutionOptions execution;
  execution.threads = options.threads;
  c.e = std::make_unique<ExecutionClassifier>(scene, gripper, execution, cloud.points);
  c.t = std::make_unique<TableClassifier>(scene, gripper, execution);
  HandoverOptions handover;
  std::string part = handover.PartFor(CategoryFromObjectId(cloud.object_id));
  if (part.empty() && !cloud.part_names.empty()) part = cloud.part_names.back();
  if (cloud.HasLabels() && !part.empty()) {
    c.h = std::make_unique<HandoverClassifier>(
        cloud.points, cloud.labels, cloud.part_names, part, gripper.tcp_depth, handover);
  }
  return c;
}

// Gradient scales over the sampled grasps: what the default step sizes move a grasp by.
void PrintGradientScales(const BenchClassifiers& c, const std::vector<Vector6d>& grasps) {
  const FlowOptions defaults;
  std::printf("\n%-10s %14s %14s %14s %14s %12s\n",
              "cls",
              "med|dl/dt| 1/m",
              "med|dl/drpy|",
              "eta_t*med (m)",
              "eta_r*med(rad)",
              "us/grasp(+g)");
  const std::vector<std::pair<std::string, const GraspClassifier*>> rows = {
      {"S", c.s.get()},
      {"S(autograd)", c.s_autograd.get()},
      {"E", c.e.get()},
      {"H", c.h.get()},
      {"T", c.t.get()}};
  for (const auto& [label, classifier] : rows) {
    if (classifier == nullptr) continue;
    std::vector<double> logits;
    std::vector<Vector6d> gradients;
    const auto start = std::chrono::steady_clock::now();
    classifier->Evaluate(grasps, &logits, &gradients);
    const double us = 1e6 * SecondsSince(start) / std::max<size_t>(grasps.size(), 1);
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
}

// Grasp-steps per second of each classifier set on the first --batch grasps.
void PrintSpeedRows(const BenchOptions& options,
                    const BenchClassifiers& c,
                    const std::vector<Vector6d>& grasps) {
  std::vector<std::pair<std::string, std::vector<const GraspClassifier*>>> sets;
  if (c.s) {
    sets.push_back({"S", {c.s.get()}});
    sets.push_back({"S(autograd)", {c.s_autograd.get()}});
    sets.push_back({"S,E", {c.s.get(), c.e.get()}});
    sets.push_back({"S,T", {c.s.get(), c.t.get()}});
    if (c.h) sets.push_back({"S,E,H", {c.s.get(), c.e.get(), c.h.get()}});
  }
  sets.push_back({"E", {c.e.get()}});
  if (c.h) sets.push_back({"E,H", {c.e.get(), c.h.get()}});
  sets.push_back({"T", {c.t.get()}});
  const std::vector<Vector6d> batch(
      grasps.begin(), grasps.begin() + std::min<size_t>(options.batch, grasps.size()));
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
}

// The paper's real-robot setting through RunRefine: 200 sampled, top 10 refined, 50 steps.
void PrintPaperSetting(const BenchOptions& options, bool with_s) {
  RefineOptions refine;
  refine.cloud = options.cloud;
  refine.model = options.model;
  refine.classifiers = with_s ? std::vector<std::string>{"S", "E"} : std::vector<std::string>{"E"};
  refine.sampler.sampler = options.sampler;
  refine.sampler.count = 200;
  refine.top = 10;
  refine.flow.steps = 50;
  refine.threads = options.threads;
  refine.quiet = true;
  refine.out = "/tmp/gf_bench_refine.h5";
  const auto start = std::chrono::steady_clock::now();
  const RefineSummary summary = RunRefine(refine);
  const double total = SecondsSince(start);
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
}

int Run(const BenchOptions& options) {
  CheckOption(!options.cloud.empty(), "cloud", "an observation file");
  SetComputeThreads(1);  // as RunRefine: S's micro-batches on `threads` workers of their own
  const GripperModel gripper = LoadGripper(ResolveGripperPath("franka_panda"));
  const ObjectCloud cloud = LoadObjectCloud(options.cloud, 0);
  const BenchClassifiers classifiers = BuildClassifiers(options, cloud, gripper);
  SamplerOptions sampler;
  sampler.sampler = options.sampler;
  sampler.count = 200;
  sampler.threads = options.threads;
  const auto start = std::chrono::steady_clock::now();
  const std::vector<Eigen::Matrix4d> sampled =
      SampleGrasps(cloud.points, gripper, sampler, 0, cloud.object_id);
  const double sample_seconds = SecondsSince(start);
  std::vector<Vector6d> grasps;
  for (const Eigen::Matrix4d& T : sampled) grasps.push_back(GraspCoordinates(T));
  std::printf("cloud %s: %zu points; %s sampler: %zu grasps in %.3f s\n",
              options.cloud.c_str(),
              cloud.points.size(),
              options.sampler.c_str(),
              grasps.size(),
              sample_seconds);
  PrintGradientScales(classifiers, grasps);
  PrintSpeedRows(options, classifiers, grasps);
  PrintPaperSetting(options, classifiers.s != nullptr);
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
