// The trained stability classifier p(success | grasp, observed cloud), as refine and evaluate use
// it.
//
// Torch-free on purpose (pimpl): stages that only evaluate a model include this header and link
// gf_train, without compiling libtorch headers. The model file is the one gf-train writes
// (<output>/model.pt); its network and gripper configuration are embedded, so Load needs no flags.
//
// Inference runs the network in eval mode with every batch-norm folded into the preceding linear
// layer, in micro-batches sized to stay in cache. Evaluate is const and keeps no mutable state, so
// one evaluator may be shared by several threads.
//
// Threads: the micro-batches are spread over `threads()` workers, each running libtorch in its own
// thread. Run libtorch's intra-op pool at one thread (train/compute_threads.h,
// SetComputeThreads(1)) as refine does: with more, an operator splits its sums by the pool's size,
// so the logits change in the 7th digit with the thread count, and the grasps a seed gives change
// with them (the ranking of near-equal grasps, the VAE's samples). Single-threaded operators are
// also faster here (docs/ train.md: 2,702 against 1,837 grasps/s).
#pragma once

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace gf {

class StabilityEvaluator {
 public:
  // Loads a model saved by gf-train (a model.pt file, or the folder holding it). Throws InputError
  // naming the file when it is missing, not a gf-train model or inconsistent.
  static std::unique_ptr<StabilityEvaluator> Load(const std::string& model_path);
  ~StabilityEvaluator();
  StabilityEvaluator(const StabilityEvaluator&) = delete;
  StabilityEvaluator& operator=(const StabilityEvaluator&) = delete;

  // The gripper the model was trained for ("franka_panda"); its control points are embedded.
  const std::string& gripper_name() const;
  // Object points the network takes (the cloud is resampled to this count).
  int cloud_points() const;
  // The options JSON of the training run (network sizes, losses, data), for reports.
  const std::string& config_json() const;

  // cloud_F: the object's points in some frame F; T_F_grasp: grasps in the same frame (ACRONYM /
  // 6-DoF GraspNet Panda grasp frame, approach +z, closing along x).
  // The cloud is resampled to cloud_points() deterministically (used as is when it has exactly
  // cloud_points() points, else a fixed-seed random subset, or all points plus fixed-seed repeats
  // when it has fewer), then mean-centred, the grasps shifted by the
  // same mean. Returns p(success) per grasp. If dlogit_dT is not null, fills
  // d logit / d (entries of the top 3×4 block of T_F_grasp, row-major) per grasp, by autograd
  // through the gripper's control points (the sampling and grouping indices are held fixed).
  // Throws std::invalid_argument for an empty or non-finite cloud or a non-finite grasp.
  std::vector<double> Evaluate(const std::vector<Eigen::Vector3f>& cloud_F,
                               const std::vector<Eigen::Matrix4d>& T_F_grasp,
                               std::vector<Eigen::Matrix<double, 3, 4>>* dlogit_dT = nullptr) const;
  // The same, returning the network's logit log(p / (1 − p)) itself: the flow works on logits, and
  // one rebuilt from a float32 probability saturates (p rounds to 1 above a logit of ~16).
  std::vector<double> EvaluateLogits(
      const std::vector<Eigen::Vector3f>& cloud_F,
      const std::vector<Eigen::Matrix4d>& T_F_grasp,
      std::vector<Eigen::Matrix<double, 3, 4>>* dlogit_dT = nullptr) const;

  // Grasps per internal forward pass (default: sized from the network so activations stay in
  // L2/L3).
  int micro_batch() const;
  void set_micro_batch(int grasps);
  // Workers over the micro-batches (default 1); the logits do not depend on it.
  int threads() const;
  void set_threads(int threads);

  struct Impl;

 private:
  explicit StabilityEvaluator(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace gf
