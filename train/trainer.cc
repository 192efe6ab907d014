#include "train/trainer.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/gripper.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "train/compute_threads.h"
#include "train/fused_ops.h"
#include "train/model_file.h"
#include "train/pointnet2.h"

#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

namespace gf {

namespace {

constexpr uint64_t kTrainStream = 0x545241494eull;        // "TRAIN", + epoch
constexpr uint64_t kHeldoutStream = 0x48454c44ull;        // "HELD"
constexpr uint64_t kRecalibrationStream = 0x5245434cull;  // "RECL", + epoch

struct BatchTensors {
  torch::Tensor xyz, features, label, rotation, translation;
  Grouping grouping;
};

BatchTensors ToTensors(SampleBatch& b,
                       const NetworkOptions& network,
                       int threads,
                       const torch::Device& device) {
  BatchTensors t;
  const auto f32 = torch::TensorOptions().dtype(torch::kFloat32);
  t.grouping = ComputeGrouping(b.xyz.data(), b.batch, b.points, network, threads);
  t.xyz = torch::from_blob(b.xyz.data(), {b.batch, b.points, 3}, f32);
  t.features = torch::from_blob(b.features.data(), {b.batch, b.points, 1}, f32);
  t.label = torch::from_blob(b.label.data(), {b.batch}, f32);
  t.rotation = torch::from_blob(b.rotation.data(), {b.batch, 3, 3}, f32);
  t.translation = torch::from_blob(b.translation.data(), {b.batch, 3}, f32);
  if (device.type() != torch::kCPU) {
    for (torch::Tensor* x : {&t.xyz, &t.features, &t.label, &t.rotation, &t.translation})
      *x = x->to(device);
    for (torch::Tensor* x : {&t.grouping.sa1_centroids,
                             &t.grouping.sa1_ball,
                             &t.grouping.sa2_centroids,
                             &t.grouping.sa2_ball})
      *x = x->to(device);
  }
  return t;
}

// min over the grasp and its 180° turn about the approach axis of ‖R̂ − R‖²_F, per sample.
torch::Tensor SymmetricRotationLoss(const torch::Tensor& rotation6, const torch::Tensor& target) {
  const torch::Tensor predicted = RotationFrom6d(rotation6);
  const torch::Tensor flip =
      torch::tensor({-1.0f, -1.0f, 1.0f}, target.options()).view({1, 1, 3});  // columns x, y
  const torch::Tensor d1 = (predicted - target).pow(2).sum({1, 2});
  const torch::Tensor d2 = (predicted - target * flip).pow(2).sum({1, 2});
  return torch::minimum(d1, d2);
}

// Held-out probabilities with batch-norm folded, in micro-batches.
std::vector<double> PredictHeldout(GraspEvaluatorNet& net,
                                   const SampleBatch& heldout,
                                   int micro_batch,
                                   int threads,
                                   const torch::Device& device) {
  torch::NoGradGuard no_grad;
  net->eval();
  const std::vector<FoldedLinear> folded = net->FoldedLayers();
  std::vector<double> scores;
  scores.reserve(static_cast<size_t>(heldout.batch));
  const int points = heldout.points;
  for (int start = 0; start < heldout.batch; start += micro_batch) {
    const int count = std::min(micro_batch, heldout.batch - start);
    SampleBatch part;
    part.batch = count;
    part.points = points;
    part.xyz.assign(heldout.xyz.begin() + size_t(start) * points * 3,
                    heldout.xyz.begin() + size_t(start + count) * points * 3);
    part.features.assign(heldout.features.begin() + size_t(start) * points,
                         heldout.features.begin() + size_t(start + count) * points);
    part.label.assign(count, 0.0f);
    part.rotation.assign(size_t(count) * 9, 0.0f);
    part.translation.assign(size_t(count) * 3, 0.0f);
    BatchTensors t = ToTensors(part, net->options(), threads, device);
    const torch::Tensor p =
        torch::sigmoid(net->Forward(t.xyz, t.features, t.grouping, false, &folded).logit)
            .to(torch::kCPU, torch::kFloat64)
            .contiguous();
    const double* data = p.data_ptr<double>();
    scores.insert(scores.end(), data, data + count);
  }
  return scores;
}

// Cumulative-average batch-norm statistics over `count` samples of the epoch's plan (train-mode
// forward passes without gradients; the momentum of pass k is 1/(k+1)). With `with_pose` the pose
// head's are re-estimated too, so that none of them is a running average of the training passes
// (which, in a group, differ between the ranks).
void RecalibrateBatchNorm(GraspEvaluatorNet& net,
                          const TrainingData& data,
                          const std::vector<SampleRef>& plan,
                          const SampleOptions& sample_options,
                          const TrainOptions& options,
                          int epoch,
                          int threads,
                          bool with_pose,
                          const torch::Device& device) {
  const int64_t count = std::min<int64_t>(options.bn_recalibration_samples, plan.size());
  if (count < 2) return;
  std::vector<torch::nn::BatchNorm1dImpl*> norms;
  for (const auto& module : net->modules(false)) {
    if (auto* bn = module->as<torch::nn::BatchNorm1dImpl>()) norms.push_back(bn);
  }
  torch::NoGradGuard no_grad;
  net->train();
  int pass = 0;
  for (int64_t begin = 0; begin + 1 < count; begin += options.micro_batch, ++pass) {
    const int n = static_cast<int>(std::min<int64_t>(options.micro_batch, count - begin));
    if (n < 2) break;
    for (auto* bn : norms) bn->options.momentum(1.0 / (pass + 1));
    SampleBatch samples;
    BuildSamples(data,
                 plan.data() + begin,
                 n,
                 sample_options,
                 options.seed,
                 kRecalibrationStream + static_cast<uint64_t>(epoch),
                 begin,
                 threads,
                 &samples);
    BatchTensors t = ToTensors(samples, options.network, threads, device);
    net->Forward(t.xyz, t.features, t.grouping, with_pose);
  }
  for (auto* bn : norms) bn->options.momentum(0.1);
}

void LogEpoch(const EpochMetrics& m, int epochs) {
  spdlog::info(
      "epoch {}/{}  lr {:.2e}  loss {:.4f} (bce {:.4f} rot {:.4f} trans {:.2e})  train acc {:.3f}  "
      "|  "
      "held-out bal.acc {:.3f}  TPR {:.3f}  TNR {:.3f} (hard {:.3f}; at TPR 0.8 {:.3f} of {})  AUC "
      "{:.3f}  local AUC {:.3f} ({} sets)  ({} grasps)  {:.0f} samples/s",
      m.epoch,
      epochs,
      m.lr,
      m.loss,
      m.bce,
      m.rotation,
      m.translation,
      m.train_accuracy,
      m.heldout.balanced_accuracy,
      m.heldout.tpr,
      m.heldout.tnr,
      m.heldout_hard_tnr,
      m.heldout_hard_tnr_at_tpr,
      static_cast<long long>(m.heldout_hard_negatives),
      m.heldout.roc_auc,
      m.heldout_local_auc,
      m.heldout_local_sets,
      static_cast<long long>(m.heldout.count),
      m.samples_per_second);
}

// The run's fixed settings that every epoch uses.
struct RunSettings {
  const TrainingData& data;
  const TrainOptions& options;
  SampleOptions sample_options;  // of the training draws (jitter, augmentation)
  int threads;
  torch::Device device;
  bool with_pose;        // a pose loss term is on: the pose head is evaluated
  TrainingGroup& group;  // one process by default; rank 0 evaluates and writes the files
};

// What every epoch's files need besides the model and optimizer: where model.pt goes, the
// configuration embedded in it, the key a resumed run must match, and the gripper.
struct RunOutputs {
  std::string model_path, options_json, resume_key;
  const GripperModel& gripper;
};

// The fixed held-out set evaluated after every epoch: its samples (no jitter, no augmentation),
// labels and which of them are hard negatives.
struct HeldoutSet {
  SampleBatch samples;
  std::vector<int> labels;
  std::vector<uint8_t> hard;
  // The local sets (PlanLocalSets): their samples, labels and set numbers.
  SampleBatch local_samples;
  std::vector<int> local_labels;
  std::vector<int> local_set;
  int local_set_count = 0;
};

// What identifies the data every rank must have read alike: the objects, their grasps and labels.
std::string DataFingerprint(const TrainingData& data) {
  std::string key;
  for (const TrainingObject& o : data.objects) {
    int64_t positives = 0, hard = 0;
    for (size_t g = 0; g < o.label.size(); ++g) {
      positives += o.label[g];
      hard += o.hard[g];
    }
    key += o.id + "/" + o.role + "/" + std::to_string(o.T_obj_grasp.size()) + "/" +
           std::to_string(positives) + "/" + std::to_string(hard) + "/" +
           std::to_string(o.clouds.size()) + ";";
  }
  return key;
}

// Sums over an epoch's training passes (losses weighted by each pass's samples).
struct EpochSums {
  double bce = 0, rot = 0, trans = 0, correct = 0, rank = 0;
  int64_t samples = 0, pairs = 0;
};

// The data checks: the train objects need positives and negatives, every object a cloud. Returns
// the summary with the object and label counts.
TrainSummary CheckTrainingData(const TrainingData& data, const std::string& eval_role) {
  TrainSummary summary;
  summary.train_objects = data.ObjectCount("train");
  summary.heldout_objects = data.ObjectCount(eval_role);
  summary.train_positives = data.Count("train", 1);
  summary.train_negatives = data.Count("train", 0);
  if (summary.train_positives == 0 || summary.train_negatives == 0) {
    throw InputError(
        "training data: expected positives and negatives among the train objects, got " +
        std::to_string(summary.train_positives) + " and " +
        std::to_string(summary.train_negatives));
  }
  int64_t on_policy = 0, on_policy_positives = 0, on_policy_objects = 0;
  for (const TrainingObject& o : data.objects) {
    if (o.clouds.empty()) throw InputError(o.id + ": expected at least one observed cloud");
    if (o.role != "train" || o.on_policy.empty()) continue;
    ++on_policy_objects;
    for (size_t g = 0; g < o.on_policy.size(); ++g) {
      on_policy += o.on_policy[g];
      on_policy_positives += o.on_policy[g] && o.label[g];
    }
  }
  // What --onpolicy added (LoadTrainingData already refused a folder without a train object's
  // file).
  if (on_policy_objects > 0) {
    spdlog::info("train: {} on-policy grasps ({} positive) of {} train objects",
                 static_cast<long long>(on_policy),
                 static_cast<long long>(on_policy_positives),
                 static_cast<long long>(on_policy_objects));
  }
  return summary;
}

// --resume: loads the last checkpoint of the output folder (when there is one) into `net` and
// `optimizer` and returns its history (empty: a fresh start). A checkpoint written with options
// that change results is refused.
std::vector<EpochMetrics> ResumeFromCheckpoint(const TrainOptions& options,
                                               const std::string& resume_key,
                                               TrainingGroup& group,
                                               GraspEvaluatorNet& net,
                                               torch::optim::Adam& optimizer,
                                               TrainSummary* summary) {
  if (!options.resume) return {};
  // Rank 0's folder decides, so that a rank that sees an older copy of it fails rather than
  // training other epochs.
  const int last = static_cast<int>(group.Broadcast(LastCheckpoint(options.output_dir)));
  if (last <= 0) return {};
  const std::string path = CheckpointPath(options.output_dir, last);
  const CheckpointInfo info = ReadCheckpoint(path, *net, optimizer);
  if (info.resume_key != resume_key) {
    throw OptionError("--resume: " + path +
                      " was written with different options; use a new --output or the same "
                      "options (only folders, threads, device and epochs may change)");
  }
  std::vector<EpochMetrics> history = HistoryFromJson(info.history_json, path);
  summary->resumed_from_epoch = info.epoch;
  spdlog::info("resuming after epoch {} from {}", info.epoch, path);
  return history;
}

// Sample options of the training draws: the network's cloud size, the gripper's control points,
// jitter and augmentation.
SampleOptions TrainingSampleOptions(const TrainOptions& options, const GripperModel& gripper) {
  SampleOptions sample_options;
  sample_options.cloud_points = options.network.cloud_points;
  sample_options.jitter = options.jitter;
  sample_options.augmentation = options.augmentation;
  sample_options.control_points = gripper.control_points;
  sample_options.grasp_frame = options.network.GraspFrameInput();
  return sample_options;
}

// The held-out plan and its samples, built once (keyed by the seed only, so every epoch and a
// resumed run see the same set); prints the data summary.
HeldoutSet PrepareHeldout(const RunSettings& run,
                          const std::string& eval_role,
                          TrainSummary* summary) {
  const TrainingData& data = run.data;
  const TrainOptions& options = run.options;
  SampleOptions heldout_options = run.sample_options;
  heldout_options.jitter = 0.0;
  heldout_options.augmentation.enabled = false;
  const std::vector<SampleRef> heldout_plan =
      PlanEvaluation(data, eval_role, options.eval_grasps, options.seed);
  HeldoutSet heldout;
  BuildSamples(data,
               heldout_plan.data(),
               static_cast<int>(heldout_plan.size()),
               heldout_options,
               options.seed,
               kHeldoutStream,
               0,
               run.threads,
               &heldout.samples);
  heldout.labels.assign(heldout.samples.label.begin(), heldout.samples.label.end());
  for (const SampleRef& r : heldout_plan)
    heldout.hard.push_back(data.objects[r.object].hard[r.grasp]);
  const LocalSetPlan local = PlanLocalSets(data, eval_role, options.local_sets, options.seed);
  BuildSamples(data,
               local.refs.data(),
               static_cast<int>(local.refs.size()),
               heldout_options,
               options.seed,
               kHeldoutStream + 1,
               0,
               run.threads,
               &heldout.local_samples);
  heldout.local_labels.assign(heldout.local_samples.label.begin(),
                              heldout.local_samples.label.end());
  heldout.local_set = local.set;
  heldout.local_set_count = local.set_count;
  summary->heldout_grasps = static_cast<int64_t>(heldout_plan.size());
  spdlog::info(
      "train: {} objects, {} positives, {} negatives; held-out ({}): {} objects, {} grasps, {} "
      "local sets ({} grasps)",
      summary->train_objects,
      static_cast<long long>(summary->train_positives),
      static_cast<long long>(summary->train_negatives),
      eval_role,
      summary->heldout_objects,
      heldout_plan.size(),
      local.set_count,
      local.refs.size());
  return heldout;
}

// Forward and backward of the `count` samples of the plan from `first`: the loss is scaled by the
// pass's share of its batch of `batch_count`, so that the passes' gradients add up to the batch's.
void TrainMicroBatch(const RunSettings& run,
                     GraspEvaluatorNet& net,
                     const std::vector<SampleRef>& plan,
                     int epoch,
                     size_t first,
                     size_t count,
                     size_t batch_count,
                     EpochSums* sums) {
  const TrainOptions& options = run.options;
  SampleBatch samples;
  BuildSamples(run.data,
               plan.data() + first,
               static_cast<int>(count),
               run.sample_options,
               options.seed,
               kTrainStream + static_cast<uint64_t>(epoch),
               first,
               run.threads,
               &samples);
  BatchTensors t = ToTensors(samples, options.network, run.threads, run.device);
  const NetworkOutput out = net->Forward(t.xyz, t.features, t.grouping, run.with_pose);
  const torch::Tensor bce = torch::binary_cross_entropy_with_logits(out.logit, t.label);
  torch::Tensor loss = options.bce_weight * bce;
  // Ranking pairs inside this pass (a pair cut by a pass boundary trains as two single samples):
  // log(1 + exp(l_negative − l_positive)), the logistic loss of ordering the pair.
  std::vector<int64_t> first_of_pair;
  for (size_t i = 0; i + 1 < count; ++i)
    if (plan[first + i].pair_next) first_of_pair.push_back(static_cast<int64_t>(i++));
  if (options.rank_weight > 0 && !first_of_pair.empty()) {
    const torch::Tensor index = torch::tensor(first_of_pair, torch::kLong).to(run.device);
    const torch::Tensor margin =
        out.logit.index_select(0, index + 1) - out.logit.index_select(0, index);
    const torch::Tensor rank = torch::softplus(margin);
    // Scaled so that the term's weight is per pair of the pass, like BCE's per sample.
    loss = loss + options.rank_weight * rank.sum() / static_cast<double>(count);
    sums->rank += rank.sum().item<double>();
    sums->pairs += static_cast<int64_t>(first_of_pair.size());
  }
  torch::Tensor rot, trans;
  if (run.with_pose) {
    rot = SymmetricRotationLoss(out.rotation6, t.rotation).mean();
    trans = (out.translation - t.translation).pow(2).sum(1).mean();
    loss = loss + options.rotation_weight * rot + options.translation_weight * trans;
  }
  (loss * (double(count) / double(batch_count))).backward();
  sums->bce += bce.item<double>() * count;
  if (run.with_pose) {
    sums->rot += rot.item<double>() * count;
    sums->trans += trans.item<double>() * count;
  }
  sums->correct += ((out.logit.detach() >= 0).to(torch::kFloat32) == t.label).sum().item<double>();
  sums->samples += static_cast<int64_t>(count);
}

// The training part of an epoch: one optimizer step per batch of the plan (micro-batches whose
// gradients add up), then the epoch's mean losses, train accuracy and speed into `m`.
void TrainOnPlan(const RunSettings& run,
                 GraspEvaluatorNet& net,
                 torch::optim::Adam& optimizer,
                 const std::vector<SampleRef>& plan,
                 int epoch,
                 EpochMetrics* m) {
  const TrainOptions& options = run.options;
  net->train();
  const auto epoch_start = std::chrono::steady_clock::now();
  ProgressBar bar(
      "epoch " + std::to_string(m->epoch) + "/" + std::to_string(options.epochs) + " samples",
      plan.size(),
      options.progress);
  EpochSums sums;
  const size_t total = plan.size();
  for (size_t begin = 0; begin < total; begin += options.batch_size) {
    const size_t batch_count = std::min<size_t>(options.batch_size, total - begin);
    if (batch_count < 2) break;  // batch-norm needs two samples
    optimizer.zero_grad();
    const std::vector<size_t> cuts = MicroBatchCuts(batch_count, options.micro_batch);
    // In a group, this rank runs a contiguous block of the step's micro-batches.
    const auto [mine_begin, mine_end] = run.group.PassRange(static_cast<int>(cuts.size()) - 1);
    for (size_t k = 0; k + 1 < cuts.size(); ++k) {
      const size_t count = cuts[k + 1] - cuts[k];
      if (static_cast<int>(k) >= mine_begin && static_cast<int>(k) < mine_end) {
        TrainMicroBatch(run, net, plan, epoch, begin + cuts[k], count, batch_count, &sums);
        run.group.KeepPassGradients(*net);
      }
      bar.Advance(count);
    }
    run.group.SumGradients(*net);
    optimizer.step();
  }
  bar.Finish();
  std::vector<double> totals{sums.bce,
                             sums.rot,
                             sums.trans,
                             sums.correct,
                             sums.rank,
                             static_cast<double>(sums.samples),
                             static_cast<double>(sums.pairs)};
  run.group.SumDoubles(&totals);
  sums = EpochSums{totals[0],
                   totals[1],
                   totals[2],
                   totals[3],
                   totals[4],
                   static_cast<int64_t>(totals[5]),
                   static_cast<int64_t>(totals[6])};
  m->samples = sums.samples;
  m->seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_start).count();
  m->samples_per_second = m->seconds > 0 ? m->samples / m->seconds : 0.0;
  const double n = std::max<double>(1.0, m->samples);
  m->bce = sums.bce / n;
  m->rotation = sums.rot / n;
  m->translation = sums.trans / n;
  m->rank = sums.pairs ? sums.rank / sums.pairs : 0.0;
  m->pairs = sums.pairs;
  m->loss = options.bce_weight * m->bce + options.rotation_weight * m->rotation +
            options.translation_weight * m->translation + options.rank_weight * sums.rank / n;
  m->train_accuracy = sums.correct / n;
}

// Held-out metrics with batch-norm folded, and the TNR among the held-out hard negatives.
void EvaluateHeldout(const RunSettings& run,
                     GraspEvaluatorNet& net,
                     const HeldoutSet& heldout,
                     EpochMetrics* m) {
  const int eval_micro = std::max(2, run.options.micro_batch);
  const std::vector<double> scores =
      PredictHeldout(net, heldout.samples, eval_micro, run.threads, run.device);
  m->heldout = ComputeBinaryMetrics(scores, heldout.labels);
  int64_t hard = 0, hard_rejected = 0;
  for (size_t i = 0; i < scores.size(); ++i) {
    if (!heldout.hard[i]) continue;
    ++hard;
    hard_rejected += scores[i] < 0.5;
  }
  m->heldout_hard_tnr = hard ? double(hard_rejected) / hard : 0.0;

  // At the reference TPR: the threshold from the held-out positives, the hard negatives of both
  // sets (a local set's negatives are perturbations, hard by definition).
  std::vector<double> positives, hard_negatives;
  for (size_t i = 0; i < scores.size(); ++i) {
    if (heldout.labels[i]) positives.push_back(scores[i]);
    if (heldout.hard[i]) hard_negatives.push_back(scores[i]);
  }
  if (heldout.local_samples.batch > 0) {
    const std::vector<double> local =
        PredictHeldout(net, heldout.local_samples, eval_micro, run.threads, run.device);
    for (size_t i = 0; i < local.size(); ++i)
      if (!heldout.local_labels[i]) hard_negatives.push_back(local[i]);
    m->heldout_local_auc =
        MeanGroupAuc(local, heldout.local_labels, heldout.local_set, heldout.local_set_count);
  }
  m->heldout_local_sets = heldout.local_set_count;
  m->heldout_hard_negatives = static_cast<int64_t>(hard_negatives.size());
  m->heldout_hard_tnr_at_tpr = TnrAtTpr(positives, hard_negatives, kReferenceTpr);
}

// One epoch (0-based `epoch`): its learning rate lr·lr_decay^epoch, training on its plan, the
// batch-norm recalibration on the same plan and the held-out metrics.
EpochMetrics RunEpoch(const RunSettings& run,
                      GraspEvaluatorNet& net,
                      torch::optim::Adam& optimizer,
                      const HeldoutSet& heldout,
                      int epoch) {
  const TrainOptions& options = run.options;
  EpochMetrics m;
  m.epoch = epoch + 1;
  m.lr = options.lr * std::pow(options.lr_decay, epoch);
  for (auto& group : optimizer.param_groups())
    static_cast<torch::optim::AdamOptions&>(group.options()).lr(m.lr);
  EpochMix mix;
  mix.hard_share = options.hard_negative_share;
  mix.pair_share = options.rank_weight > 0 ? options.pair_share : 0.0;
  mix.onpolicy_share = options.onpolicy_share;
  const std::vector<SampleRef> plan =
      PlanEpoch(run.data, mix, options.epoch_samples, options.seed, epoch);
  TrainOnPlan(run, net, optimizer, plan, epoch, &m);
  // Every rank recalibrates (the same passes, so the same statistics); rank 0 evaluates.
  RecalibrateBatchNorm(net,
                       run.data,
                       plan,
                       run.sample_options,
                       options,
                       epoch,
                       run.threads,
                       run.with_pose,
                       run.device);
  if (run.group.is_root()) EvaluateHeldout(run, net, heldout, &m);
  return m;
}

// The files derived from the last epoch's state: model.pt, metrics.csv and curve.png. Rewritten
// after every epoch and once more after a resume, so a run killed between its checkpoint and
// these files ends with them complete.
void WriteRunOutputs(const TrainOptions& options,
                     const RunOutputs& outputs,
                     GraspEvaluatorNet& net,
                     const std::vector<EpochMetrics>& history) {
  WriteModelFile(outputs.model_path,
                 net,
                 outputs.options_json,
                 outputs.gripper.name,
                 outputs.gripper.control_points);
  WriteMetricsCsv(options.output_dir + "/metrics.csv", history);
  WriteLearningCurve(options.output_dir + "/curve.png", history);
}

// The checkpoint of the epoch just finished (model, Adam state, history, resume key), then the
// files derived from it.
void WriteEpochFiles(const TrainOptions& options,
                     const RunOutputs& outputs,
                     GraspEvaluatorNet& net,
                     torch::optim::Adam& optimizer,
                     const std::vector<EpochMetrics>& history) {
  CheckpointInfo info;
  info.epoch = history.back().epoch;
  info.history_json = HistoryToJson(history);
  info.resume_key = outputs.resume_key;
  WriteCheckpoint(CheckpointPath(options.output_dir, info.epoch), *net, optimizer, info);
  WriteRunOutputs(options, outputs, net, history);
}

}  // namespace

