// Training kernels of the grouped levels (train/grouped_mlp.h).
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

// Per-thread tile buffers.
struct Scratch {
  std::vector<float> z, a, y, d;
  explicit Scratch(const Level& v) {
    const size_t n = static_cast<size_t>(v.TileRowsMax() * v.max_width);
    z.resize(n);
    a.resize(n);
    y.resize(n);
    d.resize(n);
  }
};

// Block partials [blocks][n] added in block order.
std::vector<double> SumBlocks(const std::vector<double>& partial, int64_t blocks, int64_t n) {
  std::vector<double> total(n, 0.0);
  for (int64_t b = 0; b < blocks; ++b)
    for (int64_t j = 0; j < n; ++j) total[j] += partial[b * n + j];
  return total;
}
std::vector<double> SumBlocks(const std::vector<float>& partial, int64_t blocks, int64_t n) {
  std::vector<double> total(n, 0.0);
  for (int64_t b = 0; b < blocks; ++b)
    for (int64_t j = 0; j < n; ++j) total[j] += partial[b * n + j];
  return total;
}

torch::Tensor FloatTensor(const std::vector<double>& v, std::vector<int64_t> shape) {
  torch::Tensor t = torch::empty(shape, torch::kFloat32);
  float* p = t.data_ptr<float>();
  for (size_t i = 0; i < v.size(); ++i) p[i] = static_cast<float>(v[i]);
  return t;
}

// Batch-norm of layer i in training: statistics, the affine map and the backward coefficients.
struct Norm {
  std::vector<float> mean, invstd, scale, offset;
  std::vector<double> sum;  // Σ z per channel
};

// Tensor list of the training function: P, Q, ball, then per layer i: [weight (i ≥ 1)], bias,
// gamma, beta, running_mean, running_var.
constexpr int kInputs = 3;
int64_t LayerSlot(int64_t i) { return kInputs + (i == 0 ? 0 : 5 + 6 * (i - 1)); }

// The layers' parameters from the tensor list (as GroupedMlpTraining packs them; tensors that
// were not saved for backward stay undefined).
std::vector<GroupedLayer> UnpackLayers(at::TensorList tensors) {
  const int64_t layers = (static_cast<int64_t>(tensors.size()) - kInputs + 1) / 6;
  std::vector<GroupedLayer> params(layers);
  for (int64_t i = 0; i < layers; ++i) {
    int64_t s = LayerSlot(i);
    if (i > 0) params[i].weight = tensors[s++];
    params[i].bias = tensors[s];
    params[i].gamma = tensors[s + 1];
    params[i].beta = tensors[s + 2];
    params[i].running_mean = tensors[s + 3];
    params[i].running_var = tensors[s + 4];
  }
  return params;
}

// Pre-activation z_i of the rows of groups [g0, g1): layer 0 gathered into `scratch`, a stored
// layer a pointer into its store.
const float* PreActivation(const Level& v,
                           const std::vector<torch::Tensor>& stored,
                           int64_t i,
                           int64_t g0,
                           int64_t g1,
                           float* scratch) {
  if (i == 0) {
    v.Gather(g0, g1, scratch);
    return scratch;
  }
  return stored[i].data_ptr<float>() + g0 * v.group * v.width[i];
}

// State of the training forward pass, filled layer by layer: every layer's batch-norm (layer
// i + 1's pass needs layer i's), the pre-activations of the middle layers, the group extremes of
// the last layer's z with their rows, and for backward (L > 1) the block partials of the Gram
// matrix and column sums of the last layer's input.
struct ForwardPass {
  const Level& v;
  const bool need_backward;
  const int64_t last, c_last, c_prev;
  std::vector<Norm> norms;
  std::vector<torch::Tensor> stored;  // pre-activations of layers 1..L−2
  std::vector<float> mx, mn;
  std::vector<int32_t> amx, amn;
  std::vector<float> gram_partial;
  std::vector<double> suma_partial;

  ForwardPass(const Level& level, bool backward)
      : v(level),
        need_backward(backward),
        last(level.layers - 1),
        c_last(level.width[last]),
        c_prev(level.layers > 1 ? level.width[level.layers - 2] : 0),
        norms(level.layers),
        stored(level.layers),
        mx(level.groups * c_last),
        mn(level.groups * c_last),
        amx(level.groups * c_last),
        amn(level.groups * c_last),
        gram_partial(backward && level.layers > 1 ? level.blocks * c_prev * c_prev : 0, 0.0f),
        suma_partial(backward && level.layers > 1 ? level.blocks * c_prev : 0, 0.0) {
    for (int64_t i = 1; i + 1 < v.layers; ++i)
      stored[i] = torch::empty({v.rows, v.width[i]}, torch::kFloat32);
  }

