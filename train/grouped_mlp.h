// Fused CPU kernels for the grouped set-abstraction levels (SA1, SA2) of the channels-last
// PointNet++ (internal to gf_train: torch).
//
// A grouped level is: z0 = P[ball] − Q[group] + b0 (the first layer, applied per point and per
// centroid and gathered, see train/pointnet2.h), then per layer batch-norm + ReLU and the next
// linear layer, and a max over each group's rows. Done op by op, every layer's activations of a
// micro-batch (4–8 MiB per layer for the demo network) make several passes through memory, forward
// and backward. These kernels instead walk tiles of a few hundred rows that stay in L1/L2, with the
// small GEMMs of train/tile_kernels.h:
//
// Training (batch statistics of the whole micro-batch, "ghost" batch-norm as before): one pass per
// layer, each recomputing the tile's input from the previous layer's stored pre-activation (the
// first layer's from the gather); only the middle layers' pre-activations are stored. The last
// layer is not stored at all: its batch-norm is a per-channel affine map, so the group maximum of
// ReLU(s·z + o) is ReLU(s·max z + o) for s ≥ 0 (min for s < 0), kept with its row. Backward uses
// that the gradient reaching the last layer is sparse (one row per group and channel): its
// batch-norm backward is a dense affine function of z, so the gradient of the last weight follows
// from the Gram matrix of the layer's input (accumulated in the forward pass) and the gradient of
// its input from the c×c matrix Wᵀ·diag(b1)·W — exact, with half the multiplications of the two
// GEMMs it replaces. Reductions run over fixed blocks of whole clouds, summed in order in double:
// results do not depend on the thread count.
//
// Inference (batch-norm folded): each tile runs the whole MLP and its max-pool at once; the
// backward (for d logit / d input) recomputes the tile and follows the argmax rows only.
#pragma once

#include <torch/torch.h>

#include <vector>

namespace gf {

// Inputs of a grouped level, float32, contiguous, on the CPU.
struct GroupedLevelInput {
  torch::Tensor per_point;     // [points, c0]: W0·[p, f] per input point (no bias)
  torch::Tensor per_centroid;  // [groups, c0]: W0_xyz·c per centroid
  torch::Tensor ball;          // [groups·group] int64 rows of per_point, within the group's cloud
  int64_t group = 0;           // rows per group (ball-query samples)
  int64_t groups_per_cloud = 0;
};

// Layer i of the shared MLP: weight [c_i, c_(i−1)] (undefined for layer 0, whose weight is in
// per_point / per_centroid), bias [c_i], batch-norm parameters and running statistics.
struct GroupedLayer {
  torch::Tensor weight, bias, gamma, beta, running_mean, running_var;
};

// Training mode: batch-norm with the statistics of all rows (updating the running statistics with
// `momentum`, unbiased variance, as torch::nn::BatchNorm1d). Returns the pooled [groups, c_last].
// Differentiable in per_point, per_centroid and every weight, bias, gamma and beta.
torch::Tensor GroupedMlpTraining(const GroupedLevelInput& input,
                                 const std::vector<GroupedLayer>& layers,
                                 double momentum,
                                 double eps);

// Inference with batch-norm folded into the layers (gamma, beta and running statistics unused):
// ReLU after every layer, then the group max. Differentiable in per_point and per_centroid only
// (folded weights are constants).
torch::Tensor GroupedMlpFolded(const GroupedLevelInput& input,
                               const std::vector<GroupedLayer>& layers);

}  // namespace gf
