// The PointNet++ grasp evaluator as a libtorch module (internal to gf_train: includes torch).
//
// Tensors are channels-last: a set of points is [rows, channels], so every shared-MLP layer is one
// GEMM (torch::linear) and batch-norm runs over rows. The grouping indices (farthest-point sampling
// and ball query, train/point_sampling.h) are computed on the CPU from the coordinate values before
// the forward pass, so the coordinates stay differentiable (gathers) while the indices are fixed.
//
// First layer of each set abstraction: W·[p_j − c, f_j] + b = (W·[p_j, f_j]) − W_xyz·c + b, so the
// layer runs once per point and once per centroid and the results are gathered, instead of once per
// grouped point (exact, 8–32× fewer FLOPs for that layer; CountForwardFlops reports both counts).
//
// Inference folds every batch-norm into its linear layer (FoldedLayers), leaving GEMM + ReLU.
#pragma once

#include "train/network_options.h"

#include <torch/torch.h>

#include <vector>

namespace gf {

// Indices for one batch, int64 on the CPU, already offset into the flattened batch (row b·N + i).
struct Grouping {
  torch::Tensor sa1_centroids;  // [B·S1] rows of the input points
  torch::Tensor sa1_ball;       // [B·S1·K1] rows of the input points
  torch::Tensor sa2_centroids;  // [B·S2] rows of the S1 centroids
  torch::Tensor sa2_ball;       // [B·S2·K2] rows of the S1 centroids
};

// FPS and ball query of both levels for `batch` clouds of `points` points (xyz: batch·points·3
// floats), parallel over clouds.
Grouping ComputeGrouping(
    const float* xyz, int batch, int points, const NetworkOptions& options, int threads);

struct NetworkOutput {
  torch::Tensor logit;        // [B]
  torch::Tensor rotation6;    // [B, 6] (undefined when not requested)
  torch::Tensor translation;  // [B, 3]
};

// A linear layer with batch-norm folded in: y = x·Wᵀ + b.
struct FoldedLinear {
  torch::Tensor weight;
  torch::Tensor bias;
};

class GraspEvaluatorNetImpl : public torch::nn::Module {
 public:
  // `point_features`: feature channels per input point (the evaluator's 1: object or gripper; the
  // grasp VAE's decoder takes its latent code there). Without `heads` the module is the PointNet++
  // backbone alone (Embed), as the grasp VAE uses it (train/grasp_vae.h).
  explicit GraspEvaluatorNetImpl(const NetworkOptions& options,
                                 int point_features = 1,
                                 bool heads = true);

  // xyz: [B, N, 3] (N = cloud_points + control points); features: [B, N, 1]. In training mode
  // batch-norm uses the batch statistics. `folded` (from FoldedLayers, eval only) replaces every
  // linear + batch-norm pair.
  NetworkOutput Forward(const torch::Tensor& xyz,
                        const torch::Tensor& features,
                        const Grouping& grouping,
                        bool with_pose,
                        const std::vector<FoldedLinear>* folded = nullptr);

  // The trunk feature [B, fc] of the three set abstractions and the trunk FC (Forward's heads read
  // it). features: [B, N, point_features].
  torch::Tensor Embed(const torch::Tensor& xyz,
                      const torch::Tensor& features,
                      const Grouping& grouping,
                      const std::vector<FoldedLinear>* folded = nullptr);

  // Linear layers with their batch-norm (running statistics) folded in, detached, in layer order.
  std::vector<FoldedLinear> FoldedLayers() const;

  const NetworkOptions& options() const { return options_; }

 private:
  struct Layer {
    torch::nn::Linear linear{nullptr};
    torch::nn::BatchNorm1d norm{nullptr};  // null for the output layers
  };
  Layer& AddLayer(const std::string& name, int in, int out, bool norm);
  // Applies layer `index`: linear (+ BN + ReLU when it has a norm).
  torch::Tensor Apply(size_t index,
                      const torch::Tensor& x,
                      const std::vector<FoldedLinear>* folded);
  // Shared MLP of a set abstraction after its first layer; returns the max over `group` rows.
  torch::Tensor GroupedLevel(const torch::Tensor& xyz_rows,
                             const torch::Tensor& feature_rows,
                             const torch::Tensor& centroids,
                             const torch::Tensor& ball,
                             size_t first_layer,
                             size_t layer_count,
                             int group,
                             int groups_per_cloud,
                             const std::vector<FoldedLinear>* folded);

  NetworkOptions options_;
  bool heads_ = true;
  std::vector<Layer> layers_;
  size_t sa1_ = 0, sa2_ = 0, sa3_ = 0, trunk_ = 0, head_ = 0, pose_ = 0;  // first layer of each
  size_t sa1_count_ = 0, sa2_count_ = 0, sa3_count_ = 0, head_count_ = 0;
};
TORCH_MODULE(GraspEvaluatorNet);

// Rotation from the 6-D representation (Gram–Schmidt on two columns): [B, 6] → [B, 3, 3].
torch::Tensor RotationFrom6d(const torch::Tensor& six);

}  // namespace gf