  // z_i computed from layer i − 1 into `out`.
  void Compute(int64_t i, int64_t g0, int64_t g1, Scratch& s, float* out) const {
    const int64_t rows = (g1 - g0) * v.group, c = v.width[i], cp = v.width[i - 1];
    AffineRelu(PreActivation(v, stored, i - 1, g0, g1, s.z.data()),
               rows,
               cp,
               norms[i - 1].scale.data(),
               norms[i - 1].offset.data(),
               s.a.data());
    for (int64_t r = 0; r < rows; ++r) std::copy(v.bias[i], v.bias[i] + c, out + r * c);
    SmallGemm(rows, c, cp, s.a.data(), cp, 1, v.Wt[i], c, out, c, true);
  }
};

// Shift of the moments of layer i: the layer's first row.
std::vector<float> MomentShift(const ForwardPass& f, int64_t i) {
  const int64_t c = f.v.width[i];
  std::vector<float> shift(c);
  Scratch s(f.v);
  if (i == 0) {
    f.v.Gather(0, 1, s.z.data());
    std::copy(s.z.begin(), s.z.begin() + c, shift.begin());
  } else {
    f.Compute(i, 0, 1, s, s.y.data());
    std::copy(s.y.begin(), s.y.begin() + c, shift.begin());
  }
  return shift;
}

// A tile of the last layer (z: its pre-activation, a: its input from Compute): the group extremes
// of z with their rows, from which the pooled output picks one per channel; for backward, the
// Gram matrix and column sums of a into block b's partials.
void LastLayerTile(
    ForwardPass& f, const float* z, const float* a, int64_t b, int64_t g0, int64_t g1) {
  const int64_t K = f.v.group, c = f.c_last, cp = f.c_prev, rows = (g1 - g0) * K;
  for (int64_t g = g0; g < g1; ++g)
    GroupExtremes(z + (g - g0) * K * c,
                  K,
                  c,
                  f.mx.data() + g * c,
                  f.amx.data() + g * c,
                  f.mn.data() + g * c,
                  f.amn.data() + g * c);
  if (!f.need_backward || f.v.layers == 1) return;
  // Input of the last layer (s.a, from Compute): Gram matrix and column sums.
  SmallGemm(cp, cp, rows, a, 1, cp, a, cp, f.gram_partial.data() + b * cp * cp, cp, true);
  AddColumnSums(a, rows, cp, f.suma_partial.data() + b * cp);
}

// The tiled forward of layer i: z_i per tile (layer 0 gathered; the others recomputed from layer
// i − 1, and stored for the middle layers) and its moments about `shift`; the last layer's tiles
// also go through LastLayerTile. Returns [Σ (z − shift), Σ (z − shift)²] summed over the blocks.
std::vector<double> ForwardLayer(ForwardPass& f, int64_t i, const std::vector<float>& shift) {
  const Level& v = f.v;
  const int64_t K = v.group, c = v.width[i];
  std::vector<double> partial(v.blocks * 2 * c, 0.0);
  v.ForEachTile([&] { return Scratch(v); },
                [&](Scratch& s, int64_t b, int64_t g0, int64_t g1) {
                  const int64_t rows = (g1 - g0) * K;
                  const float* z;
                  if (i == 0) {
                    z = PreActivation(v, f.stored, 0, g0, g1, s.z.data());
                  } else {
                    float* out =
                        i < f.last ? f.stored[i].data_ptr<float>() + g0 * K * c : s.y.data();
                    f.Compute(i, g0, g1, s, out);
                    z = out;
                  }
                  AddMoments(z, rows, c, shift.data(), partial.data() + b * 2 * c);
                  if (i == f.last) LastLayerTile(f, z, s.a.data(), b, g0, g1);
                });
  return SumBlocks(partial, v.blocks, 2 * c);
}

