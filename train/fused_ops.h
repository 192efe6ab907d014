// Fused CPU kernels for training the channels-last PointNet++ (internal to gf_train: torch).
//
// The machine is memory-bound: at a few dozen channels, each separate elementwise pass of
// batch-norm (statistics, normalise, scale, shift), ReLU and their backward costs as much as the
// GEMM before it. These autograd functions do batch-norm + ReLU in one pass forward and one pass
// (plus a reduction) backward, and the grouped max-pool with int32 argmax. Reductions are split
// into a fixed number of row blocks summed in order, so results do not depend on the thread count.
#pragma once

#include <torch/torch.h>

namespace gf {

// y = max(0, γ·(x − μ)/√(σ² + ε) + β) with μ, σ² the (biased) statistics of the rows of x
// [rows, channels] (float32, contiguous); updates running_mean / running_var (unbiased variance)
// with `momentum` as torch::nn::BatchNorm1d does. Differentiable in x, γ and β.
torch::Tensor BatchNormReluTraining(const torch::Tensor& x,
                                    const torch::Tensor& gamma,
                                    const torch::Tensor& beta,
                                    torch::Tensor running_mean,
                                    torch::Tensor running_var,
                                    double momentum,
                                    double eps);

// glibc hands multi-MiB blocks back to the kernel on free (mmap threshold, heap trimming), so every
// pass over a layer's activations page-faults fresh zeroed pages: 20–50× slower elementwise ops
// on this machine. Raises both thresholds for the process (once; harmless to repeat).
void KeepFreedMemoryInProcess();

// Max over groups of `group` consecutive rows: x [rows·group, channels] → [rows, channels].
torch::Tensor GroupMax(const torch::Tensor& x, int64_t group);

}  // namespace gf