void TrainOptions::Check() const {
  CheckOption(model == "stability" || model == "vae", "model", "stability or vae");
  vae.Check();
  data.Check();
  network.Check();
  augmentation.Check();
  distributed.Check();
  CheckOption(!distributed.enabled || model == "stability",
              "distributed",
              "false with --model vae (the VAE trains in one process)");
  CheckOption(model == "stability" || network.input_frame == "object",
              "input_frame",
              "object with --model vae (the VAE decodes grasps in the cloud's frame)");
  CheckOption(!output_dir.empty(), "output", "an output folder");
  CheckOption(threads >= 0, "threads", "0 (all cores) or a positive count");
  CheckOption(device == "cpu" || device == "cuda", "device", "cpu or cuda");
  CheckOption(epochs >= 1 && epochs <= 100000, "epochs", "1..100000");
  CheckOption(batch_size >= 2, "batch_size", "at least 2 (batch-norm)");
  CheckOption(micro_batch >= 2 && micro_batch <= batch_size,
              "micro_batch",
              "between 2 and batch_size (batch-norm needs 2 samples)");
  CheckOption(lr > 0 && lr < 1, "lr", "a learning rate in (0, 1)");
  CheckOption(lr_decay > 0 && lr_decay <= 1, "lr_decay", "a factor in (0, 1]");
  CheckOption(weight_decay >= 0, "weight_decay", "≥ 0");
  CheckOption(bce_weight >= 0 && rotation_weight >= 0 && translation_weight >= 0 &&
                  bce_weight + rotation_weight + translation_weight > 0,
              "bce_weight",
              "loss weights ≥ 0, not all 0");
  CheckOption(bce_weight > 0, "bce_weight", "> 0 (the success logit is what the model is for)");
  CheckOption(hard_negative_share >= 0 && hard_negative_share <= 1,
              "hard_negative_share",
              "a share in [0, 1]");
  CheckOption(epoch_samples >= 0, "epoch_samples", "≥ 0 (0: 2 × train positives)");
  CheckOption(eval_grasps >= 0, "eval_grasps", "≥ 0 (0: all held-out grasps)");
  CheckOption(local_sets >= 0, "local_sets", "≥ 0 (0: all held-out local sets)");
  CheckOption(pair_share >= 0 && pair_share <= 1, "pair_share", "a share in [0, 1]");
  CheckOption(onpolicy_share >= 0 && onpolicy_share <= 1, "onpolicy_share", "a share in [0, 1]");
  CheckOption(rank_weight >= 0, "rank_weight", "≥ 0 (0: no ranking pairs)");
  CheckOption(jitter >= 0 && jitter < 0.05, "jitter", "a noise σ in [0, 0.05) m");
  CheckOption(bn_recalibration_samples >= 0, "bn_recalibration_samples", "≥ 0 (0: off)");
}