// Statistics → batch-norm of a layer (as BatchNormReluTraining), from the moments about `shift`
// of its R rows; the running statistics move towards the batch's (unbiased variance).
Norm LayerNorm(const std::vector<double>& sums,
               const std::vector<float>& shift,
               const GroupedLayer& layer,
               int64_t R,
               double eps,
               double momentum) {
  const int64_t c = static_cast<int64_t>(shift.size());
  Norm n;
  n.mean.resize(c);
  n.invstd.resize(c);
  n.scale.resize(c);
  n.offset.resize(c);
  n.sum.resize(c);
  std::vector<float> var_unbiased(c);
  const torch::Tensor gamma = Contiguous(layer.gamma), beta = Contiguous(layer.beta);
  for (int64_t j = 0; j < c; ++j) {
    const double m = sums[j] / R;
    const double var = std::max(0.0, sums[c + j] / R - m * m);
    n.mean[j] = static_cast<float>(m + shift[j]);
    n.invstd[j] = static_cast<float>(1.0 / std::sqrt(var + eps));
    n.sum[j] = sums[j] + double(shift[j]) * R;
    var_unbiased[j] = static_cast<float>(var * R / std::max<double>(R - 1, 1));
    n.scale[j] = gamma.data_ptr<float>()[j] * n.invstd[j];
    n.offset[j] = beta.data_ptr<float>()[j] - n.mean[j] * n.scale[j];
  }
  {
    torch::NoGradGuard no_grad;
    layer.running_mean.mul_(1.0 - momentum)
        .add_(torch::from_blob(n.mean.data(), {c}, torch::kFloat32), momentum);
    layer.running_var.mul_(1.0 - momentum)
        .add_(torch::from_blob(var_unbiased.data(), {c}, torch::kFloat32), momentum);
  }
  return n;
}

// Outputs of the last-layer max-pool: the pooled values, and for backward the selected z and its
// row within the group (int32).
struct Pooled {
  torch::Tensor pooled, zsel, arg;
};

// Pooled output: the selected extreme of z through the last batch-norm + ReLU (the batch-norm is
// affine per channel, so the group max of ReLU(s·z + o) is ReLU(s·max z + o), min when s < 0).
Pooled PoolLastLayer(const ForwardPass& f) {
  const int64_t G = f.v.groups, c_last = f.c_last;
  Pooled p;
  p.pooled = torch::empty({G, c_last}, torch::kFloat32);
  p.zsel = torch::empty({G, c_last}, torch::kFloat32);
  p.arg = torch::empty({G, c_last}, torch::TensorOptions().dtype(torch::kInt32));
  const Norm& n = f.norms[f.last];
  float* po = p.pooled.data_ptr<float>();
  float* pz = p.zsel.data_ptr<float>();
  int32_t* pa = p.arg.data_ptr<int32_t>();
  for (int64_t g = 0; g < G; ++g)
    for (int64_t j = 0; j < c_last; ++j) {
      const int64_t e = g * c_last + j;
      const bool use_max = n.scale[j] >= 0.0f;
      pz[e] = use_max ? f.mx[e] : f.mn[e];
      pa[e] = use_max ? f.amx[e] : f.amn[e];
      const float y = pz[e] * n.scale[j] + n.offset[j];
      po[e] = y > 0.0f ? y : 0.0f;
    }
  return p;
}

// What backward reads: the inputs and parameters, the selected rows, the middle layers'
// pre-activations, every layer's batch-norm and the Gram matrix and column sums of the last
// layer's input.
void SaveForBackward(AutogradContext* ctx,
                     at::TensorList tensors,
                     int64_t group,
                     int64_t groups_per_cloud,
                     ForwardPass& f,
                     const Pooled& pooled) {
  const Level& v = f.v;
  const int64_t L = v.layers, c_prev = f.c_prev;
  // Running statistics are not needed (and change in place with every pass).
  std::vector<torch::Tensor> keep = tensors.vec();
  for (int64_t i = 0; i < L; ++i) {
    const int64_t s = LayerSlot(i) + (i > 0 ? 4 : 3);
    keep[s] = keep[s + 1] = torch::Tensor();
  }
  ctx->save_for_backward(keep);
  ctx->saved_data["group"] = group;
  ctx->saved_data["groups_per_cloud"] = groups_per_cloud;
  ctx->saved_data["zsel"] = pooled.zsel;
  ctx->saved_data["arg"] = pooled.arg;
  for (int64_t i = 1; i + 1 < L; ++i) ctx->saved_data["z" + std::to_string(i)] = f.stored[i];
  for (int64_t i = 0; i < L; ++i) {
    const std::string k = std::to_string(i);
    const int64_t c = v.width[i];
    Norm& n = f.norms[i];
    ctx->saved_data["mean" + k] = torch::from_blob(n.mean.data(), {c}).clone();
    ctx->saved_data["invstd" + k] = torch::from_blob(n.invstd.data(), {c}).clone();
    ctx->saved_data["scale" + k] = torch::from_blob(n.scale.data(), {c}).clone();
    ctx->saved_data["offset" + k] = torch::from_blob(n.offset.data(), {c}).clone();
    ctx->saved_data["sum" + k] = torch::from_blob(n.sum.data(), {c}, torch::kFloat64).clone();
  }
  if (L > 1) {
    ctx->saved_data["gram"] =
        torch::from_blob(SumBlocks(f.gram_partial, v.blocks, c_prev * c_prev).data(),
                         {c_prev, c_prev},
                         torch::kFloat64)
            .clone();
    ctx->saved_data["suma"] =
        torch::from_blob(
            SumBlocks(f.suma_partial, v.blocks, c_prev).data(), {c_prev}, torch::kFloat64)
            .clone();
  }
}

