// The training loader: objects with their rendered clouds and labelled grasps, balanced epochs and
// network inputs built on the fly (torch-free).
//
// Split by object: the manifest's "train" objects train; the held-out metrics use the "test"
// objects, or — for tuning, so that no choice ever looks at test objects — a validation set carved
// out of the train objects (`eval_split validation`, the first `validation_per_category` train
// objects of each category in the order of a hash of their id; the test objects are then not even
// read).
//
// A hard negative is a negative that was simulated and lost (reason lost_closing / lost_shaking) or
// a perturbation of another grasp (source perturbed, e.g. mined by augment); easy ones are the
// collisions, empty closings and far negatives.
#pragma once

#include "core/options.h"
#include "train/rigid_augmentation.h"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace gf {

struct TrainingObject {
  std::string id;
  std::string category;
  std::string role;                                  // "train", "validation" or "test"
  std::vector<std::vector<Eigen::Vector3f>> clouds;  // fused observations, object frame
  std::vector<Eigen::Matrix4d> T_obj_grasp;
  std::vector<uint8_t> label;  // 1 = success
  std::vector<uint8_t> hard;   // 1 = hard negative (only for label 0)
  // Local sets: a labelled grasp and the perturbations mined from it. Per grasp, the index of the
  // set's parent grasp (the parent itself for the parent), −1 outside any set; empty: no sets.
  std::vector<int32_t> local_set;
  // 1 = an on-policy grasp (gf-evaluate --training_output); empty: none.
  std::vector<uint8_t> on_policy;
  bool IsMined(size_t g) const {
    return !local_set.empty() && local_set[g] >= 0 && local_set[g] != static_cast<int32_t>(g);
  }
};

struct TrainingData {
  std::vector<TrainingObject> objects;
  int64_t Count(const std::string& role, int label) const;  // grasps of that role and label
  int ObjectCount(const std::string& role) const;
};

struct DataOptions {
  std::string objects_dir = "objects";            // manifest.json (split by object)
  std::string grasps_dir = "grasps";              // <id>.h5 from gf-datagen or ACRONYM
  std::string observations_dir = "observations";  // <id>.h5 from gf-datasets render
  std::string mined_dir;  // optional <id>.h5 of mined grasps (augment), used for train objects
  // Optional <id>.h5 of grasps mined on the held-out objects: only for the held-out local-set
  // metrics (hard-negative TNR at a fixed TPR, AUC within local sets); never trained on.
  std::string heldout_mined_dir;
  // Optional <id>.h5 of on-policy grasps (gf-evaluate --training_output on train objects): the
  // samplers' and the flow's own grasps, labelled by the judge; read for train objects only (not
  // for validation ones).
  std::string onpolicy_dir;
  std::string eval_split = "test";  // "test" or "validation"
  int validation_per_category = 1;
  void Check() const;
  void Register(OptionRegistry* registry);
};

// Reads the manifest, grasp and observation files. Objects without a grasp or observation file are
// skipped and named in `skipped` ("id: reason"); malformed files throw InputError naming the file.
TrainingData LoadTrainingData(const DataOptions& options, std::vector<std::string>* skipped);

// One sample: grasp `grasp` of object `object`. `pair_next`: this sample (a positive) and the
// next one (a negative of the same local set) form a ranking pair; they share their cloud, point
// subset, augmentation and jitter (BuildSamples), so only the grasp differs.
struct SampleRef {
  int32_t object = 0;
  int32_t grasp = 0;
  uint8_t pair_next = 0;
};

// What an epoch is made of.
struct EpochMix {
  double hard_share = 0.3;      // of the single negatives, drawn from the hard ones (the rest easy)
  double pair_share = 0.0;      // of the positives (and as many negatives) drawn as ranking pairs
  double onpolicy_share = 0.0;  // of the single negatives, drawn from the on-policy negatives
};

// A balanced epoch over the train objects: every positive once, as many negatives (shares of them
// from the on-policy and the hard negatives, the rest from the easy ones; with replacement),
// shuffled; truncated to `max_samples` when > 0. Keyed by (seed, epoch). With pair_share > 0, that
// share of the positives and as many negatives are instead drawn as ranking pairs
// (SampleRef::pair_next) from the train objects' local sets with both labels: a positive then a
// negative of the same set, adjacent; the size and balance hold.
std::vector<SampleRef> PlanEpoch(
    const TrainingData& data, const EpochMix& mix, int64_t max_samples, uint64_t seed, int epoch);

