// Folded-inference kernels of the grouped levels (train/grouped_mlp.h).
#include "train/grouped_mlp.h"
#include "train/grouped_mlp_level.h"
#include "train/tile_kernels.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace gf {

namespace {

using grouped_mlp_internal::Contiguous;
using grouped_mlp_internal::Level;
using grouped_mlp_internal::NeedsBackward;
using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// Whole MLP of the rows of groups [g0, g1): activations of every layer into acts[i] (tile-local).
void FoldedTile(const Level& v, int64_t g0, int64_t g1, std::vector<std::vector<float>>& acts) {
  const int64_t rows = (g1 - g0) * v.group;
  v.Gather(g0, g1, acts[0].data());
  ReluInPlace(acts[0].data(), rows * v.width[0]);
  for (int64_t i = 1; i < v.layers; ++i) {
    const int64_t c = v.width[i], cp = v.width[i - 1];
    float* y = acts[i].data();
    for (int64_t r = 0; r < rows; ++r) std::copy(v.bias[i], v.bias[i] + c, y + r * c);
    SmallGemm(rows, c, cp, acts[i - 1].data(), cp, 1, v.Wt[i], c, y, c, true);
    ReluInPlace(y, rows * c);
  }
}

std::vector<std::vector<float>> TileBuffers(const Level& v) {
  std::vector<std::vector<float>> acts(v.layers);
  for (int64_t i = 0; i < v.layers; ++i) acts[i].resize(v.TileRowsMax() * v.width[i]);
  return acts;
}

// Per-thread buffers of a tile: activations (and, for the backward pass, gradients) of every
// layer, the group maximum and its row.
struct FoldedScratch {
  std::vector<std::vector<float>> acts, grads;
  std::vector<float> best;
  std::vector<int32_t> which;
  FoldedScratch(const Level& v, bool with_gradients)
      : acts(TileBuffers(v)),
        grads(with_gradients ? TileBuffers(v) : std::vector<std::vector<float>>()),
        best(v.width.back()),
        which(v.width.back()) {}
};

class GroupedMlpFoldedFunction : public torch::autograd::Function<GroupedMlpFoldedFunction> {
 public:
  static torch::Tensor forward(AutogradContext* ctx,
                               at::TensorList tensors,
                               int64_t group,
                               int64_t groups_per_cloud,
                               bool need_backward) {
    const Level v = MakeLevel(tensors, group, groups_per_cloud);
    const int64_t c_last = v.width.back();
    torch::Tensor pooled = torch::empty({v.groups, c_last}, torch::kFloat32);
    float* po = pooled.data_ptr<float>();
    v.ForEachTile([&] { return FoldedScratch(v, false); },
                  [&](FoldedScratch& local, int64_t /*block*/, int64_t g0, int64_t g1) {
                    auto& [acts, grads, best, which] = local;
                    FoldedTile(v, g0, g1, acts);
                    for (int64_t g = g0; g < g1; ++g)
                      GroupArgMax(acts.back().data() + (g - g0) * v.group * c_last,
                                  v.group,
                                  c_last,
                                  po + g * c_last,
                                  which.data());
                  });
    if (need_backward) {
      ctx->save_for_backward(tensors.vec());
      ctx->saved_data["group"] = group;
      ctx->saved_data["groups_per_cloud"] = groups_per_cloud;
    }
    return pooled;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const variable_list tensors = ctx->get_saved_variables();
    const Level v = MakeLevel(
        tensors, ctx->saved_data["group"].toInt(), ctx->saved_data["groups_per_cloud"].toInt());
    const int64_t L = v.layers, K = v.group, c_last = v.width.back(), c0 = v.width[0];
    const torch::Tensor dpooled = grad_outputs[0].contiguous();
    const float* pd = dpooled.data_ptr<float>();
    torch::Tensor dP = torch::zeros({v.points, c0}, torch::kFloat32);
    torch::Tensor dQ = torch::empty({v.groups, c0}, torch::kFloat32);
    float* pP = dP.data_ptr<float>();
    float* pQ = dQ.data_ptr<float>();
    v.ForEachTile(
        [&] { return FoldedScratch(v, true); },
        [&](FoldedScratch& local, int64_t /*block*/, int64_t g0, int64_t g1) {
          auto& [acts, grads, best, which] = local;
          const int64_t rows = (g1 - g0) * K;
          FoldedTile(v, g0, g1, acts);
          // Layer L−1 → the gradient of layer L−2's activation, along the argmax rows only.
          const int64_t top = L - 1;
          float* gtop = grads[top].data();
          if (L == 1) std::fill(gtop, gtop + rows * c_last, 0.0f);
          float* gprev = L > 1 ? grads[top - 1].data() : nullptr;
          const int64_t cp = L > 1 ? v.width[top - 1] : 0;
          if (L > 1) std::fill(gprev, gprev + rows * cp, 0.0f);
          for (int64_t g = g0; g < g1; ++g) {
            GroupArgMax(
                acts[top].data() + (g - g0) * K * c_last, K, c_last, best.data(), which.data());
            for (int64_t c = 0; c < c_last; ++c) {
              const float d = best[c] > 0.0f ? pd[g * c_last + c] : 0.0f;
              if (d == 0.0f) continue;
              const int64_t r = (g - g0) * K + which[c];
              if (L == 1) {
                gtop[r * c_last + c] = d;
                continue;
              }
              AddScaled(d, v.W[top] + c * cp, cp, gprev + r * cp);
            }
          }
          // Down the chain: ReLU mask, then the transposed weight.
          for (int64_t i = L - 2; i >= 0; --i) {
            const int64_t c = v.width[i];
            float* gi = grads[i].data();
            const float* ai = acts[i].data();
            MaskPositive(ai, gi, rows * c, gi);
            if (i == 0) break;
            SmallGemm(rows,
                      v.width[i - 1],
                      c,
                      gi,
                      c,
                      1,
                      v.W[i],
                      v.width[i - 1],
                      grads[i - 1].data(),
                      v.width[i - 1],
                      false);
          }
          // Scatter dz0 (in grads[0]) into per_point and per_centroid.
          for (int64_t g = g0; g < g1; ++g)
            ScatterGroup(
                grads[0].data() + (g - g0) * K * c0, K, c0, v.ball + g * K, pP, pQ + g * c0);
        });
    variable_list out(tensors.size() + 3);
    out[0] = dP;
    out[1] = dQ;
    return out;
  }