class GroupedMlpTrainingFunction : public torch::autograd::Function<GroupedMlpTrainingFunction> {
 public:
  static torch::Tensor forward(AutogradContext* ctx,
                               at::TensorList tensors,
                               int64_t group,
                               int64_t groups_per_cloud,
                               double momentum,
                               double eps,
                               bool need_backward) {
    GroupedLevelInput in{tensors[0], tensors[1], tensors[2], group, groups_per_cloud};
    const std::vector<GroupedLayer> params = UnpackLayers(tensors);
    const Level v(in, params);
    ForwardPass f(v, need_backward);
    // One tiled pass per layer: shift, moments (and the store), then the layer's batch-norm,
    // which the next layer's pass applies.
    for (int64_t i = 0; i < v.layers; ++i) {
      const std::vector<float> shift = MomentShift(f, i);
      const std::vector<double> sums = ForwardLayer(f, i, shift);
      f.norms[i] = LayerNorm(sums, shift, params[i], v.rows, eps, momentum);
    }
    const Pooled pooled = PoolLastLayer(f);
    if (!need_backward) return pooled.pooled;
    SaveForBackward(ctx, tensors, group, groups_per_cloud, f, pooled);
    return pooled.pooled;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs);
};

// Backward coefficients of batch-norm + ReLU from Σg and Σg·z over all rows:
// dz = a·g + b0 + b1·z; dγ = Σ g·x̂, dβ = Σ g.
struct NormGrad {
  std::vector<float> a, b0, b1;
  std::vector<double> ad, b0d, b1d;
  torch::Tensor dgamma, dbeta;
};
NormGrad MakeNormGrad(const std::vector<double>& sums,
                      const float* mean,
                      const float* invstd,
                      const float* gamma,
                      int64_t c,
                      int64_t rows) {
  NormGrad n;
  n.a.resize(c);
  n.b0.resize(c);
  n.b1.resize(c);
  n.ad.resize(c);
  n.b0d.resize(c);
  n.b1d.resize(c);
  n.dgamma = torch::empty({c}, torch::kFloat32);
  n.dbeta = torch::empty({c}, torch::kFloat32);
  for (int64_t j = 0; j < c; ++j) {
    const double m = mean[j], is = invstd[j];
    const double sum_g = sums[j], sum_gxhat = is * (sums[c + j] - m * sums[j]);
    n.dgamma.data_ptr<float>()[j] = static_cast<float>(sum_gxhat);
    n.dbeta.data_ptr<float>()[j] = static_cast<float>(sum_g);
    const double ac = gamma[j] * is, s1 = sum_g / rows, s2 = sum_gxhat / rows;
    n.ad[j] = ac;
    n.b0d[j] = -ac * s1 + ac * is * s2 * m;
    n.b1d[j] = -ac * is * s2;
    n.a[j] = static_cast<float>(n.ad[j]);
    n.b0[j] = static_cast<float>(n.b0d[j]);
    n.b1[j] = static_cast<float>(n.b1d[j]);
  }
  return n;
}

// State of the backward pass: the forward pass's saved batch-norms and middle-layer
// pre-activations, and the gradients g_i of layers 0..last − 1 at their batch-norm output
// (masked by the ReLU), filled from the top down.
struct BackwardPass {
  const Level& v;
  const std::vector<GroupedLayer>& params;  // gamma contiguous
  const int64_t last;
  std::vector<torch::Tensor> mean, invstd, scale, offset, stored, grads;

  BackwardPass(AutogradContext* ctx, const Level& level, const std::vector<GroupedLayer>& layers)
      : v(level), params(layers), last(level.layers - 1) {
    const int64_t L = v.layers;
    mean.resize(L);
    invstd.resize(L);
    scale.resize(L);
    offset.resize(L);
    stored.resize(L);
    grads.resize(L);
    for (int64_t i = 0; i < L; ++i) {
      const std::string k = std::to_string(i);
      mean[i] = ctx->saved_data["mean" + k].toTensor();
      invstd[i] = ctx->saved_data["invstd" + k].toTensor();
      scale[i] = ctx->saved_data["scale" + k].toTensor();
      offset[i] = ctx->saved_data["offset" + k].toTensor();
      if (i >= 1 && i + 1 < L) stored[i] = ctx->saved_data["z" + k].toTensor();
      if (i < last) grads[i] = torch::empty({v.rows, v.width[i]}, torch::kFloat32);
    }
  }

