// gf-train --model vae: the 6-DoF GraspNet grasp sampler (train/grasp_vae.h), trained on the
// positive grasps of the train objects with their rendered clouds.
//
// Per epoch: every train positive once (mined positives included), shuffled, keyed by (seed,
// epoch), capped at epoch_samples; mini-batches of batch_size in micro-batches whose gradients add
// up; the network input is the stability network's (train/training_data.h: jitter and rigid
// augmentation, the cloud mean-centred); the reparameterisation noise of sample i is keyed by
// (seed, epoch, i). Loss: mean control-point error (m) + β·KL, β annealed (VaeOptions). After the
// epoch, on the held-out objects (eval_split): the reconstruction error and KL of up to
// eval_grasps held-out positives (z = μ), and the precision and coverage of eval_samples grasps
// decoded from the prior (VaeOptions).
//
// Output folder as for the classifier: train_options.json, checkpoints/epoch_NNN.pt (--resume),
// metrics.csv, curve.png, model.pt (format graspflow-grasp-vae; gf-refine --vae_model loads it,
// train/grasp_vae_sampler.h), train_summary.json.
#pragma once

#include "train/trainer.h"

#include <cstdint>
#include <string>
#include <vector>

namespace gf {

struct VaeEpochMetrics {
  int epoch = 0;  // 1-based
  double lr = 0.0;
  double beta = 0.0;  // the KL weight at the epoch's end
  int64_t samples = 0;
  double loss = 0.0;            // means over the epoch's samples
  double reconstruction = 0.0;  // m, mean control-point error
  double kl = 0.0;              // nats
  double heldout_reconstruction = 0.0;
  double heldout_kl = 0.0;
  double precision = 0.0;  // share of prior samples near a held-out positive
  double coverage = 0.0;   // share of held-out positives near a prior sample
  int64_t heldout_grasps = 0;
  double seconds = 0.0;
  double samples_per_second = 0.0;
};

struct VaeTrainSummary {
  std::vector<VaeEpochMetrics> history;
  std::string model_path;
  int train_objects = 0;
  int heldout_objects = 0;
  int64_t train_positives = 0;
  int resumed_from_epoch = 0;
  std::vector<std::string> skipped_objects;
  double seconds = 0.0;
};

// Reads the data (options.data), trains the VAE and writes the summary; options.model is "vae".
VaeTrainSummary RunTrainVae(const TrainOptions& options);
// Trains on in-memory data (data options other than eval_split are ignored).
VaeTrainSummary TrainVae(const TrainingData& data,
                         const TrainOptions& options,
                         const GripperModel& gripper);

// Share of `samples` within (translation, angle) of some grasp in `reference`, and share of
// `reference` with a sample that close; the 180° turn about the approach axis is the same grasp.
struct SampleMatch {
  double precision = 0.0;
  double coverage = 0.0;
};
SampleMatch MatchGrasps(const std::vector<Eigen::Matrix4d>& samples,
                        const std::vector<Eigen::Matrix4d>& reference,
                        double translation,
                        double angle);

// Files written beside the VAE model (train/vae_report.cc).
void WriteVaeMetricsCsv(const std::string& path, const std::vector<VaeEpochMetrics>& history);
void WriteVaeLearningCurve(const std::string& path, const std::vector<VaeEpochMetrics>& history);
std::string VaeHistoryToJson(const std::vector<VaeEpochMetrics>& history);
std::vector<VaeEpochMetrics> VaeHistoryFromJson(const std::string& json, const std::string& where);
void WriteVaeTrainSummary(const std::string& path, const VaeTrainSummary& summary);

}  // namespace gf