void TrainOptions::Register(OptionRegistry* r) {
  r->Add("model", &model, "what to train: stability (the classifier) | vae (the grasp sampler)");
  vae.Register(r);
  data.Register(r);
  r->Add("output", &output_dir, "output folder (model.pt, checkpoints/, metrics.csv, curve.png)");
  r->Add("gripper", &gripper, "gripper config: a name in configs/grippers/ or a .json path");
  r->Add("seed", &seed, "seed of the initial weights and of every sample draw");
  r->Add("threads",
         &threads,
         "intra-op threads (0: all cores); 1 trains fastest per process here, more cores pay "
         "as --distributed ranks (docs/train.md)");
  r->Add("device", &device, "cpu or cuda (needs a CUDA build of libtorch)");
  r->Add("epochs", &epochs, "epochs to train (a resumed run continues up to this count)");
  r->Add("batch_size", &batch_size, "samples per optimizer step");
  r->Add("micro_batch", &micro_batch, "samples per forward/backward pass (gradients add up)");
  r->Add("lr", &lr, "Adam learning rate of the first epoch");
  r->Add("lr_decay", &lr_decay, "learning-rate factor per epoch");
  r->Add("weight_decay", &weight_decay, "Adam weight decay");
  r->Add("bce_weight", &bce_weight, "weight of the success BCE loss");
  r->Add("rotation_weight",
         &rotation_weight,
         "weight of the pose-reconstruction rotation loss (0: off)");
  r->Add("translation_weight", &translation_weight, "weight of the translation MSE (0: off)");
  r->Add(
      "hard_negative_share", &hard_negative_share, "share of an epoch's negatives that are hard");
  r->Add("rank_weight",
         &rank_weight,
         "weight of the ranking loss on pairs of one local set (positive above negative; 0: off)");
  r->Add(
      "pair_share",
      &pair_share,
      "share of an epoch's samples that are ranking pairs of a local set (with rank_weight > 0)");
  r->Add("onpolicy_share",
         &onpolicy_share,
         "share of an epoch's single negatives drawn from the on-policy negatives (--onpolicy)");
  r->Add("epoch_samples", &epoch_samples, "samples per epoch cap (0: 2 x train positives)");
  r->Add("eval_grasps", &eval_grasps, "held-out grasps evaluated per epoch (0: all)");
  r->Add("local_sets",
         &local_sets,
         "held-out local sets (a grasp and its mined perturbations) evaluated per epoch (0: all)");
  r->Add("jitter", &jitter, "per-point Gaussian noise sigma during training, m");
  r->Add("bn_recalibration_samples",
         &bn_recalibration_samples,
         "training samples re-estimating batch-norm statistics after each epoch (0: off)");
  r->Add("resume", &resume, "continue from the last checkpoint in the output folder");
  r->Add("progress", &progress, "show a progress bar");
  network.Register(r);
  augmentation.Register(r);
  distributed.Register(r);
}