  // z_i of groups [g0, g1) (PreActivation).
  const float* Pre(int64_t i, int64_t g0, int64_t g1, float* scratch) const {
    return PreActivation(v, stored, i, g0, g1, scratch);
  }

  // Batch-norm backward coefficients of layer i from its [Σg, Σg·z].
  NormGrad Grad(int64_t i, const std::vector<double>& sums) const {
    return MakeNormGrad(sums,
                        mean[i].data_ptr<float>(),
                        invstd[i].data_ptr<float>(),
                        params[i].gamma.data_ptr<float>(),
                        v.width[i],
                        v.rows);
  }
};

// The gradient reaching the last layer, sparse: per group and channel, g = dpooled at the
// selected row where ReLU passed.
struct SparseGrad {
  std::vector<float> g;      // [G, c_last]
  std::vector<double> sums;  // [Σg, Σg·z] per channel
  torch::Tensor arg;         // [G, c_last] int32: the selected row within the group
};

// Last layer: the gradient reaching it is sparse (selected rows); g = dpooled where ReLU passed.
SparseGrad LastLayerSparseGrad(AutogradContext* ctx,
                               const BackwardPass& b,
                               const torch::Tensor& grad_output) {
  const int64_t G = b.v.groups, c_last = b.v.width[b.last];
  const torch::Tensor dpooled = grad_output.contiguous();
  const torch::Tensor zsel = ctx->saved_data["zsel"].toTensor();
  SparseGrad top;
  top.arg = ctx->saved_data["arg"].toTensor();
  const float* pd = dpooled.data_ptr<float>();
  const float* pz = zsel.data_ptr<float>();
  top.g.resize(G * c_last);
  top.sums.assign(2 * c_last, 0.0);
  const float* s = b.scale[b.last].data_ptr<float>();
  const float* o = b.offset[b.last].data_ptr<float>();
  for (int64_t g = 0; g < G; ++g)
    for (int64_t j = 0; j < c_last; ++j) {
      const int64_t e = g * c_last + j;
      top.g[e] = pz[e] * s[j] + o[j] > 0.0f ? pd[e] : 0.0f;
      top.sums[j] += top.g[e];
      top.sums[c_last + j] += double(top.g[e]) * pz[e];
    }
  return top;
}

// The last layer's gradients from the Gram matrix (the dense part of dz = a·g + b0 + b1·z), and
// the matrix and offset of the dense part of its input's gradient: da = a·M + offset.
struct LastLayerDense {
  std::vector<double> dW, db;    // [c_last, cp], [c_last]; dW without the sparse rows' part
  std::vector<float> M, offset;  // M = Wᵀ diag(b1) W [cp, cp], offset = Wᵀ (b0 + b1·b) [cp]
};

// The dense part from the saved Gram matrix, Σa and Σz: no pass over the rows.
LastLayerDense LastLayerFromGram(AutogradContext* ctx,
                                 const Level& v,
                                 const NormGrad& ng,
                                 const std::vector<double>& sums) {
  const int64_t last = v.layers - 1, c_last = v.width[last], cp = v.width[last - 1], R = v.rows;
  const float* W = v.W[last];
  const float* b = v.bias[last];
  const std::vector<double> gram = [&] {
    const torch::Tensor t = ctx->saved_data["gram"].toTensor();
    return std::vector<double>(t.data_ptr<double>(), t.data_ptr<double>() + cp * cp);
  }();
  const torch::Tensor suma_t = ctx->saved_data["suma"].toTensor();
  const double* suma = suma_t.data_ptr<double>();
  const double* zsum = ctx->saved_data["sum" + std::to_string(last)].toTensor().data_ptr<double>();
  LastLayerDense d;
  // Dense part of dW = Σ_r (b0 + b1·z_r) a_rᵀ = b0 ⊗ Σa + diag(b1)·(W·Gram + b ⊗ Σa).
  d.dW.assign(c_last * cp, 0.0);
  d.db.assign(c_last, 0.0);
  // Loops ordered so that the innermost runs along contiguous rows (vectorised).
  std::vector<double> wg(cp), Md(cp * cp, 0.0), vd(cp, 0.0);
  for (int64_t c = 0; c < c_last; ++c) {
    std::fill(wg.begin(), wg.end(), 0.0);
    for (int64_t k = 0; k < cp; ++k) {
      const double w = W[c * cp + k];
      const double* gk = gram.data() + k * cp;
      for (int64_t j = 0; j < cp; ++j) wg[j] += w * gk[j];
    }
    for (int64_t j = 0; j < cp; ++j)
      d.dW[c * cp + j] = ng.b0d[c] * suma[j] + ng.b1d[c] * (wg[j] + double(b[c]) * suma[j]);
    d.db[c] = ng.ad[c] * sums[c] + R * ng.b0d[c] + ng.b1d[c] * zsum[c];
    // M += W[c]ᵀ b1[c] W[c], v += W[c]ᵀ (b0[c] + b1[c]·b[c]).
    const double vc = ng.b0d[c] + ng.b1d[c] * double(b[c]);
    for (int64_t j = 0; j < cp; ++j) {
      const double t = double(W[c * cp + j]) * ng.b1d[c];
      double* mj = Md.data() + j * cp;
      for (int64_t k = 0; k < cp; ++k) mj[k] += t * double(W[c * cp + k]);
      vd[j] += double(W[c * cp + j]) * vc;
    }
  }
  d.M.assign(Md.begin(), Md.end());
  d.offset.assign(vd.begin(), vd.end());
  return d;
}

