// The fused grouped-level kernels (train/grouped_mlp.h, train/tile_kernels.h) against the plain
// libtorch composition: forward values, running statistics and every gradient.
#include "train/grouped_mlp.h"

#include "train/tile_kernels.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <vector>

namespace gf {
namespace {

double MaxDiff(const torch::Tensor& a, const torch::Tensor& b) {
  return (a - b).abs().max().item<double>();
}

TEST(SmallGemm, MatchesMatmulForPlainAndTransposedOperands) {
  torch::manual_seed(2);
  for (const auto& [m, k, n] :
       std::vector<std::array<int64_t, 3>>{{7, 5, 16}, {33, 32, 64}, {50, 24, 40}}) {
    const torch::Tensor a = torch::randn({m, k}), b = torch::randn({k, n}),
                        c0 = torch::randn({m, n});
    torch::Tensor c = c0.clone();
    SmallGemm(
        m, n, k, a.data_ptr<float>(), k, 1, b.data_ptr<float>(), n, c.data_ptr<float>(), n, true);
    EXPECT_LT(MaxDiff(c, c0 + torch::matmul(a, b)), 1e-4) << m << " " << k << " " << n;
    // Aᵀ·B with A stored [k, m].
    const torch::Tensor at = a.t().contiguous();
    SmallGemm(
        m, n, k, at.data_ptr<float>(), 1, m, b.data_ptr<float>(), n, c.data_ptr<float>(), n, false);
    EXPECT_LT(MaxDiff(c, torch::matmul(a, b)), 1e-4);
  }
}

// Every output element is the in-order sum of products (multiply, then add), whatever the
// machine's vector width and the kernel's blocking of rows and columns: equal bits, not close.
TEST(SmallGemm, EqualsTheInOrderSumBitForBitForEveryBlockingRemainder) {
  torch::manual_seed(3);
  for (const int64_t m : {1, 5, 6, 7, 13, 48})
    for (const int64_t n : {3, 8, 16, 24, 32, 40, 48, 80})
      for (const bool accumulate : {false, true}) {
        const int64_t k = 9;
        const torch::Tensor a = torch::randn({m, k}), b = torch::randn({k, n}),
                            c0 = torch::randn({m, n});
        torch::Tensor c = c0.clone();
        SmallGemm(m, n, k, a.data_ptr<float>(), k, 1, b.data_ptr<float>(), n,
                  c.data_ptr<float>(), n, accumulate);
        const float* pa = a.data_ptr<float>();
        const float* pb = b.data_ptr<float>();
        int64_t differing = 0;
        for (int64_t i = 0; i < m; ++i)
          for (int64_t j = 0; j < n; ++j) {
            float s = accumulate ? c0.data_ptr<float>()[i * n + j] : 0.0f;
            for (int64_t kk = 0; kk < k; ++kk) s = s + pa[i * k + kk] * pb[kk * n + j];
            differing += s != c.data_ptr<float>()[i * n + j];
          }
        EXPECT_EQ(differing, 0) << "m " << m << " n " << n << " accumulate " << accumulate;
      }
}

TEST(GroupExtremes, FindTheFirstRowReachingTheMaximumAndMinimumOfEveryChannel) {
  torch::manual_seed(4);
  for (const int64_t c : {3, 4, 8, 12, 16, 24, 40}) {
    const int64_t group = 11;
    // Few distinct values, so ties occur and the first row must win.
    const torch::Tensor x = torch::randint(0, 4, {group, c}).to(torch::kFloat32).contiguous();
    const float* px = x.data_ptr<float>();
    std::vector<float> hi(c), lo(c), max_only(c);
    std::vector<int32_t> arg_hi(c), arg_lo(c), arg_max_only(c);
    GroupExtremes(px, group, c, hi.data(), arg_hi.data(), lo.data(), arg_lo.data());
    GroupArgMax(px, group, c, max_only.data(), arg_max_only.data());
    for (int64_t j = 0; j < c; ++j) {
      int32_t first_hi = 0, first_lo = 0;
      for (int32_t r = 1; r < group; ++r) {
        if (px[r * c + j] > px[first_hi * c + j]) first_hi = r;
        if (px[r * c + j] < px[first_lo * c + j]) first_lo = r;
      }
      EXPECT_EQ(arg_hi[j], first_hi) << "c " << c << " channel " << j;
      EXPECT_EQ(arg_lo[j], first_lo) << "c " << c << " channel " << j;
      EXPECT_EQ(arg_max_only[j], first_hi) << "c " << c << " channel " << j;
      EXPECT_EQ(hi[j], px[first_hi * c + j]);
      EXPECT_EQ(lo[j], px[first_lo * c + j]);
      EXPECT_EQ(max_only[j], hi[j]);
    }
  }
}

struct LevelCase {
  std::vector<int64_t> widths;
  int64_t clouds, points, groups_per_cloud, group;
};

struct LevelData {
  torch::Tensor P, Q, ball;
  std::vector<torch::Tensor> W, b, gamma, beta;
};

LevelData MakeLevel(const LevelCase& lc) {
  LevelData d;
  const int64_t c0 = lc.widths[0], groups = lc.clouds * lc.groups_per_cloud;
  d.P = (torch::randn({lc.clouds * lc.points, c0}) * 2 + 0.5).set_requires_grad(true);
  d.Q = torch::randn({groups, c0}).set_requires_grad(true);
  // Ball rows within each group's cloud, with repeats (as ball-query padding gives).
  d.ball = torch::randint(0, lc.points, {groups, lc.group}, torch::kInt64);
  d.ball.select(1, lc.group - 1).copy_(d.ball.select(1, 0));
  d.ball +=
      (torch::div(torch::arange(groups), lc.groups_per_cloud, "floor") * lc.points).unsqueeze(1);
  d.ball = d.ball.reshape({-1}).contiguous();
  for (size_t i = 0; i < lc.widths.size(); ++i) {
    const int64_t c = lc.widths[i];
    d.W.push_back(i == 0 ? torch::Tensor()
                         : (torch::randn({c, lc.widths[i - 1]}) * 0.3).set_requires_grad(true));
    d.b.push_back(torch::randn({c}).set_requires_grad(true));
    // Some negative scales: the pooled extreme is then a minimum of z.
    d.gamma.push_back((torch::rand({c}) * 2 - 0.5).set_requires_grad(true));
    d.beta.push_back(torch::randn({c}).set_requires_grad(true));
  }
  return d;
}

torch::Tensor Reference(const LevelData& d,
                        const LevelCase& lc,
                        std::vector<torch::Tensor>* rm,
                        std::vector<torch::Tensor>* rv,
                        bool folded) {
  const int64_t groups = d.Q.size(0), c0 = lc.widths[0];
  torch::Tensor x = d.P.index_select(0, d.ball).view({groups, lc.group, c0});
  x = (x - d.Q.unsqueeze(1) + d.b[0]).view({groups * lc.group, c0});
  for (size_t i = 0; i < lc.widths.size(); ++i) {
    if (i > 0) x = torch::linear(x, d.W[i], d.b[i]);
    if (!folded)
      x = torch::batch_norm(x, d.gamma[i], d.beta[i], (*rm)[i], (*rv)[i], true, 0.1, 1e-5, false);
    x = torch::relu(x);
  }
  return std::get<0>(x.view({groups, lc.group, lc.widths.back()}).max(1));
}

std::vector<GroupedLayer> Layers(const LevelData& d,
                                 std::vector<torch::Tensor>* rm,
                                 std::vector<torch::Tensor>* rv) {
  std::vector<GroupedLayer> layers(d.b.size());
  for (size_t i = 0; i < layers.size(); ++i)
    layers[i] = {d.W[i],
                 d.b[i],
                 d.gamma[i],
                 d.beta[i],
                 rm ? (*rm)[i] : torch::Tensor(),
                 rv ? (*rv)[i] : torch::Tensor()};
  return layers;
}

std::vector<torch::Tensor> Parameters(const LevelData& d) {
  std::vector<torch::Tensor> p = {d.P, d.Q};
  for (size_t i = 0; i < d.b.size(); ++i) {
    if (i > 0) p.push_back(d.W[i]);
    for (const auto& t : {d.b[i], d.gamma[i], d.beta[i]}) p.push_back(t);
  }
  return p;
}

TEST(GroupedMlp, TrainingMatchesLibtorchForwardStatisticsAndGradients) {
  torch::manual_seed(4);
  for (const LevelCase& lc : {LevelCase{{16, 16, 32}, 3, 40, 8, 16},
                              LevelCase{{16, 24, 20, 40}, 2, 30, 5, 8},
                              LevelCase{{32}, 2, 20, 4, 8}}) {
    const LevelData d = MakeLevel(lc);
    std::vector<torch::Tensor> rm_a, rv_a, rm_b, rv_b;
    for (int64_t c : lc.widths) {
      rm_a.push_back(torch::zeros({c}));
      rv_a.push_back(torch::ones({c}));
      rm_b.push_back(torch::zeros({c}));
      rv_b.push_back(torch::ones({c}));
    }
    const std::vector<torch::Tensor> params = Parameters(d);
    const torch::Tensor ref = Reference(d, lc, &rm_b, &rv_b, false);
    const torch::Tensor gy = torch::randn(ref.sizes());
    const std::vector<torch::Tensor> ref_grads = torch::autograd::grad({ref}, params, {gy});
    const GroupedLevelInput in{d.P, d.Q, d.ball, lc.group, lc.groups_per_cloud};
    const torch::Tensor out = GroupedMlpTraining(in, Layers(d, &rm_a, &rv_a), 0.1, 1e-5);
    EXPECT_LT(MaxDiff(out, ref), 1e-4);
    EXPECT_GT(out.abs().max().item<double>(), 0.5);
    for (size_t i = 0; i < lc.widths.size(); ++i) {
      EXPECT_LT(MaxDiff(rm_a[i], rm_b[i]), 1e-5) << i;
      EXPECT_LT(MaxDiff(rv_a[i], rv_b[i]), 1e-4) << i;
    }
    const std::vector<torch::Tensor> grads = torch::autograd::grad({out}, params, {gy});
    for (size_t i = 0; i < params.size(); ++i) {
      const double scale = 1.0 + ref_grads[i].abs().max().item<double>();
      EXPECT_LT(MaxDiff(grads[i], ref_grads[i]), 2e-4 * scale) << "parameter " << i;
    }
    // Deterministic: the same inputs give the same bits.
    const torch::Tensor again = GroupedMlpTraining(in, Layers(d, &rm_a, &rv_a), 0.1, 1e-5);
    EXPECT_TRUE(torch::equal(again, out));
  }
}

TEST(GroupedMlp, FoldedMatchesLibtorchForwardAndInputGradients) {
  torch::manual_seed(5);
  for (const LevelCase& lc :
       {LevelCase{{16, 16, 32}, 3, 40, 8, 16}, LevelCase{{24, 20, 48}, 2, 30, 5, 8}}) {
    const LevelData d = MakeLevel(lc);
    const torch::Tensor ref = Reference(d, lc, nullptr, nullptr, true);
    const torch::Tensor gy = torch::randn(ref.sizes());
    const std::vector<torch::Tensor> ref_grads = torch::autograd::grad({ref}, {d.P, d.Q}, {gy});
    std::vector<GroupedLayer> layers = Layers(d, nullptr, nullptr);
    for (auto& l : layers) {
      if (l.weight.defined()) l.weight = l.weight.detach();
      l.bias = l.bias.detach();
    }
    const torch::Tensor out =
        GroupedMlpFolded({d.P, d.Q, d.ball, lc.group, lc.groups_per_cloud}, layers);
    EXPECT_LT(MaxDiff(out, ref), 1e-4);
    const std::vector<torch::Tensor> grads = torch::autograd::grad({out}, {d.P, d.Q}, {gy});
    for (size_t i = 0; i < 2; ++i) EXPECT_LT(MaxDiff(grads[i], ref_grads[i]), 1e-4) << i;
    torch::NoGradGuard no_grad;  // forward only
    EXPECT_TRUE(torch::equal(
        GroupedMlpFolded({d.P, d.Q, d.ball, lc.group, lc.groups_per_cloud}, layers), out));
  }
}

}  // namespace
}  // namespace gf
