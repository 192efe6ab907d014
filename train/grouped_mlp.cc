#include "train/grouped_mlp.h"

#include "train/tile_kernels.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace gf {

namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// Rows of a tile (kept in L1/L2) and of a reduction block (whole clouds, so that the scatter of
// the backward pass writes disjoint rows per block).
constexpr int64_t kTileRows = 256;
constexpr int64_t kBlockRows = 2048;

torch::Tensor Contiguous(const torch::Tensor& t) { return t.detach().contiguous(); }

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

  Level(const GroupedLevelInput& in, const std::vector<GroupedLayer>& params) {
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

  int64_t TileRowsMax() const { return tile_groups * group; }

  // fn(block, first group, end group) for every tile, blocks in parallel (tiles of a block in
  // order).
  template <typename Fn>
  void ForEachTile(const Fn& fn) const {
    at::parallel_for(0, blocks, 1, [&](int64_t b0, int64_t b1) {
      for (int64_t b = b0; b < b1; ++b) {
        const int64_t end = std::min(groups, (b + 1) * block_groups);
        for (int64_t g = b * block_groups; g < end; g += tile_groups)
          fn(b, g, std::min(end, g + tile_groups));
      }
    });
  }

  // z0 = (P[ball] − Q) + b0 for the rows of groups [g0, g1).
  void Gather(int64_t g0, int64_t g1, float* z) const {
    GatherRows(P, Q, ball, bias[0], width[0], g0, g1, group, z);
  }
};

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