// The tiled pass over the last layer's input: da = a·M + v with M = Wᵀ diag(b1) W,
// v = Wᵀ (b0 + b1·b) (d->offset); then the sparse rows (into da and into the sparse part of dW,
// added to d->dW). g_(last−1) = da where the ReLU of layer last − 1 passed, stored with its
// moments; returns them ([Σg, Σg·z] of layer last − 1).
std::vector<double> LastLayerInputGrad(const BackwardPass& b,
                                       const SparseGrad& top,
                                       const NormGrad& ng,
                                       LastLayerDense* d) {
  const Level& v = b.v;
  const int64_t last = b.last, K = v.group, c_last = v.width[last], cp = v.width[last - 1];
  const float* W = v.W[last];
  const int32_t* pa = top.arg.data_ptr<int32_t>();
  std::vector<double> moments(v.blocks * 2 * cp, 0.0);
  std::vector<float> dw_sparse(v.blocks * c_last * cp, 0.0f);
  const float* sp = b.scale[last - 1].data_ptr<float>();
  const float* op = b.offset[last - 1].data_ptr<float>();
  v.ForEachTile([&] { return Scratch(v); },
                [&](Scratch& s, int64_t blk, int64_t g0, int64_t g1) {
                  const int64_t rows = (g1 - g0) * K;
                  const float* z = b.Pre(last - 1, g0, g1, s.z.data());
                  AffineRelu(z, rows, cp, sp, op, s.a.data());
                  float* da = s.d.data();
                  for (int64_t r = 0; r < rows; ++r)
                    std::copy(d->offset.begin(), d->offset.end(), da + r * cp);
                  SmallGemm(rows, cp, cp, s.a.data(), cp, 1, d->M.data(), cp, da, cp, true);
                  float* dws = dw_sparse.data() + blk * c_last * cp;
                  for (int64_t g = g0; g < g1; ++g)
                    for (int64_t c = 0; c < c_last; ++c) {
                      const float gv = top.g[g * c_last + c];
                      if (gv == 0.0f) continue;
                      const float w = ng.a[c] * gv;
                      const int64_t r = (g - g0) * K + pa[g * c_last + c];
                      AddScaled(w, W + c * cp, cp, da + r * cp);
                      AddScaled(w, s.a.data() + r * cp, cp, dws + c * cp);
                    }
                  float* gout = b.grads[last - 1].data_ptr<float>() + g0 * K * cp;
                  MaskPositive(s.a.data(), da, rows * cp, gout);
                  AddGradMoments(gout, z, rows, cp, moments.data() + blk * 2 * cp);
                });
  const std::vector<double> sparse = SumBlocks(dw_sparse, v.blocks, c_last * cp);
  for (int64_t e = 0; e < c_last * cp; ++e) d->dW[e] += sparse[e];
  return SumBlocks(moments, v.blocks, 2 * cp);
}