TrainSummary Train(const TrainingData& data,
                   const TrainOptions& run_options,
                   const GripperModel& gripper) {
  run_options.Check();
  TrainingGroup group;
  if (run_options.distributed.enabled) {
    group = TrainingGroup::Join(ResolveGroupAddress(GroupEnvironment()), run_options.distributed);
    spdlog::info("train: rank {} of {} joined", group.rank(), group.size());
    group.CheckSameOnAllRanks(ResumeKey(run_options) + std::to_string(run_options.epochs) +
                                  std::to_string(run_options.resume),
                              "training options");
    // Each rank read the files itself: a node that sees other files would plan other epochs.
    group.CheckSameOnAllRanks(DataFingerprint(data), "training data (objects, grasps, labels)");
    const size_t passes =
        MicroBatchCuts(run_options.batch_size, run_options.micro_batch).size() - 1;
    if (group.is_root() && passes < static_cast<size_t>(group.size())) {
      spdlog::warn(
          "train: {} micro-batches per step for {} ranks: ranks {}..{} wait idle (raise "
          "--batch_size or lower --micro_batch)",
          passes,
          group.size(),
          passes,
          group.size() - 1);
    }
  }
  // Ranks other than 0 train quietly and write nothing.
  TrainOptions options = run_options;
  if (!group.is_root()) options.progress = false;
  if (options.model != "stability") {
    throw OptionError("option 'model': Train trains the stability classifier; got '" +
                      options.model + "' (TrainVae trains the VAE)");
  }
  KeepFreedMemoryInProcess();
  const auto start_time = std::chrono::steady_clock::now();
  const int threads = SetComputeThreads(options.threads);
  if (options.device == "cuda" && !torch::cuda::is_available()) {
    throw OptionError("option 'device': cuda requested but this libtorch has no usable CUDA");
  }
  const torch::Device device(options.device == "cuda" ? torch::kCUDA : torch::kCPU);
  const std::string eval_role = options.data.eval_split;
  TrainSummary summary = CheckTrainingData(data, eval_role);

  const RunOutputs outputs{options.output_dir + "/model.pt",
                           ModelOptionsJson(run_options),
                           ResumeKey(run_options),
                           gripper};
  if (group.is_root()) {
    CreateDirectories(options.output_dir + "/checkpoints");
    WriteFileAtomically(options.output_dir + "/train_options.json", OptionsToJson(run_options));
  }

  torch::manual_seed(options.seed);
  GraspEvaluatorNet net(options.network);
  net->to(device);
  torch::optim::Adam optimizer(
      net->parameters(), torch::optim::AdamOptions(options.lr).weight_decay(options.weight_decay));
  std::vector<EpochMetrics> history =
      ResumeFromCheckpoint(options, outputs.resume_key, group, net, optimizer, &summary);
  group.BroadcastModule(*net);  // the same start on every rank, whatever each one read
  if (group.is_root() && !history.empty()) WriteRunOutputs(options, outputs, net, history);

  const bool with_pose = options.rotation_weight > 0 || options.translation_weight > 0;
  const RunSettings run{
      data, options, TrainingSampleOptions(options, gripper), threads, device, with_pose, group};
  const HeldoutSet heldout =
      group.is_root() ? PrepareHeldout(run, eval_role, &summary) : HeldoutSet();
  for (int epoch = static_cast<int>(history.size()); epoch < options.epochs; ++epoch) {
    history.push_back(RunEpoch(run, net, optimizer, heldout, epoch));
    if (!group.is_root()) continue;
    LogEpoch(history.back(), options.epochs);
    WriteEpochFiles(options, outputs, net, optimizer, history);
  }
  // The others end when rank 0 has written the last epoch's files, so a job's tasks end together.
  group.Barrier();
  summary.history = history;
  summary.model_path = outputs.model_path;
  summary.rank = group.rank();
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  return summary;
}

