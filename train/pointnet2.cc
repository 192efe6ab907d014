#include "train/pointnet2.h"

#include "train/fused_ops.h"
#include "train/grouped_mlp.h"
#include "train/point_sampling.h"

#include <ATen/Parallel.h>

#include <stdexcept>

namespace gf {

Grouping ComputeGrouping(
    const float* xyz, int batch, int points, const NetworkOptions& o, int threads) {
  const int s1 = o.sa1_centroids, k1 = o.sa1_samples, s2 = o.sa2_centroids, k2 = o.sa2_samples;
  Grouping g;
  const auto i64 = torch::TensorOptions().dtype(torch::kInt64);
  g.sa1_centroids = torch::empty({int64_t(batch) * s1}, i64);
  g.sa1_ball = torch::empty({int64_t(batch) * s1 * k1}, i64);
  g.sa2_centroids = torch::empty({int64_t(batch) * s2}, i64);
  g.sa2_ball = torch::empty({int64_t(batch) * s2 * k2}, i64);
  int64_t* c1_out = g.sa1_centroids.data_ptr<int64_t>();
  int64_t* b1_out = g.sa1_ball.data_ptr<int64_t>();
  int64_t* c2_out = g.sa2_centroids.data_ptr<int64_t>();
  int64_t* b2_out = g.sa2_ball.data_ptr<int64_t>();
  const auto group_one = [&](int64_t b) {
    const float* cloud = xyz + b * points * 3;
    const std::vector<int32_t> fps1 = FarthestPointSample(cloud, points, s1);
    std::vector<float> c1(static_cast<size_t>(s1) * 3);
    for (int j = 0; j < s1; ++j)
      for (int k = 0; k < 3; ++k) c1[3 * j + k] = cloud[3 * fps1[j] + k];
    const std::vector<int32_t> ball1 =
        BallQuery(cloud, points, c1.data(), s1, static_cast<float>(o.sa1_radius), k1);
    const std::vector<int32_t> fps2 = FarthestPointSample(c1.data(), s1, s2);
    std::vector<float> c2(static_cast<size_t>(s2) * 3);
    for (int j = 0; j < s2; ++j)
      for (int k = 0; k < 3; ++k) c2[3 * j + k] = c1[3 * fps2[j] + k];
    const std::vector<int32_t> ball2 =
        BallQuery(c1.data(), s1, c2.data(), s2, static_cast<float>(o.sa2_radius), k2);
    const int64_t off1 = b * points, off2 = b * s1;
    for (int j = 0; j < s1; ++j) c1_out[b * s1 + j] = off1 + fps1[j];
    for (size_t j = 0; j < ball1.size(); ++j) b1_out[b * ball1.size() + j] = off1 + ball1[j];
    for (int j = 0; j < s2; ++j) c2_out[b * s2 + j] = off2 + fps2[j];
    for (size_t j = 0; j < ball2.size(); ++j) b2_out[b * ball2.size() + j] = off2 + ball2[j];
  };
  // libtorch's own thread pool (at most `threads` of it): a second pool of threads would fight
  // libtorch's spinning OpenMP workers for the cores.
  const int64_t grain = std::max<int64_t>(1, batch / std::max(1, threads));
  at::parallel_for(0, batch, grain, [&](int64_t first, int64_t last) {
    for (int64_t b = first; b < last; ++b) group_one(b);
  });
  return g;
}

GraspEvaluatorNetImpl::GraspEvaluatorNetImpl(const NetworkOptions& options,
                                             int point_features,
                                             bool heads)
    : options_(options), heads_(heads) {
  options_.Check();
  if (point_features < 1) throw std::invalid_argument("GraspEvaluatorNet: point_features < 1");
  const std::vector<int> m1 = options_.Sa1Mlp(), m2 = options_.Sa2Mlp(), m3 = options_.Sa3Mlp();
  const std::vector<int> head = options_.HeadMlp();
  auto chain = [&](const std::string& name, int in, const std::vector<int>& widths) {
    const size_t first = layers_.size();
    for (size_t i = 0; i < widths.size(); ++i) {
      AddLayer(name + "_" + std::to_string(i), in, widths[i], true);
      in = widths[i];
    }
    return first;
  };
  sa1_ = chain("sa1", 3 + point_features, m1);
  sa1_count_ = m1.size();
  sa2_ = chain("sa2", 3 + m1.back(), m2);
  sa2_count_ = m2.size();
  sa3_ = chain("sa3", 3 + m2.back(), m3);
  sa3_count_ = m3.size();
  trunk_ = chain("fc", m3.back(), {options_.fc});
  if (!heads_) return;
  head_ = chain("head", options_.fc, head);
  head_count_ = head.size();
  AddLayer("logit", head.back(), 1, false);
  pose_ = chain("pose", options_.fc, {options_.pose_hidden});
  AddLayer("pose_out", options_.pose_hidden, 9, false);
}

GraspEvaluatorNetImpl::Layer& GraspEvaluatorNetImpl::AddLayer(const std::string& name,
                                                              int in,
                                                              int out,
                                                              bool norm) {
  Layer layer;
  layer.linear = register_module(name, torch::nn::Linear(in, out));
  if (norm) layer.norm = register_module(name + "_bn", torch::nn::BatchNorm1d(out));
  layers_.push_back(layer);
  return layers_.back();
}

// Batch-norm over the rows of a channels-last [rows, channels] tensor: libtorch's CPU kernel
// walks each channel with a stride of `channels`, which is slow for many rows and few channels;
// these reductions and the fused scale-and-shift run along contiguous rows. Same statistics,
// running averages and parameters as torch::nn::BatchNorm1d (whose module holds them).
torch::Tensor BatchNormRows(torch::nn::BatchNorm1dImpl& bn, const torch::Tensor& x, bool training) {
  torch::Tensor scale, shift;
  const double eps = bn.options.eps();
  if (training) {
    const auto [var, mean] = torch::var_mean(x, {0}, /*unbiased=*/false, /*keepdim=*/false);
    {
      torch::NoGradGuard no_grad;
      const double m = bn.options.momentum().value();
      const double rows = static_cast<double>(x.size(0));
      bn.running_mean.mul_(1.0 - m).add_(mean.detach(), m);
      bn.running_var.mul_(1.0 - m).add_(var.detach(), m * rows / std::max(rows - 1.0, 1.0));
      bn.num_batches_tracked.add_(1);
    }
    scale = bn.weight * torch::rsqrt(var + eps);
    shift = bn.bias - mean * scale;
  } else {
    scale = bn.weight * torch::rsqrt(bn.running_var + eps);
    shift = bn.bias - bn.running_mean * scale;
  }
  return torch::addcmul(shift, x, scale);
}

torch::Tensor MaxOverGroups(const torch::Tensor& x, int64_t group) {
  if (x.device().is_cpu() && x.scalar_type() == torch::kFloat32) return GroupMax(x, group);
  return std::get<0>(x.view({x.size(0) / group, group, x.size(1)}).max(1));
}

// Batch-norm + ReLU of a layer's linear output: fused on the CPU in training.
torch::Tensor NormRelu(torch::nn::BatchNorm1dImpl& bn, const torch::Tensor& x, bool training) {
  if (training && x.device().is_cpu() && x.scalar_type() == torch::kFloat32) {
    {
      torch::NoGradGuard no_grad;
      bn.num_batches_tracked.add_(1);
    }
    return BatchNormReluTraining(x,
                                 bn.weight,
                                 bn.bias,
                                 bn.running_mean,
                                 bn.running_var,
                                 bn.options.momentum().value(),
                                 bn.options.eps());
  }
  torch::Tensor y = BatchNormRows(bn, x, training);
  return torch::relu_(y);
}

torch::Tensor GraspEvaluatorNetImpl::Apply(size_t index,
                                           const torch::Tensor& x,
                                           const std::vector<FoldedLinear>* folded) {
  Layer& layer = layers_[index];
  torch::Tensor y;
  if (folded != nullptr) {
    const FoldedLinear& f = (*folded)[index];
    y = torch::addmm(f.bias, x, f.weight.t());
  } else {
    y = layer.linear->forward(x);
    return layer.norm ? NormRelu(*layer.norm, y, is_training()) : y;
  }
  if (layer.norm) y = torch::relu_(y);
  return y;
}

torch::Tensor GraspEvaluatorNetImpl::GroupedLevel(const torch::Tensor& xyz_rows,
                                                  const torch::Tensor& feature_rows,
                                                  const torch::Tensor& centroids,
                                                  const torch::Tensor& ball,
                                                  size_t first,
                                                  size_t count,
                                                  int group,
                                                  int groups_per_cloud,
                                                  const std::vector<FoldedLinear>* folded) {
  Layer& layer = layers_[first];
  const torch::Tensor& weight = folded ? (*folded)[first].weight : layer.linear->weight;
  const torch::Tensor& bias = folded ? (*folded)[first].bias : layer.linear->bias;
  const int64_t width = weight.size(0);
  const int64_t rows = centroids.size(0);
  // Per point W·[p, f], per centroid W_xyz·c, gathered: W·[p − c, f].
  const torch::Tensor per_point =
      torch::matmul(torch::cat({xyz_rows, feature_rows}, 1), weight.t());
  const torch::Tensor per_centroid =
      torch::matmul(xyz_rows.index_select(0, centroids), weight.narrow(1, 0, 3).t());
  if (per_point.device().is_cpu() && per_point.scalar_type() == torch::kFloat32 &&
      (folded != nullptr || is_training())) {
    // Fused tiles (train/grouped_mlp.h); the same function and gradients as the ops below.
    const GroupedLevelInput input{per_point, per_centroid, ball, group, groups_per_cloud};
    std::vector<GroupedLayer> params(count);
    bool same_norm = true;
    for (size_t i = 0; i < count; ++i) {
      Layer& li = layers_[first + i];
      if (i > 0) params[i].weight = folded ? (*folded)[first + i].weight : li.linear->weight;
      params[i].bias = folded ? (*folded)[first + i].bias : li.linear->bias;
      if (folded) continue;
      params[i].gamma = li.norm->weight;
      params[i].beta = li.norm->bias;
      params[i].running_mean = li.norm->running_mean;
      params[i].running_var = li.norm->running_var;
      same_norm = same_norm &&
                  li.norm->options.momentum().value() == layer.norm->options.momentum().value() &&
                  li.norm->options.eps() == layer.norm->options.eps();
    }
    if (folded) return GroupedMlpFolded(input, params);
    if (same_norm) {
      {
        torch::NoGradGuard no_grad;
        for (size_t i = 0; i < count; ++i) layers_[first + i].norm->num_batches_tracked.add_(1);
      }
      return GroupedMlpTraining(
          input, params, layer.norm->options.momentum().value(), layer.norm->options.eps());
    }
  }
  torch::Tensor x = per_point.index_select(0, ball).view({rows, group, width});
  x = (x - per_centroid.unsqueeze(1) + bias).view({rows * group, width});
  x = folded ? torch::relu_(x) : NormRelu(*layer.norm, x, is_training());
  for (size_t i = first + 1; i < first + count; ++i) x = Apply(i, x, folded);
  return MaxOverGroups(x, group);
}

torch::Tensor GraspEvaluatorNetImpl::Embed(const torch::Tensor& xyz,
                                           const torch::Tensor& features,
                                           const Grouping& g,
                                           const std::vector<FoldedLinear>* folded) {
  const int64_t batch = xyz.size(0), points = xyz.size(1);
  const torch::Tensor xyz_rows = xyz.reshape({batch * points, 3});
  const torch::Tensor feature_rows = features.reshape({batch * points, features.size(2)});
  const torch::Tensor l1 = GroupedLevel(xyz_rows,
                                        feature_rows,
                                        g.sa1_centroids,
                                        g.sa1_ball,
                                        sa1_,
                                        sa1_count_,
                                        options_.sa1_samples,
                                        options_.sa1_centroids,
                                        folded);
  const torch::Tensor xyz1 = xyz_rows.index_select(0, g.sa1_centroids);
  const torch::Tensor l2 = GroupedLevel(xyz1,
                                        l1,
                                        g.sa2_centroids,
                                        g.sa2_ball,
                                        sa2_,
                                        sa2_count_,
                                        options_.sa2_samples,
                                        options_.sa2_centroids,
                                        folded);
  const torch::Tensor xyz2 = xyz1.index_select(0, g.sa2_centroids);
  torch::Tensor x = torch::cat({xyz2, l2}, 1);
  for (size_t i = sa3_; i < sa3_ + sa3_count_; ++i) x = Apply(i, x, folded);
  x = MaxOverGroups(x, options_.sa2_centroids);
  return Apply(trunk_, x, folded);
}

NetworkOutput GraspEvaluatorNetImpl::Forward(const torch::Tensor& xyz,
                                             const torch::Tensor& features,
                                             const Grouping& g,
                                             bool with_pose,
                                             const std::vector<FoldedLinear>* folded) {
  if (!heads_) throw std::logic_error("GraspEvaluatorNet: Forward of a backbone without heads");
  const int64_t batch = xyz.size(0);
  const torch::Tensor trunk = Embed(xyz, features, g, folded);
  torch::Tensor h = trunk;
  for (size_t i = head_; i < head_ + head_count_ + 1; ++i) h = Apply(i, h, folded);
  NetworkOutput out;
  out.logit = h.view({batch});
  if (with_pose) {
    const torch::Tensor p = Apply(pose_ + 1, Apply(pose_, trunk, folded), folded);
    out.rotation6 = p.narrow(1, 0, 6);
    out.translation = p.narrow(1, 6, 3);
  }
  return out;
}

std::vector<FoldedLinear> GraspEvaluatorNetImpl::FoldedLayers() const {
  torch::NoGradGuard no_grad;
  std::vector<FoldedLinear> folded;
  folded.reserve(layers_.size());
  for (const Layer& layer : layers_) {
    FoldedLinear f;
    f.weight = layer.linear->weight.detach().clone();
    f.bias = layer.linear->bias.detach().clone();
    if (layer.norm) {
      const auto& bn = layer.norm;
      const torch::Tensor scale =
          bn->weight.detach() / torch::sqrt(bn->running_var + bn->options.eps());
      f.weight = (f.weight * scale.unsqueeze(1)).contiguous();
      f.bias = (f.bias - bn->running_mean) * scale + bn->bias.detach();
    }
    folded.push_back(f);
  }
  return folded;
}

torch::Tensor RotationFrom6d(const torch::Tensor& six) {
  namespace F = torch::nn::functional;
  const auto norm = F::NormalizeFuncOptions().dim(1).eps(1e-8);
  const torch::Tensor a = six.narrow(1, 0, 3), b = six.narrow(1, 3, 3);
  const torch::Tensor e1 = F::normalize(a, norm);
  const torch::Tensor e2 = F::normalize(b - (e1 * b).sum(1, true) * e1, norm);
  const torch::Tensor e3 = torch::cross(e1, e2, 1);
  return torch::stack({e1, e2, e3}, 2);
}

}  // namespace gf
