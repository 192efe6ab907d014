// gf-bench-train: training samples/s and inference grasps/s of the stability network (demo and
// paper sizes), the time per phase, and the achieved FLOP rate as a fraction of a float GEMM
// measured in the same run. `--group N`: instead, gf-train's samples/s in one process with N
// threads against N processes (gf-train --distributed, both reductions) with one thread each.
#include "core/cli.h"
#include "core/file_utils.h"
#include "core/gripper.h"
#include "core/local_ranks.h"
#include "core/options.h"
#include "core/parallel.h"
#include "core/rng.h"
#include "core/transform.h"
#include "train/compute_threads.h"
#include "train/fused_ops.h"
#include "train/model_file.h"
#include "train/pointnet2.h"
#include "train/stability_evaluator.h"
#include "train/trainer.h"

#include <torch/csrc/autograd/profiler_legacy.h>
#include <torch/torch.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

namespace gf {
namespace {

struct BenchOptions {
  int threads = 0;
  double seconds = 3.0;  // per measurement
  std::string sizes = "demo,paper";
  int batch_size = 32;
  int micro_batch = 0;       // 0: the trainer's default (16) for demo, 4 for paper
  int eval_micro_batch = 0;  // 0: the evaluator's default
  int gemm_size = 1024;
  std::string profile;    // chrome-trace JSON of the first training steps
  int group = 0;          // > 0: the group comparison with this many processes
  int group_samples = 0;  // samples per measured epoch (0: 4096 demo, 512 paper)
  // Internal, for the ranks RunGroupBench starts: run one rank of the --group_size network with
  // --group_reduction, rank 0 writing its samples/s to --group_result.
  bool group_worker = false;
  std::string group_size;
  std::string group_reduction;
  std::string group_result;
  void Register(OptionRegistry* r) {
    r->Add("group",
           &group,
           "compare 1 process x N threads with N processes x 1 thread (gf-train --distributed)");
    r->Add("group_samples", &group_samples, "samples per measured epoch (0: 4096 demo, 512 paper)");
    r->Add("group_worker", &group_worker, "internal: run one rank of --group");
    r->Add("group_size", &group_size, "internal: the rank's network, demo or paper");
    r->Add("group_reduction", &group_reduction, "internal: the rank's --distributed_reduction");
    r->Add("group_result", &group_result, "internal: where rank 0 writes its samples/s");
    r->Add("profile", &profile, "write a libtorch profiler trace of 2 training steps to this file");
    r->Add("threads", &threads, "threads (0: all cores)");
    r->Add("seconds", &seconds, "seconds per measurement");
    r->Add("sizes", &sizes, "demo, paper or demo,paper");
    r->Add("batch_size", &batch_size, "training batch");
    r->Add("micro_batch", &micro_batch, "training micro-batch (0: per size default)");
    r->Add("eval_micro_batch", &eval_micro_batch, "inference micro-batch (0: evaluator default)");
    r->Add("gemm_size", &gemm_size, "n of the n x n x n float GEMM reference");
  }
};

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// The machine is shared: every figure is the rate of the fastest fifth of its run (consecutive
// items), for the GEMM reference and the network alike, so a burst of other jobs does not decide
// the ratio. `durations[i]` is the time of item i, each worth `units`.
double BestRate(const std::vector<double>& durations, double units) {
  const size_t n = durations.size(), window = std::max<size_t>(1, n / 5);
  double best = 0.0, sum = 0.0;
  for (size_t i = 0; i < n; ++i) {
    sum += durations[i];
    if (i >= window) sum -= durations[i - window];
    if (i + 1 >= window && sum > 0) best = std::max(best, window * units / sum);
  }
  return best;
}

// Float GEMM rate (FLOP/s) of torch::mm on n×n matrices.
double MeasureGemm(int n, double seconds) {
  const torch::Tensor a = torch::randn({n, n}), b = torch::randn({n, n});
  torch::Tensor c = torch::mm(a, b);
  std::vector<double> durations;
  const double start = Now();
  while (Now() - start < seconds || durations.size() < 5) {
    const double t = Now();
    torch::mm_out(c, a, b);
    durations.push_back(Now() - t);
  }
  return BestRate(durations, 2.0 * n * n * n);
}

TrainingData RandomData(const NetworkOptions& network, int grasps) {
  Rng rng(5);
  TrainingData data;
  for (const std::string role : {"train", "test"}) {
    TrainingObject o;
    o.id = role;
    o.category = "box";
    o.role = role;
    std::vector<Eigen::Vector3f> cloud;
    for (int i = 0; i < network.cloud_points; ++i) {
      cloud.push_back(
          (Eigen::Vector3d(
               rng.Uniform(-0.05, 0.05), rng.Uniform(-0.05, 0.05), rng.Uniform(-0.05, 0.05)))
              .cast<float>());
    }
    o.clouds = {cloud};
    for (int g = 0; g < grasps; ++g) {
      const Eigen::Matrix3d R = rng.UniformRotation().toRotationMatrix();
      o.T_obj_grasp.push_back(
          MakeTransform(R, 0.05 * rng.UnitVector() - R * Eigen::Vector3d(0, 0, 0.1034)));
      o.label.push_back(g % 2);
      o.hard.push_back(0);
    }
    data.objects.push_back(o);
  }
  return data;
}

void BenchSize(const std::string& name,
               const NetworkOptions& network,
               const BenchOptions& bench,
               int threads,
               double gemm_rate,
               const GripperModel& gripper) {
  const NetworkFlops flops = CountForwardFlops(network);
  const int micro = bench.micro_batch > 0 ? bench.micro_batch : (name == "paper" ? 4 : 16);
  std::printf("\n== %s network: %d points, forward %.1f MFLOP/grasp nominal, %.1f executed ==\n",
              name.c_str(),
              network.cloud_points,
              flops.nominal * 1e-6,
              flops.executed * 1e-6);

  // Phase breakdown of training steps (internal API).
  const TrainingData data = RandomData(network, 4096);
  torch::manual_seed(0);
  GraspEvaluatorNet net(network);
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(1e-3));
  net->train();
  SampleOptions so;
  so.cloud_points = network.cloud_points;
  so.control_points = gripper.control_points;
  so.augmentation.enabled = true;
  std::vector<SampleRef> refs;
  for (int i = 0; i < 4096; ++i) refs.push_back({0, i});
  double t_build = 0, t_group = 0, t_forward = 0, t_backward = 0, t_step = 0;
  int64_t samples = 0;
  std::unique_ptr<torch::autograd::profiler::RecordProfile> profiler;
  if (!bench.profile.empty())
    profiler =
        std::make_unique<torch::autograd::profiler::RecordProfile>(bench.profile + "." + name);
  std::vector<double> step_seconds;
  const double start = Now();
  for (int step = 0; Now() - start < bench.seconds || step < 5; ++step) {
    if (step == 2) profiler.reset();
    const double step_start = Now();
    adam.zero_grad();
    for (int mb = 0; mb < bench.batch_size; mb += micro) {
      const int count = std::min(micro, bench.batch_size - mb);
      double t0 = Now();
      SampleBatch b;
      BuildSamples(data, refs.data() + (samples % 3000), count, so, 0, 1, samples, threads, &b);
      double t1 = Now();
      const Grouping g = ComputeGrouping(b.xyz.data(), b.batch, b.points, network, threads);
      double t2 = Now();
      const auto xyz = torch::from_blob(b.xyz.data(), {b.batch, b.points, 3});
      const auto f = torch::from_blob(b.features.data(), {b.batch, b.points, 1});
      const auto label = torch::from_blob(b.label.data(), {b.batch});
      const NetworkOutput out = net->Forward(xyz, f, g, true);
      const torch::Tensor loss = torch::binary_cross_entropy_with_logits(out.logit, label) +
                                 0.1 * out.rotation6.pow(2).mean() +
                                 0.1 * out.translation.pow(2).mean();
      double t3 = Now();
      loss.backward();
      double t4 = Now();
      t_build += t1 - t0;
      t_group += t2 - t1;
      t_forward += t3 - t2;
      t_backward += t4 - t3;
      samples += count;
    }
    const double t5 = Now();
    adam.step();
    t_step += Now() - t5;
    step_seconds.push_back(Now() - step_start);
  }
  profiler.reset();
  const double total = Now() - start;
  const double mean_rate = samples / total;
  const double train_rate = BestRate(step_seconds, bench.batch_size);
  const double train_flops = 3.0 * flops.executed * train_rate;
  std::printf(
      "training  (batch %d, micro-batch %d): %.0f samples/s (whole run %.0f)  [per sample: build "
      "%.0f us, FPS+ball %.0f us, forward %.0f us, backward %.0f us, Adam %.0f us]\n",
      bench.batch_size,
      micro,
      train_rate,
      mean_rate,
      1e6 * t_build / samples,
      1e6 * t_group / samples,
      1e6 * t_forward / samples,
      1e6 * t_backward / samples,
      1e6 * t_step / samples);
  std::printf(
      "  achieved %.2f GFLOP/s executed (3 x forward) = %.1f %% of GEMM; nominal %.2f GFLOP/s = "
      "%.1f %%\n",
      train_flops * 1e-9,
      100.0 * train_flops / gemm_rate,
      3.0 * flops.nominal * train_rate * 1e-9,
      100.0 * 3.0 * flops.nominal * train_rate / gemm_rate);