 private:
  // Tensor list: P, Q, ball, b0, then W_i, b_i for i ≥ 1.
  static Level MakeLevel(at::TensorList tensors, int64_t group, int64_t groups_per_cloud) {
    GroupedLevelInput in{tensors[0], tensors[1], tensors[2], group, groups_per_cloud};
    const int64_t layers = (static_cast<int64_t>(tensors.size()) - 4) / 2 + 1;
    std::vector<GroupedLayer> params(layers);
    params[0].bias = tensors[3];
    for (int64_t i = 1; i < layers; ++i) {
      params[i].weight = tensors[4 + 2 * (i - 1)];
      params[i].bias = tensors[5 + 2 * (i - 1)];
    }
    return Level(in, params);
  }
};

}  // namespace

torch::Tensor GroupedMlpFolded(const GroupedLevelInput& input,
                               const std::vector<GroupedLayer>& layers) {
  std::vector<torch::Tensor> tensors = {
      input.per_point, input.per_centroid, input.ball, layers[0].bias};
  for (size_t i = 1; i < layers.size(); ++i) {
    tensors.push_back(layers[i].weight);
    tensors.push_back(layers[i].bias);
  }
  const bool need = NeedsBackward(tensors);
  return GroupedMlpFoldedFunction::apply(
      at::TensorList(tensors), input.group, input.groups_per_cloud, need);
}

}  // namespace gf
