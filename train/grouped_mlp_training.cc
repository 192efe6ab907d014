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
      v.ForEachTile([&] { return Scratch(v); },
                    [&](Scratch& s, int64_t b, int64_t g0, int64_t g1) {
                      const int64_t rows = (g1 - g0) * K;
                      const float* z;
                      if (i == 0) {
                        z = pre(0, g0, g1, s);
                      } else {
                        float* out =
                            i < last ? stored[i].data_ptr<float>() + g0 * K * c : s.y.data();
                        compute(i, g0, g1, s, out);
                        z = out;
                      }
                      AddMoments(z, rows, c, shift.data(), partial.data() + b * 2 * c);
                      if (i != last) return;
                      for (int64_t g = g0; g < g1; ++g)
                        GroupExtremes(z + (g - g0) * K * c,
                                      K,
                                      c,
                                      mx.data() + g * c,
                                      amx.data() + g * c,
                                      mn.data() + g * c,
                                      amn.data() + g * c);
                      if (!need_backward || L == 1) return;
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
    v.ForEachTile([&] { return Scratch(v); },
                  [&](Scratch& s, int64_t blk, int64_t g0, int64_t g1) {
                    const int64_t rows = (g1 - g0) * K;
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
    v.ForEachTile(
        [&] { return Scratch(v); },
        [&](Scratch& s, int64_t blk, int64_t g0, int64_t g1) {
          const int64_t rows = (g1 - g0) * K;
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