// Last layer (L > 1): dz = a·g_sparse + b0 + b1·z is dense; its weight gradient and the gradient
// of its input (masked by the ReLU of layer last − 1: g_prev, stored, with its moments) follow
// from the Gram matrix and M = Wᵀ diag(b1) W, plus the sparse rows. Sets dW, db of the last layer;
// returns [Σg, Σg·z] of layer last − 1.
std::vector<double> LastLayerBackward(AutogradContext* ctx,
                                      const BackwardPass& b,
                                      const SparseGrad& top,
                                      const NormGrad& ng,
                                      variable_list* out) {
  const int64_t c_last = b.v.width[b.last], cp = b.v.width[b.last - 1];
  LastLayerDense d = LastLayerFromGram(ctx, b.v, ng, top.sums);
  const std::vector<double> sums = LastLayerInputGrad(b, top, ng, &d);
  const int64_t slot_last = LayerSlot(b.last);
  (*out)[slot_last] = FloatTensor(d.dW, {c_last, cp});
  (*out)[slot_last + 1] = FloatTensor(d.db, {c_last});
  return sums;
}

// A middle layer i (0 < i < last), from g_i: dz_i, then dW_i, db_i and g_(i−1) in one tiled pass
// (the input of layer i recomputed from layer i − 1's pre-activation). Returns [Σg, Σg·z] of
// layer i − 1.
std::vector<double> MiddleLayerBackward(const BackwardPass& b,
                                        int64_t i,
                                        const std::vector<double>& sums,
                                        variable_list* out) {
  const Level& v = b.v;
  const int64_t K = v.group, c = v.width[i], cp = v.width[i - 1];
  const NormGrad n = b.Grad(i, sums);
  const int64_t slot = LayerSlot(i);
  (*out)[slot + 2] = n.dgamma;
  (*out)[slot + 3] = n.dbeta;
  std::vector<double> moments(v.blocks * 2 * cp, 0.0), dbias(v.blocks * c, 0.0);
  std::vector<float> dw(v.blocks * c * cp, 0.0f);
  const float* sp = b.scale[i - 1].data_ptr<float>();
  const float* op = b.offset[i - 1].data_ptr<float>();
  v.ForEachTile(
      [&] { return Scratch(v); },
      [&](Scratch& s, int64_t blk, int64_t g0, int64_t g1) {
        const int64_t rows = (g1 - g0) * K;
        const float* z = b.stored[i].data_ptr<float>() + g0 * K * c;
        const float* gi = b.grads[i].data_ptr<float>() + g0 * K * c;
        float* dz = s.y.data();
        NormBackwardRows(
            gi, z, rows, c, n.a.data(), n.b0.data(), n.b1.data(), dz, dbias.data() + blk * c);
        const float* zp = b.Pre(i - 1, g0, g1, s.z.data());
        AffineRelu(zp, rows, cp, sp, op, s.a.data());
        SmallGemm(c, cp, rows, dz, 1, c, s.a.data(), cp, dw.data() + blk * c * cp, cp, true);
        float* da = s.d.data();
        SmallGemm(rows, cp, c, dz, c, 1, v.W[i], cp, da, cp, false);
        float* gout = b.grads[i - 1].data_ptr<float>() + g0 * K * cp;
        MaskPositive(s.a.data(), da, rows * cp, gout);
        AddGradMoments(gout, zp, rows, cp, moments.data() + blk * 2 * cp);
      });
  (*out)[slot] = FloatTensor(SumBlocks(dw, v.blocks, c * cp), {c, cp});
  (*out)[slot + 1] = FloatTensor(SumBlocks(dbias, v.blocks, c), {c});
  return SumBlocks(moments, v.blocks, 2 * cp);
}

// The sparse gradient of a single layer as dense rows.
torch::Tensor SparseGradRows(const Level& v, const SparseGrad& top) {
  const int64_t G = v.groups, K = v.group, c0 = v.width[0];
  torch::Tensor rows = torch::zeros({v.rows, c0}, torch::kFloat32);
  float* g0p = rows.data_ptr<float>();
  const int32_t* pa = top.arg.data_ptr<int32_t>();
  for (int64_t g = 0; g < G; ++g)
    for (int64_t j = 0; j < c0; ++j) g0p[(g * K + pa[g * c0 + j]) * c0 + j] = top.g[g * c0 + j];
  return rows;
}

