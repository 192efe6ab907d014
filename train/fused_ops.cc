#include "train/fused_ops.h"

#include <ATen/Parallel.h>
#include <malloc.h>

#include <algorithm>
#include <vector>

namespace gf {

namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// Row blocks of a reduction: fixed by the row count only.
int64_t BlockCount(int64_t rows) { return std::clamp<int64_t>(rows / 512, 1, 64); }

// Per-channel sums over rows, block by block (in parallel), then added in block order.
// `row_sums(first, last, acc)` adds rows [first, last) into acc (2·channels doubles).
template <typename RowSums>
std::vector<double> BlockedSums(int64_t rows, int64_t channels, const RowSums& row_sums) {
  const int64_t blocks = BlockCount(rows);
  std::vector<double> partial(static_cast<size_t>(blocks * 2 * channels), 0.0);
  at::parallel_for(0, blocks, 1, [&](int64_t b0, int64_t b1) {
    for (int64_t b = b0; b < b1; ++b) {
      const int64_t first = rows * b / blocks, last = rows * (b + 1) / blocks;
      row_sums(first, last, partial.data() + b * 2 * channels);
    }
  });
  std::vector<double> total(static_cast<size_t>(2 * channels), 0.0);
  for (int64_t b = 0; b < blocks; ++b)
    for (int64_t c = 0; c < 2 * channels; ++c) total[c] += partial[b * 2 * channels + c];
  return total;
}

class BatchNormReluFunction : public torch::autograd::Function<BatchNormReluFunction> {
 public:
  static torch::Tensor forward(AutogradContext* ctx,
                               const torch::Tensor& x_in,
                               const torch::Tensor& gamma,
                               const torch::Tensor& beta,
                               torch::Tensor running_mean,
                               torch::Tensor running_var,
                               double momentum,
                               double eps) {
    const torch::Tensor x = x_in.contiguous();
    const int64_t rows = x.size(0), channels = x.size(1);
    const float* px = x.data_ptr<float>();
    // Sum and sum of squares per channel, around a shift (the first row) for accuracy.
    std::vector<float> shift0(px, px + channels);
    const float* shift = shift0.data();
    const std::vector<double> sums =
        BlockedSums(rows, channels, [&](int64_t r0, int64_t r1, double* acc) {
          // Float sums over sub-blocks of ≤ 128 rows (vectorised), added up in double.
          std::vector<float> sv(2 * channels);
          float* __restrict s = sv.data();
          float* __restrict q = sv.data() + channels;
          for (int64_t r = r0; r < r1; r += 128) {
            std::fill(sv.begin(), sv.end(), 0.0f);
            for (int64_t k = r; k < std::min(r1, r + 128); ++k) {
              const float* __restrict row = px + k * channels;
              for (int64_t c = 0; c < channels; ++c) {
                const float d = row[c] - shift[c];
                s[c] += d;
                q[c] += d * d;
              }
            }
            for (int64_t c = 0; c < 2 * channels; ++c) acc[c] += sv[c];
          }
        });
    torch::Tensor mean = torch::empty({channels}, torch::kFloat32);
    torch::Tensor invstd = torch::empty({channels}, torch::kFloat32);
    torch::Tensor var_unbiased = torch::empty({channels}, torch::kFloat32);
    float* pm = mean.data_ptr<float>();
    float* pi = invstd.data_ptr<float>();
    float* pv = var_unbiased.data_ptr<float>();
    for (int64_t c = 0; c < channels; ++c) {
      const double m = sums[c] / rows;
      const double var = std::max(0.0, sums[channels + c] / rows - m * m);
      pm[c] = static_cast<float>(m + shift0[c]);
      pi[c] = static_cast<float>(1.0 / std::sqrt(var + eps));
      pv[c] = static_cast<float>(var * rows / std::max<double>(rows - 1, 1));
    }
    {
      torch::NoGradGuard no_grad;
      running_mean.mul_(1.0 - momentum).add_(mean, momentum);
      running_var.mul_(1.0 - momentum).add_(var_unbiased, momentum);
    }
    const torch::Tensor g = gamma.detach().contiguous(), b = beta.detach().contiguous();
    std::vector<float> scale(channels), offset(channels);
    for (int64_t c = 0; c < channels; ++c) {
      scale[c] = g.data_ptr<float>()[c] * pi[c];
      offset[c] = b.data_ptr<float>()[c] - pm[c] * scale[c];
    }
    torch::Tensor y = torch::empty_like(x);
    float* py = y.data_ptr<float>();
    const float* __restrict sc = scale.data();
    const float* __restrict of = offset.data();
    at::parallel_for(0, rows, 256, [&](int64_t r0, int64_t r1) {
      for (int64_t r = r0; r < r1; ++r) {
        const float* __restrict in = px + r * channels;
        float* __restrict out = py + r * channels;
        for (int64_t c = 0; c < channels; ++c) {
          const float v = in[c] * sc[c] + of[c];
          out[c] = v > 0.0f ? v : 0.0f;
        }
      }
    });
    ctx->save_for_backward({x, y, gamma, mean, invstd});
    return y;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &x = saved[0], &y = saved[1], &gamma = saved[2], &mean = saved[3],
                        &invstd = saved[4];
    const torch::Tensor gy = grad_outputs[0].contiguous();
    const int64_t rows = x.size(0), channels = x.size(1);
    const float *px = x.data_ptr<float>(), *py = y.data_ptr<float>(), *pg = gy.data_ptr<float>();
    // Σ g and Σ g·x over rows where the ReLU passed.
    const std::vector<double> sums =
        BlockedSums(rows, channels, [&](int64_t r0, int64_t r1, double* acc) {
          std::vector<float> sv(2 * channels);
          float* __restrict s = sv.data();
          float* __restrict sx = sv.data() + channels;
          for (int64_t r = r0; r < r1; r += 128) {
            std::fill(sv.begin(), sv.end(), 0.0f);
            for (int64_t k = r; k < std::min(r1, r + 128); ++k) {
              const float* __restrict xr = px + k * channels;
              const float* __restrict yr = py + k * channels;
              const float* __restrict gr = pg + k * channels;
              for (int64_t c = 0; c < channels; ++c) {
                const float gv = gr[c];
                const float g = yr[c] > 0.0f ? gv : 0.0f;
                s[c] += g;
                sx[c] += g * xr[c];
              }
            }
            for (int64_t c = 0; c < 2 * channels; ++c) acc[c] += sv[c];
          }
        });
    const torch::Tensor gm = gamma.detach().contiguous();
    torch::Tensor dgamma = torch::empty({channels}, torch::kFloat32);
    torch::Tensor dbeta = torch::empty({channels}, torch::kFloat32);
    std::vector<float> a(channels), b0(channels), b1(channels);
    for (int64_t c = 0; c < channels; ++c) {
      const double m = mean.data_ptr<float>()[c], is = invstd.data_ptr<float>()[c];
      const double sum_g = sums[c], sum_gxhat = is * (sums[channels + c] - m * sums[c]);
      dgamma.data_ptr<float>()[c] = static_cast<float>(sum_gxhat);
      dbeta.data_ptr<float>()[c] = static_cast<float>(sum_g);
      // dx = a·g − a·Σg/M − a·x̂·Σ(g·x̂)/M, with x̂ = (x − μ)·invstd.
      const double ac = gm.data_ptr<float>()[c] * is;
      const double s1 = sum_g / rows, s2 = sum_gxhat / rows;
      a[c] = static_cast<float>(ac);
      b0[c] = static_cast<float>(-ac * s1 + ac * is * s2 * m);
      b1[c] = static_cast<float>(-ac * is * s2);
    }
    torch::Tensor dx = torch::empty_like(x);
    float* pdx = dx.data_ptr<float>();
    const float* __restrict pa = a.data();
    const float* __restrict p0 = b0.data();
    const float* __restrict p1 = b1.data();
    at::parallel_for(0, rows, 256, [&](int64_t r0, int64_t r1) {
      for (int64_t r = r0; r < r1; ++r) {
        const float* __restrict xr = px + r * channels;
        const float* __restrict yr = py + r * channels;
        const float* __restrict gr = pg + r * channels;
        float* __restrict out = pdx + r * channels;
        for (int64_t c = 0; c < channels; ++c) {
          const float gv = gr[c];
          const float g = yr[c] > 0.0f ? gv : 0.0f;
          out[c] = pa[c] * g + p0[c] + p1[c] * xr[c];
        }
      }
    });
    return {dx, dgamma, dbeta, torch::Tensor(), torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

class GroupMaxFunction : public torch::autograd::Function<GroupMaxFunction> {
 public:
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& x_in, int64_t group) {
    const torch::Tensor x = x_in.contiguous();
    const int64_t channels = x.size(1), rows = x.size(0) / group;
    torch::Tensor out = torch::empty({rows, channels}, x.options());
    torch::Tensor arg = torch::empty({rows, channels}, torch::TensorOptions().dtype(torch::kInt32));
    const float* px = x.data_ptr<float>();
    float* po = out.data_ptr<float>();
    int32_t* pa = arg.data_ptr<int32_t>();
    at::parallel_for(0, rows, 16, [&](int64_t r0, int64_t r1) {
      for (int64_t r = r0; r < r1; ++r) {
        float* best = po + r * channels;
        int32_t* which = pa + r * channels;
        const float* base = px + r * group * channels;
        std::copy(base, base + channels, best);
        std::fill(which, which + channels, 0);
        for (int64_t k = 1; k < group; ++k) {
          const float* row = base + k * channels;
          const int32_t kk = static_cast<int32_t>(k);
          for (int64_t c = 0; c < channels; ++c) {  // branch-free, so it vectorises
            const float v = row[c];
            const bool greater = v > best[c];
            best[c] = greater ? v : best[c];
            which[c] = greater ? kk : which[c];
          }
        }
      }
    });
    ctx->save_for_backward({arg});
    ctx->saved_data["group"] = group;
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const torch::Tensor arg = ctx->get_saved_variables()[0];
    const int64_t group = ctx->saved_data["group"].toInt();
    const torch::Tensor g = grad_outputs[0].contiguous();
    const int64_t rows = g.size(0), channels = g.size(1);
    torch::Tensor dx = torch::zeros({rows * group, channels}, g.options());
    const float* pg = g.data_ptr<float>();
    const int32_t* pa = arg.data_ptr<int32_t>();
    float* pd = dx.data_ptr<float>();
    at::parallel_for(0, rows, 16, [&](int64_t r0, int64_t r1) {
      for (int64_t r = r0; r < r1; ++r)
        for (int64_t c = 0; c < channels; ++c)
          pd[(r * group + pa[r * channels + c]) * channels + c] = pg[r * channels + c];
    });
    return {dx, torch::Tensor()};
  }
};

}  // namespace

void KeepFreedMemoryInProcess() {
  // Up to glibc's maximum (32 MiB on 64-bit): larger blocks are still mapped per allocation.
  mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 1024 * 1024 * 1024);
}

torch::Tensor BatchNormReluTraining(const torch::Tensor& x,
                                    const torch::Tensor& gamma,
                                    const torch::Tensor& beta,
                                    torch::Tensor running_mean,
                                    torch::Tensor running_var,
                                    double momentum,
                                    double eps) {
  return BatchNormReluFunction::apply(x, gamma, beta, running_mean, running_var, momentum, eps);
}

torch::Tensor GroupMax(const torch::Tensor& x, int64_t group) {
  return GroupMaxFunction::apply(x, group);
}

}  // namespace gf