// The held-out set: all grasps of the evaluation objects except mined ones, or — when there are
// more than `max_grasps` (> 0) — up to max_grasps / 2 positives and as many negatives drawn without
// replacement, keyed by seed. Sorted by (object, grasp).
std::vector<SampleRef> PlanEvaluation(const TrainingData& data,
                                      const std::string& role,
                                      int64_t max_grasps,
                                      uint64_t seed);

// Held-out local sets: up to `max_sets` (> 0; 0: all) sets of the `role` objects that hold a
// positive and a negative, drawn keyed by seed, every member of each. set[i] numbers the set of
// refs[i] (0, 1, ...).
struct LocalSetPlan {
  std::vector<SampleRef> refs;
  std::vector<int> set;
  int set_count = 0;
};
LocalSetPlan PlanLocalSets(const TrainingData& data,
                           const std::string& role,
                           int max_sets,
                           uint64_t seed);

// How a sample becomes network input.
struct SampleOptions {
  int cloud_points = 512;
  double jitter = 0.0;  // m, Gaussian noise per point coordinate, clipped at 3σ
  RigidAugmentationOptions augmentation;
  std::vector<Eigen::Vector3d> control_points;  // gripper frame
  bool grasp_frame = false;                     // NetworkOptions::input_frame == "grasp"
};

// Network inputs of `count` samples, row-major: xyz[b][p][k] with the cloud_points object points
// then the control points, in the network's frame (WriteNetworkInput); the pose targets are the
// grasp's pose in that frame.
struct SampleBatch {
  int batch = 0;
  int points = 0;
  std::vector<float> xyz;          // batch·points·3
  std::vector<float> features;     // batch·points: 1 object, 0 gripper
  std::vector<float> label;        // batch
  std::vector<float> rotation;     // batch·9, row-major R of the centred grasp
  std::vector<float> translation;  // batch·3
};

// Sample i uses Rng(seed, stream, first_index + i): the observation, the point subset, the rigid
// augmentation and the jitter, so a batch never depends on the threads or on earlier batches. The
// second sample of a ranking pair uses its partner's key.
void BuildSamples(const TrainingData& data,
                  const SampleRef* refs,
                  int count,
                  const SampleOptions& options,
                  uint64_t seed,
                  uint64_t stream,
                  uint64_t first_index,
                  int threads,
                  SampleBatch* batch);

class Rng;
// `count` points of `cloud`: a random subset without repeats when it has enough, otherwise all of
// them (shuffled) plus random repeats.
std::vector<Eigen::Vector3f> ResampleCloud(const std::vector<Eigen::Vector3f>& cloud,
                                           int count,
                                           Rng& rng);

// Gaussian noise of σ `sigma` on every coordinate, clipped at 3σ (nothing when sigma is 0).
void AddJitter(double sigma, Rng& rng, std::vector<Eigen::Vector3f>* cloud);

// A cloud as the trained networks take it at inference: `count` points (as is when it has exactly
// that many, else ResampleCloud keyed by the cloud's size, so the same cloud always gives the same
// subset), mean-centred into xyz (count·3 floats). Returns the mean it subtracted.
Eigen::Vector3d CentredNetworkCloud(const std::vector<Eigen::Vector3f>& cloud_F,
                                    int count,
                                    float* xyz);

// Fills one sample's xyz/features from a cloud already resampled and a grasp T_F_grasp in the
// cloud's frame F, and returns the grasp's pose in the network's frame (the pose head's target).
// Object frame (grasp_frame false): F shifted to the cloud's mean, control points moved by the
// grasp. Grasp frame: the cloud as the gripper sees it, T_grasp_F · p, the control points as they
// are (the target is then the identity).
Eigen::Matrix4d WriteNetworkInput(const std::vector<Eigen::Vector3f>& cloud,
                                  const Eigen::Matrix4d& T_F_grasp,
                                  const std::vector<Eigen::Vector3d>& control_points,
                                  bool grasp_frame,
                                  float* xyz,
                                  float* features);

}  // namespace gf
