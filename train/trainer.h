// gf-train: the stability classifier p(success | grasp, observed cloud), trained in libtorch.
//
// RunTrain reads the object set, grasp and observation files (train/training_data.h) and calls
// Train, which tests call directly with in-memory data. Per epoch: a balanced, shuffled plan of
// samples (every train positive once, as many negatives, a share of them hard), mini-batches of
// `batch_size` split into `micro_batch`-sized forward/backward passes whose gradients add up
// (batch-norm statistics are per micro-batch, "ghost" batch-norm, which keeps activations in
// cache), Adam with lr · lr_decay^epoch, then the held-out metrics with batch-norm folded. Loss:
// bce_weight·BCE + rotation_weight·min over the gripper's two symmetric poses of ‖R̂ − R‖²_F (6-D
// rotation representation) + translation_weight·MSE(t̂, t) (m²); a zero weight disables a term.
//
// Output folder: train_options.json, checkpoints/epoch_NNN.pt after every epoch (model, Adam state,
// history), metrics.csv and curve.png (rewritten every epoch), model.pt (the latest model with its
// configuration embedded: what refine loads, train/stability_evaluator.h), train_summary.json.
// `--resume` continues from the last checkpoint; every random draw is keyed by (seed, epoch,
// sample), so a resumed run repeats the uninterrupted one (within floating-point tolerance).
#pragma once

#include "core/options.h"
#include "train/distributed.h"
#include "train/metrics.h"
#include "train/network_options.h"
#include "train/rigid_augmentation.h"
#include "train/training_data.h"
#include "train/vae_options.h"

#include <cstdint>
#include <string>
#include <vector>