class GroupedMlpTrainingFunction : public torch::autograd::Function<GroupedMlpTrainingFunction> {
 public:
  static torch::Tensor forward(AutogradContext* ctx,
                               at::TensorList tensors,
                               int64_t group,
                               int64_t groups_per_cloud,
                               double momentum,
                               double eps,
                               bool need_backward) {
    const int64_t layers = (static_cast<int64_t>(tensors.size()) - kInputs + 1) / 6;
    GroupedLevelInput in{tensors[0], tensors[1], tensors[2], group, groups_per_cloud};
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
    const Level v(in, params);
    const int64_t L = layers, K = v.group, R = v.rows, G = v.groups;
    const int64_t last = L - 1, c_last = v.width[last];
    std::vector<Norm> norms(L);
    std::vector<torch::Tensor> stored(L);  // pre-activations of layers 1..L−2
    for (int64_t i = 1; i + 1 < L; ++i) stored[i] = torch::empty({R, v.width[i]}, torch::kFloat32);
    // Pre-activation z_i of the rows of groups [g0, g1) (stored layers: a pointer into the store).
    const auto pre = [&](int64_t i, int64_t g0, int64_t g1, Scratch& s) -> const float* {
      if (i == 0) {
        v.Gather(g0, g1, s.z.data());
        return s.z.data();
      }
      return stored[i].data_ptr<float>() + g0 * K * v.width[i];
    };
    // z_i computed from layer i − 1 into `out`.
    const auto compute = [&](int64_t i, int64_t g0, int64_t g1, Scratch& s, float* out) {
      const int64_t rows = (g1 - g0) * K, c = v.width[i], cp = v.width[i - 1];
      AffineRelu(pre(i - 1, g0, g1, s),
                 rows,
                 cp,
                 norms[i - 1].scale.data(),
                 norms[i - 1].offset.data(),
                 s.a.data());
      for (int64_t r = 0; r < rows; ++r) std::copy(v.bias[i], v.bias[i] + c, out + r * c);
      SmallGemm(rows, c, cp, s.a.data(), cp, 1, v.Wt[i], c, out, c, true);
    };

    std::vector<float> mx(G * c_last), mn(G * c_last);
    std::vector<int32_t> amx(G * c_last), amn(G * c_last);
    const int64_t c_prev = L > 1 ? v.width[L - 2] : 0;
    std::vector<float> gram_partial(need_backward && L > 1 ? v.blocks * c_prev * c_prev : 0, 0.0f);
    std::vector<double> suma_partial(need_backward && L > 1 ? v.blocks * c_prev : 0, 0.0);
    for (int64_t i = 0; i < L; ++i) {
      const int64_t c = v.width[i];
      // Shift of the moments: the layer's first row.
      std::vector<float> shift(c);
      {
        Scratch s(v);
        if (i == 0) {
          v.Gather(0, 1, s.z.data());
          std::copy(s.z.begin(), s.z.begin() + c, shift.begin());
        } else {
          compute(i, 0, 1, s, s.y.data());
          std::copy(s.y.begin(), s.y.begin() + c, shift.begin());
        }
      }
      std::vector<double> partial(v.blocks * 2 * c, 0.0);
      at::parallel_for(0, v.blocks, 1, [&](int64_t b0, int64_t b1) {
        Scratch s(v);
        for (int64_t b = b0; b < b1; ++b) {
          const int64_t end = std::min(G, (b + 1) * v.block_groups);
          for (int64_t g0 = b * v.block_groups; g0 < end; g0 += v.tile_groups) {
            const int64_t g1 = std::min(end, g0 + v.tile_groups), rows = (g1 - g0) * K;
            const float* z;
            if (i == 0) {
              z = pre(0, g0, g1, s);
            } else {
              float* out = i < last ? stored[i].data_ptr<float>() + g0 * K * c : s.y.data();
              compute(i, g0, g1, s, out);
              z = out;
            }
            AddMoments(z, rows, c, shift.data(), partial.data() + b * 2 * c);
            if (i != last) continue;
            for (int64_t g = g0; g < g1; ++g)
              GroupExtremes(z + (g - g0) * K * c,
                            K,
                            c,
                            mx.data() + g * c,
                            amx.data() + g * c,
                            mn.data() + g * c,
                            amn.data() + g * c);
            if (!need_backward || L == 1) continue;
            // Input of the last layer (s.a, from compute): Gram matrix and column sums.
            SmallGemm(c_prev,
                      c_prev,
                      rows,
                      s.a.data(),
                      1,
                      c_prev,
                      s.a.data(),
                      c_prev,
                      gram_partial.data() + b * c_prev * c_prev,
                      c_prev,
                      true);
            AddColumnSums(s.a.data(), rows, c_prev, suma_partial.data() + b * c_prev);
          }
        }
      });
      // Statistics → batch-norm of layer i (as BatchNormReluTraining).
      const std::vector<double> sums = SumBlocks(partial, v.blocks, 2 * c);
      Norm& n = norms[i];
      n.mean.resize(c);
      n.invstd.resize(c);
      n.scale.resize(c);
      n.offset.resize(c);
      n.sum.resize(c);
      std::vector<float> var_unbiased(c);
      const torch::Tensor gamma = Contiguous(params[i].gamma), beta = Contiguous(params[i].beta);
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
        params[i]
            .running_mean.mul_(1.0 - momentum)
            .add_(torch::from_blob(n.mean.data(), {c}, torch::kFloat32), momentum);
        params[i]
            .running_var.mul_(1.0 - momentum)
            .add_(torch::from_blob(var_unbiased.data(), {c}, torch::kFloat32), momentum);
      }
    }
    // Pooled output: the selected extreme of z through the last batch-norm + ReLU.
    torch::Tensor pooled = torch::empty({G, c_last}, torch::kFloat32);
    torch::Tensor zsel = torch::empty({G, c_last}, torch::kFloat32);
    torch::Tensor arg = torch::empty({G, c_last}, torch::TensorOptions().dtype(torch::kInt32));
    {
      const Norm& n = norms[last];
      float* po = pooled.data_ptr<float>();
      float* pz = zsel.data_ptr<float>();
      int32_t* pa = arg.data_ptr<int32_t>();
      for (int64_t g = 0; g < G; ++g)
        for (int64_t j = 0; j < c_last; ++j) {
          const int64_t e = g * c_last + j;
          const bool use_max = n.scale[j] >= 0.0f;
          pz[e] = use_max ? mx[e] : mn[e];
          pa[e] = use_max ? amx[e] : amn[e];
          const float y = pz[e] * n.scale[j] + n.offset[j];
          po[e] = y > 0.0f ? y : 0.0f;
        }
    }
    if (!need_backward) return pooled;
    // Running statistics are not needed (and change in place with every pass).
    std::vector<torch::Tensor> keep = tensors.vec();
    for (int64_t i = 0; i < L; ++i) {
      const int64_t s = LayerSlot(i) + (i > 0 ? 4 : 3);
      keep[s] = keep[s + 1] = torch::Tensor();
    }
    ctx->save_for_backward(keep);
    ctx->saved_data["group"] = group;
    ctx->saved_data["groups_per_cloud"] = groups_per_cloud;
    ctx->saved_data["zsel"] = zsel;
    ctx->saved_data["arg"] = arg;
    for (int64_t i = 1; i + 1 < L; ++i) ctx->saved_data["z" + std::to_string(i)] = stored[i];
    for (int64_t i = 0; i < L; ++i) {
      const std::string k = std::to_string(i);
      const int64_t c = v.width[i];
      ctx->saved_data["mean" + k] = torch::from_blob(norms[i].mean.data(), {c}).clone();
      ctx->saved_data["invstd" + k] = torch::from_blob(norms[i].invstd.data(), {c}).clone();
      ctx->saved_data["scale" + k] = torch::from_blob(norms[i].scale.data(), {c}).clone();
      ctx->saved_data["offset" + k] = torch::from_blob(norms[i].offset.data(), {c}).clone();
      ctx->saved_data["sum" + k] =
          torch::from_blob(norms[i].sum.data(), {c}, torch::kFloat64).clone();
    }
    if (L > 1) {
      ctx->saved_data["gram"] =
          torch::from_blob(SumBlocks(gram_partial, v.blocks, c_prev * c_prev).data(),
                           {c_prev, c_prev},
                           torch::kFloat64)
              .clone();
      ctx->saved_data["suma"] =
          torch::from_blob(
              SumBlocks(suma_partial, v.blocks, c_prev).data(), {c_prev}, torch::kFloat64)
              .clone();
    }
    return pooled;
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

variable_list GroupedMlpTrainingFunction::backward(AutogradContext* ctx,
                                                   variable_list grad_outputs) {
  const variable_list tensors = ctx->get_saved_variables();
  const int64_t layers = (static_cast<int64_t>(tensors.size()) - kInputs + 1) / 6;
  const int64_t group = ctx->saved_data["group"].toInt();
  GroupedLevelInput in{
      tensors[0], tensors[1], tensors[2], group, ctx->saved_data["groups_per_cloud"].toInt()};
  std::vector<GroupedLayer> params(layers);
  for (int64_t i = 0; i < layers; ++i) {
    int64_t s = LayerSlot(i);
    if (i > 0) params[i].weight = tensors[s++];
    params[i].bias = tensors[s];
    params[i].gamma = Contiguous(tensors[s + 1]);
  }
  const Level v(in, params);
  const int64_t L = layers, K = v.group, R = v.rows, G = v.groups, last = L - 1;
  const int64_t c_last = v.width[last];
  std::vector<torch::Tensor> mean(L), invstd(L), scale(L), offset(L), stored(L), grads(L);
  for (int64_t i = 0; i < L; ++i) {
    const std::string k = std::to_string(i);
    mean[i] = ctx->saved_data["mean" + k].toTensor();
    invstd[i] = ctx->saved_data["invstd" + k].toTensor();
    scale[i] = ctx->saved_data["scale" + k].toTensor();
    offset[i] = ctx->saved_data["offset" + k].toTensor();
    if (i >= 1 && i + 1 < L) stored[i] = ctx->saved_data["z" + k].toTensor();
    if (i < last) grads[i] = torch::empty({R, v.width[i]}, torch::kFloat32);
  }
  const auto pre = [&](int64_t i, int64_t g0, int64_t g1, float* scratch) -> const float* {
    if (i == 0) {
      v.Gather(g0, g1, scratch);
      return scratch;
    }
    return stored[i].data_ptr<float>() + g0 * K * v.width[i];
  };
  const torch::Tensor dpooled = grad_outputs[0].contiguous();
  const torch::Tensor zsel = ctx->saved_data["zsel"].toTensor();
  const torch::Tensor arg = ctx->saved_data["arg"].toTensor();
  const float* pd = dpooled.data_ptr<float>();
  const float* pz = zsel.data_ptr<float>();
  const int32_t* pa = arg.data_ptr<int32_t>();
  variable_list out(tensors.size() + 5);

  // Last layer: the gradient reaching it is sparse (selected rows); g = dpooled where ReLU passed.
  std::vector<float> gsel(G * c_last);
  std::vector<double> sums(2 * c_last, 0.0);
  {
    const float* s = scale[last].data_ptr<float>();
    const float* o = offset[last].data_ptr<float>();
    for (int64_t g = 0; g < G; ++g)
      for (int64_t j = 0; j < c_last; ++j) {
        const int64_t e = g * c_last + j;
        gsel[e] = pz[e] * s[j] + o[j] > 0.0f ? pd[e] : 0.0f;
        sums[j] += gsel[e];
        sums[c_last + j] += double(gsel[e]) * pz[e];
      }
  }
  NormGrad ng = MakeNormGrad(sums,
                             mean[last].data_ptr<float>(),
                             invstd[last].data_ptr<float>(),
                             params[last].gamma.data_ptr<float>(),
                             c_last,
                             R);
  const int64_t slot_last = LayerSlot(last);
  out[slot_last + (last > 0 ? 2 : 1)] = ng.dgamma;
  out[slot_last + (last > 0 ? 3 : 2)] = ng.dbeta;

  // Last layer: dz = a·g_sparse + b0 + b1·z is dense; its weight gradient and the gradient of its
  // input (masked by the ReLU of layer last − 1: g_prev, stored, with its moments) follow from
  // the Gram matrix and M = Wᵀ diag(b1) W, plus the sparse rows.
  std::vector<double> dW_last, db_last;
  if (L > 1) {
    const int64_t cp = v.width[last - 1];
    const float* W = v.W[last];
    const float* b = v.bias[last];
    const std::vector<double> gram = [&] {
      const torch::Tensor t = ctx->saved_data["gram"].toTensor();
      return std::vector<double>(t.data_ptr<double>(), t.data_ptr<double>() + cp * cp);
    }();
    const torch::Tensor suma_t = ctx->saved_data["suma"].toTensor();
    const double* suma = suma_t.data_ptr<double>();
    const double* zsum =
        ctx->saved_data["sum" + std::to_string(last)].toTensor().data_ptr<double>();
    // Dense part of dW = Σ_r (b0 + b1·z_r) a_rᵀ = b0 ⊗ Σa + diag(b1)·(W·Gram + b ⊗ Σa).
    dW_last.assign(c_last * cp, 0.0);
    db_last.assign(c_last, 0.0);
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
        dW_last[c * cp + j] = ng.b0d[c] * suma[j] + ng.b1d[c] * (wg[j] + double(b[c]) * suma[j]);
      db_last[c] = ng.ad[c] * sums[c] + R * ng.b0d[c] + ng.b1d[c] * zsum[c];
      // M += W[c]ᵀ b1[c] W[c], v += W[c]ᵀ (b0[c] + b1[c]·b[c]).
      const double vc = ng.b0d[c] + ng.b1d[c] * double(b[c]);
      for (int64_t j = 0; j < cp; ++j) {
        const double t = double(W[c * cp + j]) * ng.b1d[c];
        double* mj = Md.data() + j * cp;
        for (int64_t k = 0; k < cp; ++k) mj[k] += t * double(W[c * cp + k]);
        vd[j] += double(W[c * cp + j]) * vc;
      }
    }
    // da = a·M + v with M = Wᵀ diag(b1) W, v = Wᵀ (b0 + b1·b); then the sparse rows.
    std::vector<float> M(Md.begin(), Md.end()), vv(vd.begin(), vd.end());
    std::vector<double> moments(v.blocks * 2 * cp, 0.0);
    std::vector<float> dw_sparse(v.blocks * c_last * cp, 0.0f);
    const float* sp = scale[last - 1].data_ptr<float>();
    const float* op = offset[last - 1].data_ptr<float>();
    at::parallel_for(0, v.blocks, 1, [&](int64_t b0, int64_t b1) {
      Scratch s(v);
      for (int64_t blk = b0; blk < b1; ++blk) {
        const int64_t end = std::min(G, (blk + 1) * v.block_groups);
        for (int64_t g0 = blk * v.block_groups; g0 < end; g0 += v.tile_groups) {
          const int64_t g1 = std::min(end, g0 + v.tile_groups), rows = (g1 - g0) * K;
          const float* z = pre(last - 1, g0, g1, s.z.data());
          AffineRelu(z, rows, cp, sp, op, s.a.data());
          float* da = s.d.data();
          for (int64_t r = 0; r < rows; ++r) std::copy(vv.begin(), vv.end(), da + r * cp);
          SmallGemm(rows, cp, cp, s.a.data(), cp, 1, M.data(), cp, da, cp, true);
          float* dws = dw_sparse.data() + blk * c_last * cp;
          for (int64_t g = g0; g < g1; ++g)
            for (int64_t c = 0; c < c_last; ++c) {
              const float gv = gsel[g * c_last + c];
              if (gv == 0.0f) continue;
              const float w = ng.a[c] * gv;
              const int64_t r = (g - g0) * K + pa[g * c_last + c];
              AddScaled(w, W + c * cp, cp, da + r * cp);
              AddScaled(w, s.a.data() + r * cp, cp, dws + c * cp);
            }
          float* gout = grads[last - 1].data_ptr<float>() + g0 * K * cp;
          MaskPositive(s.a.data(), da, rows * cp, gout);
          AddGradMoments(gout, z, rows, cp, moments.data() + blk * 2 * cp);
        }
      }
    });
    const std::vector<double> sparse = SumBlocks(dw_sparse, v.blocks, c_last * cp);
    for (int64_t e = 0; e < c_last * cp; ++e) dW_last[e] += sparse[e];
    out[slot_last] = FloatTensor(dW_last, {c_last, cp});
    out[slot_last + 1] = FloatTensor(db_last, {c_last});
    sums = SumBlocks(moments, v.blocks, 2 * cp);
  }

