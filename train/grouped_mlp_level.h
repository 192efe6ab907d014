// The raw view of a grouped level that the training and the folded kernels of
// train/grouped_mlp.h share: sizes, pointers to the inputs and weights, the tile and block layout
// (internal to gf_train).
#pragma once

#include "train/grouped_mlp.h"
#include "train/tile_kernels.h"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <algorithm>
#include <cstdint>
#include <vector>

namespace gf::grouped_mlp_internal {

// Rows of a tile (kept in L1/L2) and of a reduction block (whole clouds, so that the scatter of
// the backward pass writes disjoint rows per block).
constexpr int64_t kTileRows = 256;
constexpr int64_t kBlockRows = 2048;

// Detached and contiguous (a copy only when it is not contiguous already).
torch::Tensor Contiguous(const torch::Tensor& t);

// Raw view of a level: sizes, inputs and weights (kept alive by `keep`).
struct Level {
  int64_t groups = 0, group = 0, rows = 0, layers = 0, gpc = 0, points = 0;
  int64_t tile_groups = 1, block_groups = 1, blocks = 1, max_width = 0;
  std::vector<int64_t> width;
  const float* P = nullptr;
  const float* Q = nullptr;
  const int64_t* ball = nullptr;
  std::vector<const float*> W, Wt, bias;  // W[i], Wt[i] for i ≥ 1
  std::vector<torch::Tensor> keep;

  // Checks the sizes (TORCH_CHECK) and keeps contiguous copies of the inputs alive.
  Level(const GroupedLevelInput& in, const std::vector<GroupedLayer>& params);

  int64_t TileRowsMax() const { return tile_groups * group; }

  // fn(local, block, first group, end group) for every tile: blocks in parallel, the tiles of a
  // block in order, with one `local = make_local()` (tile buffers) per parallel chunk.
  template <typename MakeLocal, typename Fn>
  void ForEachTile(const MakeLocal& make_local, const Fn& fn) const {
    at::parallel_for(0, blocks, 1, [&](int64_t b0, int64_t b1) {
      auto local = make_local();
      for (int64_t b = b0; b < b1; ++b) {
        const int64_t end = std::min(groups, (b + 1) * block_groups);
        for (int64_t g = b * block_groups; g < end; g += tile_groups)
          fn(local, b, g, std::min(end, g + tile_groups));
      }
    });
  }

  // z0 = (P[ball] − Q) + b0 for the rows of groups [g0, g1).
  void Gather(int64_t g0, int64_t g1, float* z) const {
    GatherRows(P, Q, ball, bias[0], width[0], g0, g1, group, z);
  }
};

// Whether autograd will need the backward of a function of these tensors.
bool NeedsBackward(const std::vector<torch::Tensor>& tensors);

}  // namespace gf::grouped_mlp_internal