namespace gf {

struct GripperModel;

struct TrainOptions {
  // "stability": the classifier (Train); "vae": the grasp sampler (TrainVae, train/vae_trainer.h),
  // trained on the positives with the same data, batches, optimizer, resume and files; the loss
  // weights and hard-negative share are the classifier's only.
  std::string model = "stability";
  VaeOptions vae;
  DataOptions data;
  std::string output_dir = "model";
  std::string gripper = "franka_panda";  // a name in configs/grippers/ or a .json path
  uint64_t seed = 0;
  // libtorch intra-op threads and the sample builder (0: all cores). One, because the networks'
  // operators are small: on the 2-core machine of docs/train.md one process trains at 861
  // samples/s with one thread and 440 with two. More cores pay as ranks (--distributed).
  int threads = 1;
  std::string device = "cpu";  // "cpu" or "cuda" (when libtorch was built with CUDA)
  int epochs = 4;
  int batch_size = 32;
  int micro_batch = 16;  // samples per forward/backward pass (≤ batch_size)
  double lr = 1e-3;
  double lr_decay = 0.85;  // lr of epoch e (from 0): lr · lr_decay^e
  double weight_decay = 0.0;
  double bce_weight = 0.85;
  double rotation_weight = 0.149;
  double translation_weight = 0.001;
  double hard_negative_share = 0.0;  // of the single negatives of an epoch (pairs hold hard ones)
  // Ranking pairs: a share of an epoch's samples drawn as (positive, negative) pairs of one local
  // set of the mined data (a grasp and its perturbations), with the same cloud and augmentation,
  // and rank_weight · log(1 + exp(l₋ − l₊)) per pair added to the loss (0: no pairs). The
  // neighbourhood of a grasp is where refinement moves; BCE alone learns near-vs-far.
  double rank_weight = 1.0;
  double pair_share = 0.8;
  // Share of an epoch's single negatives drawn from the on-policy negatives (data.onpolicy_dir:
  // the samplers' and the flow's grasps the judge found unstable); 0: they join the hard ones.
  double onpolicy_share = 0.2;
  int64_t epoch_samples = 0;   // cap per epoch (0: 2 × train positives)
  int64_t eval_grasps = 4000;  // cap of the held-out set (balanced when capped)
  // Held-out local sets (a grasp and its mined perturbations, data.mined_dir for validation
  // objects, data.heldout_mined_dir for test ones) evaluated per epoch (0: all of them).
  int local_sets = 300;
  double jitter = 0.001;  // m, σ of the per-point noise (training only)
  // After each epoch, batch-norm running statistics are re-estimated (cumulative average over this
  // many training samples, forward only) so that evaluation uses statistics of the final weights,
  // not a lagging average over the epoch (0: keep the running averages).
  int64_t bn_recalibration_samples = 1024;
  bool resume = false;
  bool progress = true;
  // Several processes (train/distributed.h): micro-batches dealt to the ranks, gradients summed;
  // rank 0 evaluates and writes every file.
  DistributedOptions distributed;
  NetworkOptions network;
  RigidAugmentationOptions augmentation;
  void Check() const;
  void Register(OptionRegistry* registry);
};

struct EpochMetrics {
  int epoch = 0;  // 1-based
  double lr = 0.0;
  int64_t samples = 0;
  double loss = 0.0;  // means over the epoch's samples
  double bce = 0.0;
  double rotation = 0.0;
  double translation = 0.0;
  double rank = 0.0;            // mean ranking loss per pair (0 without pairs)
  int64_t pairs = 0;            // ranking pairs trained on
  double train_accuracy = 0.0;  // of the training-mode forward passes
  BinaryMetrics heldout;
  double heldout_hard_tnr = 0.0;  // TNR among the held-out hard negatives (0 when there are none)
  // The same at the threshold where the held-out TPR is kReferenceTpr (0.8), over the held-out
  // hard negatives and the local sets' negatives.
  double heldout_hard_tnr_at_tpr = 0.0;
  double heldout_local_auc = 0.5;      // mean ROC-AUC within the held-out local sets
  int heldout_local_sets = 0;          // local sets evaluated
  int64_t heldout_hard_negatives = 0;  // hard negatives behind heldout_hard_tnr_at_tpr
  double seconds = 0.0;                // training part of the epoch
  double samples_per_second = 0.0;
};

// The TPR at which the held-out hard-negative TNR is reported (issue 16's target: TNR ≥ 0.7 there).
constexpr double kReferenceTpr = 0.8;

struct TrainSummary {
  std::vector<EpochMetrics> history;
  std::string model_path;
  int train_objects = 0;
  int heldout_objects = 0;
  int64_t train_positives = 0;
  int64_t train_negatives = 0;
  int64_t heldout_grasps = 0;
  int resumed_from_epoch = 0;  // 0: fresh start
  int rank = 0;                // of this process in its training group (only rank 0 evaluates)
  std::vector<std::string> skipped_objects;
  double seconds = 0.0;
};

// Reads the data, trains, prints a summary (held-out metrics per epoch) and returns it.
TrainSummary RunTrain(const TrainOptions& options);
// Trains on in-memory data (data options are ignored).
TrainSummary Train(const TrainingData& data,
                   const TrainOptions& options,
                   const GripperModel& gripper);

// Helpers both trainers share (train/train_report.cc).
// <output_dir>/checkpoints/epoch_NNN.pt, and the last epoch with a checkpoint there (0: none).
std::string CheckpointPath(const std::string& output_dir, int epoch);
int LastCheckpoint(const std::string& output_dir);
// Micro-batch boundaries of a batch; a lone last sample joins the previous pass (batch-norm needs
// 2).
std::vector<size_t> MicroBatchCuts(size_t batch_count, int micro_batch);

// Files written beside the model (train/train_report.cc).
void WriteMetricsCsv(const std::string& path, const std::vector<EpochMetrics>& history);
void WriteLearningCurve(const std::string& path, const std::vector<EpochMetrics>& history);
std::string HistoryToJson(const std::vector<EpochMetrics>& history);
void WriteTrainSummary(const std::string& path,
                       const TrainSummary& summary,
                       const std::string& eval_split);
std::vector<EpochMetrics> HistoryFromJson(const std::string& json, const std::string& where);

// Options that change what a run computes (not folders, threads, device, epochs or display), as
// JSON: a checkpoint is resumed only when these match.
std::string ResumeKey(const TrainOptions& options);
// The options embedded in model.pt: the run's, less the flags that drive the run rather than the
// training (resume, progress), so that a resumed run writes the model file of an uninterrupted one
// byte for byte. train_options.json keeps them as they were.
std::string ModelOptionsJson(const TrainOptions& options);

}  // namespace gf
