#include "train/grouped_mlp_level.h"

namespace gf::grouped_mlp_internal {

torch::Tensor Contiguous(const torch::Tensor& t) { return t.detach().contiguous(); }

Level::Level(const GroupedLevelInput& in, const std::vector<GroupedLayer>& params) {
  layers = static_cast<int64_t>(params.size());
  TORCH_CHECK(layers >= 1, "GroupedMlp: at least one layer");
  const torch::Tensor p = Contiguous(in.per_point), q = Contiguous(in.per_centroid);
  const torch::Tensor b = in.ball.contiguous();
  TORCH_CHECK(p.scalar_type() == torch::kFloat32 && b.scalar_type() == torch::kInt64);
  keep = {p, q, b};
  P = p.data_ptr<float>();
  Q = q.data_ptr<float>();
  ball = b.data_ptr<int64_t>();
  points = p.size(0);
  groups = q.size(0);
  group = in.group;
  rows = groups * group;
  gpc = in.groups_per_cloud;
  TORCH_CHECK(b.numel() == rows && gpc > 0 && groups % gpc == 0, "GroupedMlp: bad grouping");
  width.push_back(p.size(1));
  W.push_back(nullptr);
  Wt.push_back(nullptr);
  for (int64_t i = 0; i < layers; ++i) {
    const torch::Tensor bi = Contiguous(params[i].bias);
    keep.push_back(bi);
    bias.push_back(bi.data_ptr<float>());
    if (i == 0) continue;
    const torch::Tensor w = Contiguous(params[i].weight), wt = w.t().contiguous();
    TORCH_CHECK(w.size(1) == width.back(), "GroupedMlp: layer widths do not chain");
    keep.push_back(w);
    keep.push_back(wt);
    width.push_back(w.size(0));
    W.push_back(w.data_ptr<float>());
    Wt.push_back(wt.data_ptr<float>());
  }
  max_width = *std::max_element(width.begin(), width.end());
  tile_groups = std::max<int64_t>(1, kTileRows / group);
  const int64_t clouds_per_block = std::max<int64_t>(1, kBlockRows / (gpc * group));
  block_groups = clouds_per_block * gpc;
  blocks = (groups + block_groups - 1) / block_groups;
}

bool NeedsBackward(const std::vector<torch::Tensor>& tensors) {
  if (!torch::GradMode::is_enabled()) return false;
  for (const torch::Tensor& t : tensors)
    if (t.defined() && t.requires_grad()) return true;
  return false;
}

}  // namespace gf::grouped_mlp_internal