TrainSummary RunTrain(const TrainOptions& options) {
  options.Check();
  const GripperModel gripper = LoadGripper(ResolveGripperPath(options.gripper));
  std::vector<std::string> skipped;
  const TrainingData data = LoadTrainingData(options.data, &skipped);
  for (const std::string& s : skipped) spdlog::warn("skipped {}", s);
  TrainSummary summary = Train(data, options, gripper);
  summary.skipped_objects = skipped;
  if (summary.rank != 0) return summary;  // rank 0 reports for the group
  WriteTrainSummary(options.output_dir + "/train_summary.json", summary, options.data.eval_split);
  if (!summary.history.empty()) {
    const EpochMetrics& last = summary.history.back();
    spdlog::info(
        "gf-train: {} after {} epochs: held-out ({}, {} grasps of {} objects) balanced accuracy "
        "{:.3f}, TPR {:.3f}, TNR {:.3f} (hard negatives {:.3f}; at TPR 0.8 {:.3f}), ROC-AUC "
        "{:.3f}, "
        "local AUC {:.3f}; {:.0f} samples/s; {:.1f} s",
        summary.model_path,
        last.epoch,
        options.data.eval_split,
        static_cast<long long>(summary.heldout_grasps),
        summary.heldout_objects,
        last.heldout.balanced_accuracy,
        last.heldout.tpr,
        last.heldout.tnr,
        last.heldout_hard_tnr,
        last.heldout_hard_tnr_at_tpr,
        last.heldout.roc_auc,
        last.heldout_local_auc,
        last.samples_per_second,
        summary.seconds);
  }
  return summary;
}

}  // namespace gf
