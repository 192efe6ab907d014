// The 6-DoF GraspNet grasp sampler as a conditional VAE (internal to gf_train: includes torch).
//
// One PointNet++ backbone (the evaluator's set abstractions and trunk, train/pointnet2.h) encodes
// the observed object cloud, mean-centred (the frame the stability network uses,
// train/training_data.h), into a feature h. Encoder q(z | cloud, grasp): an MLP over [h, the
// grasp's control points] → μ and log σ² of a `latent`-dimensional code. Decoder p(grasp | cloud,
// z): an MLP over [h, z] → a unit quaternion (w, x, y, z) and the position of the gripper's
// `anchor` (the centroid of its control points, between the fingers: near the object, and easier
// to place than the hand's base 10 cm behind it); the grasp's translation follows.
//
// Why the grasp and the code join after the backbone, not as extra points and per-point features
// as in 6-DoF GraspNet: measured on make demo's data, that network (encoder over cloud + control
// points, decoder over cloud + z) collapsed to the prior on this machine's budget (KL 0.12 nats
// after 18k samples even with the KL weight at 1e-4; control-point error stuck at 11.6 cm, the
// error of ignoring the grasp): 6 gripper points among hundreds reach the head only faintly through
// grouping and max-pools (the stability network's pose head, which reads them that way, is still
// ~50° off after 8 study epochs). Joined late, one backbone pass serves every grasp of a cloud, so
// a training step sees many grasps per cloud and sampling 200 grasps costs one pass.
//
// Training maximises the ELBO: the control-point error (mean distance of the gripper's control
// points, the smaller of the grasp and its 180° turn about the approach axis, the same grasp for a
// two-finger gripper) plus a weighted KL(q ‖ N(0, I)). Sampling decodes z ~ N(0, I).
#pragma once

#include "train/network_options.h"
#include "train/pointnet2.h"

#include <Eigen/Core>
#include <torch/torch.h>

#include <vector>

namespace gf {

struct VaeCode {
  torch::Tensor mu;       // [G, latent]
  torch::Tensor log_var;  // [G, latent]
};

struct VaeGrasp {
  torch::Tensor quaternion;   // [G, 4] unit, (w, x, y, z)
  torch::Tensor translation;  // [G, 3] m, grasp origin, centred frame
};

class GraspVaeNetImpl : public torch::nn::Module {
 public:
  // anchor: the point of the grasp frame whose position the decoder predicts; controls: how many
  // control points the encoder takes.
  GraspVaeNetImpl(const NetworkOptions& network,
                  int latent,
                  const Eigen::Vector3d& anchor,
                  int controls);

  // cloud_xyz: [B, N, 3] centred clouds; grouping of those points → h [B, fc]. `folded` (from
  // Folded(), eval only) replaces the backbone's linear + batch-norm pairs.
  torch::Tensor EmbedClouds(const torch::Tensor& cloud_xyz,
                            const Grouping& grouping,
                            const std::vector<FoldedLinear>* folded = nullptr);
  // h: [G, fc] (the feature of each grasp's cloud); control_xyz: [G, controls, 3] the grasp's
  // control points in the centred frame.
  VaeCode Encode(const torch::Tensor& h, const torch::Tensor& control_xyz);
  // h: [G, fc]; z: [G, latent].
  VaeGrasp Decode(const torch::Tensor& h, const torch::Tensor& z);

  std::vector<FoldedLinear> Folded() const { return backbone_->FoldedLayers(); }
  const NetworkOptions& network() const { return network_; }
  int latent() const { return latent_; }
  Eigen::Vector3d anchor() const;

 private:
  NetworkOptions network_;
  int latent_ = 2;
  int controls_ = 6;
  torch::Tensor anchor_;  // [3], a buffer (saved with the parameters)
  GraspEvaluatorNet backbone_{nullptr};
  torch::nn::Sequential encoder_{nullptr}, decoder_{nullptr};
};
TORCH_MODULE(GraspVaeNet);

// [G, 4] unit quaternions (w, x, y, z) → [G, 3, 3] rotation matrices.
torch::Tensor RotationFromQuaternion(const torch::Tensor& q);

// Per grasp: the mean distance (m) between the control points (control: [C, 3], grasp frame)
// placed by the predicted grasp and by the target (R [G, 3, 3], t [G, 3]), the smaller of the
// target and its 180° turn about the approach (z) axis.
torch::Tensor ControlPointError(const VaeGrasp& predicted,
                                const torch::Tensor& target_rotation,
                                const torch::Tensor& target_translation,
                                const torch::Tensor& control);

// The centroid of a gripper's control points (the VAE's anchor).
Eigen::Vector3d ControlPointCentroid(const std::vector<Eigen::Vector3d>& control_points);

// Per grasp KL(N(μ, σ²) ‖ N(0, I)), nats.
torch::Tensor KlDivergence(const VaeCode& code);

// Grasps decoded from `codes` (count·latent numbers, row-major) on the cloud cloud_F (resampled to
// the network's cloud_points as StabilityEvaluator does, mean-centred), returned as T_F_grasp; one
// backbone pass with batch-norm folded (eval mode, no gradients).
std::vector<Eigen::Matrix4d> DecodeGraspsOnCloud(GraspVaeNet& net,
                                                 const std::vector<FoldedLinear>& folded,
                                                 const std::vector<Eigen::Vector3f>& cloud_F,
                                                 const std::vector<float>& codes);

}  // namespace gf