  // Middle layers, from last − 1 down to 1: dz_i, then dW_i, db_i and g_(i−1).
  for (int64_t i = last - 1; i >= 1; --i) {
    const int64_t c = v.width[i], cp = v.width[i - 1];
    const NormGrad n = MakeNormGrad(sums,
                                    mean[i].data_ptr<float>(),
                                    invstd[i].data_ptr<float>(),
                                    params[i].gamma.data_ptr<float>(),
                                    c,
                                    R);
    const int64_t slot = LayerSlot(i);
    out[slot + 2] = n.dgamma;
    out[slot + 3] = n.dbeta;
    std::vector<double> moments(v.blocks * 2 * cp, 0.0), dbias(v.blocks * c, 0.0);
    std::vector<float> dw(v.blocks * c * cp, 0.0f);
    const float* sp = scale[i - 1].data_ptr<float>();
    const float* op = offset[i - 1].data_ptr<float>();
    at::parallel_for(0, v.blocks, 1, [&](int64_t b0, int64_t b1) {
      Scratch s(v);
      for (int64_t blk = b0; blk < b1; ++blk) {
        const int64_t end = std::min(G, (blk + 1) * v.block_groups);
        for (int64_t g0 = blk * v.block_groups; g0 < end; g0 += v.tile_groups) {
          const int64_t g1 = std::min(end, g0 + v.tile_groups), rows = (g1 - g0) * K;
          const float* z = stored[i].data_ptr<float>() + g0 * K * c;
          const float* gi = grads[i].data_ptr<float>() + g0 * K * c;
          float* dz = s.y.data();
          NormBackwardRows(
              gi, z, rows, c, n.a.data(), n.b0.data(), n.b1.data(), dz, dbias.data() + blk * c);
          const float* zp = pre(i - 1, g0, g1, s.z.data());
          AffineRelu(zp, rows, cp, sp, op, s.a.data());
          SmallGemm(c, cp, rows, dz, 1, c, s.a.data(), cp, dw.data() + blk * c * cp, cp, true);
          float* da = s.d.data();
          SmallGemm(rows, cp, c, dz, c, 1, v.W[i], cp, da, cp, false);
          float* gout = grads[i - 1].data_ptr<float>() + g0 * K * cp;
          MaskPositive(s.a.data(), da, rows * cp, gout);
          AddGradMoments(gout, zp, rows, cp, moments.data() + blk * 2 * cp);
        }
      }
    });
    out[slot] = FloatTensor(SumBlocks(dw, v.blocks, c * cp), {c, cp});
    out[slot + 1] = FloatTensor(SumBlocks(dbias, v.blocks, c), {c});
    sums = SumBlocks(moments, v.blocks, 2 * cp);
  }