// Layer 0's batch-norm backward scattered into dP (per_point rows, added) and dQ (per_centroid,
// overwritten), block by block (blocks of whole clouds write disjoint rows of dP). Returns the
// block partials of its bias gradient.
std::vector<double> ScatterFirstLayer(const BackwardPass& b,
                                      const NormGrad& n,
                                      float* pP,
                                      float* pQ) {
  const Level& v = b.v;
  const int64_t G = v.groups, K = v.group, c0 = v.width[0];
  std::vector<double> dbias(v.blocks * c0, 0.0);
  at::parallel_for(0, v.blocks, 1, [&](int64_t b0, int64_t b1) {
    Scratch s(v);
    for (int64_t blk = b0; blk < b1; ++blk) {
      const int64_t end = std::min(G, (blk + 1) * v.block_groups);
      std::vector<float> colsum(c0, 0.0f);
      for (int64_t g0 = blk * v.block_groups; g0 < end; g0 += v.tile_groups) {
        const int64_t g1 = std::min(end, g0 + v.tile_groups);
        v.Gather(g0, g1, s.z.data());
        const float* gi = b.grads[0].data_ptr<float>() + g0 * K * c0;
        for (int64_t g = g0; g < g1; ++g) {
          const int64_t r = (g - g0) * K;
          NormBackwardScatter(gi + r * c0,
                              s.z.data() + r * c0,
                              K,
                              c0,
                              n.a.data(),
                              n.b0.data(),
                              n.b1.data(),
                              v.ball + g * K,
                              pP,
                              pQ + g * c0,
                              colsum.data());
        }
      }
      for (int64_t j = 0; j < c0; ++j) dbias[blk * c0 + j] += colsum[j];
    }
  });
  return dbias;
}

// Layer 0: dz0, its bias gradient and the scatter into per_point / per_centroid. `single`: the
// coefficients of a one-layer level (its gradient is still the sparse one of the last layer).
void FirstLayerBackward(BackwardPass& b,
                        const SparseGrad& top,
                        const NormGrad* single,
                        const std::vector<double>& sums,
                        variable_list* out) {
  const Level& v = b.v;
  const int64_t c0 = v.width[0];
  torch::Tensor dP = torch::zeros({v.points, c0}, torch::kFloat32);
  torch::Tensor dQ = torch::empty({v.groups, c0}, torch::kFloat32);
  if (single) b.grads[0] = SparseGradRows(v, top);
  const NormGrad n = single ? *single : b.Grad(0, sums);
  (*out)[kInputs + 1] = n.dgamma;
  (*out)[kInputs + 2] = n.dbeta;
  const std::vector<double> dbias =
      ScatterFirstLayer(b, n, dP.data_ptr<float>(), dQ.data_ptr<float>());
  (*out)[kInputs] = FloatTensor(SumBlocks(dbias, v.blocks, c0), {c0});
  (*out)[0] = dP;
  (*out)[1] = dQ;
}

variable_list GroupedMlpTrainingFunction::backward(AutogradContext* ctx,
                                                   variable_list grad_outputs) {
  const variable_list tensors = ctx->get_saved_variables();
  GroupedLevelInput in{tensors[0],
                       tensors[1],
                       tensors[2],
                       ctx->saved_data["group"].toInt(),
                       ctx->saved_data["groups_per_cloud"].toInt()};
  std::vector<GroupedLayer> params = UnpackLayers(tensors);
  for (GroupedLayer& p : params) p.gamma = Contiguous(p.gamma);
  const Level v(in, params);
  BackwardPass b(ctx, v, params);
  const int64_t last = b.last;
  variable_list out(tensors.size() + 5);

  const SparseGrad top = LastLayerSparseGrad(ctx, b, grad_outputs[0]);
  const NormGrad ng = b.Grad(last, top.sums);
  const int64_t slot_last = LayerSlot(last);
  out[slot_last + (last > 0 ? 2 : 1)] = ng.dgamma;
  out[slot_last + (last > 0 ? 3 : 2)] = ng.dbeta;
  std::vector<double> sums = top.sums;
  if (v.layers > 1) sums = LastLayerBackward(ctx, b, top, ng, &out);
  // Middle layers, from last − 1 down to 1: dz_i, then dW_i, db_i and g_(i−1).
  for (int64_t i = last - 1; i >= 1; --i) sums = MiddleLayerBackward(b, i, sums, &out);
  FirstLayerBackward(b, top, v.layers == 1 ? &ng : nullptr, sums, &out);
  return out;
}

}  // namespace

torch::Tensor GroupedMlpTraining(const GroupedLevelInput& input,
                                 const std::vector<GroupedLayer>& layers,
                                 double momentum,
                                 double eps) {
  std::vector<torch::Tensor> tensors = {input.per_point, input.per_centroid, input.ball};
  for (size_t i = 0; i < layers.size(); ++i) {
    if (i > 0) tensors.push_back(layers[i].weight);
    for (const torch::Tensor& t : {layers[i].bias,
                                   layers[i].gamma,
                                   layers[i].beta,
                                   layers[i].running_mean,
                                   layers[i].running_var})
      tensors.push_back(t);
  }
  const bool need = NeedsBackward(tensors);
  return GroupedMlpTrainingFunction::apply(
      at::TensorList(tensors), input.group, input.groups_per_cloud, momentum, eps, need);
}

}  // namespace gf