  // Inference through the public evaluator (folded batch-norm), with and without gradients.
  const std::string path = "/tmp/gf_bench_train_" + std::to_string(getpid()) + "_" + name + ".pt";
  WriteModelFile(path, net, "{}", gripper.name, gripper.control_points);
  const auto evaluator = StabilityEvaluator::Load(path);
  if (bench.eval_micro_batch > 0) evaluator->set_micro_batch(bench.eval_micro_batch);
  const std::vector<Eigen::Matrix4d> grasps(data.objects[0].T_obj_grasp.begin(),
                                            data.objects[0].T_obj_grasp.begin() + 256);
  for (bool grad : {false, true}) {
    std::vector<Eigen::Matrix<double, 3, 4>> dT;
    std::vector<double> call_seconds;
    const double t0 = Now();
    while (Now() - t0 < bench.seconds || call_seconds.size() < 5) {
      const double t = Now();
      evaluator->Evaluate(data.objects[0].clouds[0], grasps, grad ? &dT : nullptr);
      call_seconds.push_back(Now() - t);
    }
    const double rate = BestRate(call_seconds, static_cast<double>(grasps.size()));
    // With gradients: forward + backward to the activations only (no weight gradients) ≈ 2×.
    const double f = (grad ? 2.0 : 1.0) * flops.executed * rate;
    std::printf("inference %s (micro-batch %d): %.0f grasps/s, %.2f GFLOP/s = %.1f %% of GEMM\n",
                grad ? "+ d logit/dT" : "p only      ",
                evaluator->micro_batch(),
                rate,
                f * 1e-9,
                100.0 * f / gemm_rate);
  }
  std::remove(path.c_str());
}

// The training run --group measures: one epoch of `samples` on the random data, held-out metrics
// kept small (samples/s counts the training part only).
TrainOptions GroupRunOptions(const std::string& size, const BenchOptions& bench) {
  TrainOptions o;
  o.network = size == "paper" ? PaperNetworkOptions() : NetworkOptions();
  o.output_dir = "/tmp/gf_bench_group_" + std::to_string(getpid()) + "_" + size;
  o.epochs = 1;
  o.batch_size = bench.batch_size;
  o.micro_batch = bench.micro_batch > 0 ? bench.micro_batch : (size == "paper" ? 4 : 16);
  o.epoch_samples = bench.group_samples > 0 ? bench.group_samples : (size == "paper" ? 512 : 4096);
  o.eval_grasps = 64;
  o.local_sets = 0;
  o.bn_recalibration_samples = 0;
  o.rank_weight = 0.0;
  o.progress = false;
  return o;
}

double TrainingRate(const TrainOptions& options, const GripperModel& gripper) {
  const TrainSummary summary = Train(RandomData(options.network, 4096), options, gripper);
  std::filesystem::remove_all(options.output_dir);
  return summary.history.back().samples_per_second;
}

// One rank of a --group measurement (started by MeasureGroup with the group's variables).
int RunGroupWorker(const BenchOptions& bench) {
  const GripperModel gripper = LoadGripper(ResolveGripperPath("franka_panda"));
  TrainOptions options = GroupRunOptions(bench.group_size, bench);
  options.output_dir += "_group";
  options.threads = 1;
  options.distributed.enabled = true;
  options.distributed.reduction = bench.group_reduction;
  const double rate = TrainingRate(options, gripper);
  if (std::getenv("RANK") && std::string(std::getenv("RANK")) == "0")
    WriteFileAtomically(bench.group_result, std::to_string(rate));
  return 0;
}

// N ranks of this program on localhost; returns rank 0's samples/s (0 when a rank failed).
double MeasureGroup(const std::string& size,
                    const std::string& reduction,
                    const BenchOptions& bench) {
  const std::string result = (std::filesystem::temp_directory_path() /
                              ("gf_bench_group_" + std::to_string(getpid()) + ".rate"))
                                 .string();
  std::remove(result.c_str());
  const int port = FreeLocalPort();
  const std::vector<std::string> args = {"--batch_size",
                                         std::to_string(bench.batch_size),
                                         "--micro_batch",
                                         std::to_string(bench.micro_batch),
                                         "--group_samples",
                                         std::to_string(bench.group_samples),
                                         "--group_worker",
                                         "true",
                                         "--group_size",
                                         size,
                                         "--group_reduction",
                                         reduction,
                                         "--group_result",
                                         result};
  std::vector<pid_t> ranks;
  for (int r = 0; r < bench.group; ++r) {
    ranks.push_back(
        StartLocalRank(SelfExecutable(), args, LocalRank{r, bench.group, port}, {}, ""));
  }
  bool ok = true;
  for (pid_t pid : ranks) ok = WaitForProcess(pid, 3600.0) == 0 && ok;
  if (!ok || !FileExists(result)) return 0.0;
  const double rate = std::stod(ReadFileToString(result));
  std::remove(result.c_str());
  return rate;
}

int RunGroupBench(const BenchOptions& bench, const GripperModel& gripper) {
  for (const std::string size : {"demo", "paper"}) {
    if (bench.sizes.find(size) == std::string::npos) continue;
    TrainOptions single = GroupRunOptions(size, bench);
    single.threads = bench.group;
    const double one = TrainingRate(single, gripper);
    std::printf("\n== %s network, %lld samples, batch %d, micro-batch %d ==\n",
                size.c_str(),
                static_cast<long long>(single.epoch_samples),
                single.batch_size,
                single.micro_batch);
    std::printf("1 process x %d threads:            %.0f samples/s\n", bench.group, one);
    single.threads = 1;
    std::printf("1 process x 1 thread:             %.0f samples/s\n",
                TrainingRate(single, gripper));
    for (const std::string reduction : {"ordered", "sum"}) {
      const double rate = MeasureGroup(size, reduction, bench);
      std::printf("%d processes x 1 thread (%-7s): %.0f samples/s = %.2f x\n",
                  bench.group,
                  reduction.c_str(),
                  rate,
                  one > 0 ? rate / one : 0.0);
    }
  }
  return 0;
}

int RunBench(const BenchOptions& bench) {
  if (bench.group_worker) return RunGroupWorker(bench);
  const int threads = SetComputeThreads(bench.threads);
  KeepFreedMemoryInProcess();  // as Train and StabilityEvaluator::Load do
  const GripperModel gripper = LoadGripper(ResolveGripperPath("franka_panda"));
  if (bench.group > 0) return RunGroupBench(bench, gripper);
  const double gemm = MeasureGemm(bench.gemm_size, bench.seconds);
  std::printf("threads %d; float GEMM %dx%dx%d (torch::mm): %.1f GFLOP/s\n",
              threads,
              bench.gemm_size,
              bench.gemm_size,
              bench.gemm_size,
              gemm * 1e-9);
  if (bench.sizes.find("demo") != std::string::npos)
    BenchSize("demo", NetworkOptions(), bench, threads, gemm, gripper);
  if (bench.sizes.find("paper") != std::string::npos)
    BenchSize("paper", PaperNetworkOptions(), bench, threads, gemm, gripper);
  return 0;
}

}  // namespace
}  // namespace gf

int main(int argc, char** argv) {
  gf::BenchOptions options;
  return gf::RunCommandLine(
      "gf-bench-train",
      "Speed of the stability network: training samples/s, inference grasps/s, FLOP rate vs GEMM.",
      argc,
      argv,
      1,
      [&](gf::OptionRegistry* r) { options.Register(r); },
      [&] { return gf::RunBench(options); });
}