  // Layer 0: dz0, its bias gradient and the scatter into per_point / per_centroid.
  const int64_t c0 = v.width[0];
  torch::Tensor dP = torch::zeros({v.points, c0}, torch::kFloat32);
  torch::Tensor dQ = torch::empty({G, c0}, torch::kFloat32);
  {
    std::vector<double> gsums = sums;
    if (L == 1) {
      // The sparse gradient of a single layer as dense rows.
      grads[0] = torch::zeros({R, c0}, torch::kFloat32);
      float* g0p = grads[0].data_ptr<float>();
      for (int64_t g = 0; g < G; ++g)
        for (int64_t j = 0; j < c0; ++j) g0p[(g * K + pa[g * c0 + j]) * c0 + j] = gsel[g * c0 + j];
    }
    const NormGrad n = L == 1 ? ng
                              : MakeNormGrad(gsums,
                                             mean[0].data_ptr<float>(),
                                             invstd[0].data_ptr<float>(),
                                             params[0].gamma.data_ptr<float>(),
                                             c0,
                                             R);
    out[kInputs + 1] = n.dgamma;
    out[kInputs + 2] = n.dbeta;
    std::vector<double> dbias(v.blocks * c0, 0.0);
    float* pP = dP.data_ptr<float>();
    float* pQ = dQ.data_ptr<float>();
    at::parallel_for(0, v.blocks, 1, [&](int64_t b0, int64_t b1) {
      Scratch s(v);
      for (int64_t blk = b0; blk < b1; ++blk) {
        const int64_t end = std::min(G, (blk + 1) * v.block_groups);
        std::vector<float> colsum(c0, 0.0f);
        for (int64_t g0 = blk * v.block_groups; g0 < end; g0 += v.tile_groups) {
          const int64_t g1 = std::min(end, g0 + v.tile_groups);
          v.Gather(g0, g1, s.z.data());
          const float* gi = grads[0].data_ptr<float>() + g0 * K * c0;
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
    out[kInputs] = FloatTensor(SumBlocks(dbias, v.blocks, c0), {c0});
  }
  out[0] = dP;
  out[1] = dQ;
  return out;
}

// ---- Inference with folded batch-norm ----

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
    at::parallel_for(0, v.blocks, 1, [&](int64_t b0, int64_t b1) {
      std::vector<std::vector<float>> acts = TileBuffers(v);
      std::vector<int32_t> which(c_last);
      for (int64_t blk = b0; blk < b1; ++blk) {
        const int64_t end = std::min(v.groups, (blk + 1) * v.block_groups);
        for (int64_t g0 = blk * v.block_groups; g0 < end; g0 += v.tile_groups) {
          const int64_t g1 = std::min(end, g0 + v.tile_groups);
          FoldedTile(v, g0, g1, acts);
          for (int64_t g = g0; g < g1; ++g)
            GroupArgMax(acts.back().data() + (g - g0) * v.group * c_last,
                        v.group,
                        c_last,
                        po + g * c_last,
                        which.data());
        }
      }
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
    at::parallel_for(0, v.blocks, 1, [&](int64_t b0, int64_t b1) {
      std::vector<std::vector<float>> acts = TileBuffers(v), grads = TileBuffers(v);
      std::vector<float> best(c_last);
      std::vector<int32_t> which(c_last);
      for (int64_t blk = b0; blk < b1; ++blk) {
        const int64_t end = std::min(v.groups, (blk + 1) * v.block_groups);
        for (int64_t g0 = blk * v.block_groups; g0 < end; g0 += v.tile_groups) {
          const int64_t g1 = std::min(end, g0 + v.tile_groups), rows = (g1 - g0) * K;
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
        }
      }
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

bool NeedsBackward(const std::vector<torch::Tensor>& tensors) {
  if (!torch::GradMode::is_enabled()) return false;
  for (const torch::Tensor& t : tensors)
    if (t.defined() && t.requires_grad()) return true;
  return false;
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
