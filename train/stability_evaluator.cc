#include "train/stability_evaluator.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/parallel.h"
#include "train/fused_ops.h"
#include "train/model_file.h"
#include "train/pointnet2.h"
#include "train/training_data.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace gf {

namespace {

// Grasps per forward pass: the largest grouped activation of one grasp × grasps ≈ 4 MiB, so a
// layer's input and output stay in the 16 MiB L3.
int DefaultMicroBatch(const NetworkOptions& o) {
  const std::vector<int> m1 = o.Sa1Mlp(), m2 = o.Sa2Mlp();
  const double per_grasp =
      4.0 *
      std::max(double(o.sa1_centroids) * o.sa1_samples * *std::max_element(m1.begin(), m1.end()),
               double(o.sa2_centroids) * o.sa2_samples * *std::max_element(m2.begin(), m2.end()));
  return static_cast<int>(std::clamp(std::floor(4.0 * 1024 * 1024 / per_grasp), 2.0, 64.0));
}

}  // namespace

struct StabilityEvaluator::Impl {
  mutable GraspEvaluatorNet net{nullptr};
  std::vector<FoldedLinear> folded;
  NetworkOptions network;
  std::string gripper_name;
  std::string config_json;
  torch::Tensor control_h;  // [C, 4] float: homogeneous control points, grasp frame
  int micro_batch = 8;
  int threads = 1;  // workers over the micro-batches
};

StabilityEvaluator::StabilityEvaluator(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
StabilityEvaluator::~StabilityEvaluator() = default;

std::unique_ptr<StabilityEvaluator> StabilityEvaluator::Load(const std::string& model_path) {
  std::string path = model_path;
  if (!path.empty() && FileExists(path + "/model.pt")) path += "/model.pt";
  KeepFreedMemoryInProcess();
  ModelFile file = ReadModelFile(path);
  auto impl = std::make_unique<Impl>();
  impl->net = file.net;
  impl->net->eval();
  for (auto& p : impl->net->parameters()) p.set_requires_grad(false);
  impl->folded = impl->net->FoldedLayers();
  impl->network = file.network;
  impl->gripper_name = file.gripper_name;
  impl->config_json = file.options_json;
  impl->control_h = torch::ones({int64_t(file.control_points.size()), 4}, torch::kFloat32);
  for (size_t i = 0; i < file.control_points.size(); ++i)
    for (int k = 0; k < 3; ++k)
      impl->control_h[i][k] = static_cast<float>(file.control_points[i][k]);
  impl->micro_batch = DefaultMicroBatch(file.network);
  return std::unique_ptr<StabilityEvaluator>(new StabilityEvaluator(std::move(impl)));
}

const std::string& StabilityEvaluator::gripper_name() const { return impl_->gripper_name; }
int StabilityEvaluator::cloud_points() const { return impl_->network.cloud_points; }
const std::string& StabilityEvaluator::config_json() const { return impl_->config_json; }
int StabilityEvaluator::micro_batch() const { return impl_->micro_batch; }
int StabilityEvaluator::threads() const { return impl_->threads; }
void StabilityEvaluator::set_threads(int threads) {
  if (threads < 1) throw std::invalid_argument("StabilityEvaluator: threads must be ≥ 1");
  impl_->threads = threads;
}
void StabilityEvaluator::set_micro_batch(int grasps) {
  if (grasps < 1) throw std::invalid_argument("StabilityEvaluator: micro_batch must be ≥ 1");
  impl_->micro_batch = grasps;
}

std::vector<double> StabilityEvaluator::Evaluate(
    const std::vector<Eigen::Vector3f>& cloud_F,
    const std::vector<Eigen::Matrix4d>& T_F_grasp,
    std::vector<Eigen::Matrix<double, 3, 4>>* dlogit_dT) const {
  std::vector<double> p = EvaluateLogits(cloud_F, T_F_grasp, dlogit_dT);
  for (double& v : p) v = 1.0 / (1.0 + std::exp(-v));
  return p;
}

std::vector<double> StabilityEvaluator::EvaluateLogits(
    const std::vector<Eigen::Vector3f>& cloud_F,
    const std::vector<Eigen::Matrix4d>& T_F_grasp,
    std::vector<Eigen::Matrix<double, 3, 4>>* dlogit_dT) const {
  if (cloud_F.empty()) throw std::invalid_argument("StabilityEvaluator::Evaluate: empty cloud");
  for (const Eigen::Vector3f& p : cloud_F) {
    if (!p.allFinite()) {
      throw std::invalid_argument("StabilityEvaluator::Evaluate: non-finite point in the cloud");
    }
  }
  for (size_t i = 0; i < T_F_grasp.size(); ++i) {
    if (!T_F_grasp[i].allFinite()) {
      throw std::invalid_argument("StabilityEvaluator::Evaluate: grasp " + std::to_string(i) +
                                  " is not finite");
    }
  }
  const Impl& im = *impl_;
  const int n = im.network.cloud_points;
  torch::Tensor object = torch::empty({1, n, 3}, torch::kFloat32);
  const Eigen::Vector3d mean = CentredNetworkCloud(cloud_F, n, object.data_ptr<float>());
  const int64_t controls = im.control_h.size(0);
  const int points = n + static_cast<int>(controls);

  std::vector<double> logits(T_F_grasp.size());
  if (dlogit_dT) dlogit_dT->assign(T_F_grasp.size(), Eigen::Matrix<double, 3, 4>::Zero());
  const bool grad = dlogit_dT != nullptr;
  // Fixed micro-batches, each on one worker: a grasp's logit is computed by the same operations
  // whatever the worker count (libtorch itself runs single-threaded here, see the header).
  const size_t batches = (T_F_grasp.size() + im.micro_batch - 1) / im.micro_batch;
  ParallelFor(batches, im.threads, [&](size_t batch, int) {
    // Gradients only when asked for, whatever the caller's autograd mode (thread-local).
    torch::AutoGradMode autograd(grad);
    const size_t start = batch * im.micro_batch;
    const int b = static_cast<int>(std::min<size_t>(im.micro_batch, T_F_grasp.size() - start));
    torch::Tensor T34 = torch::empty({b, 3, 4}, torch::kFloat32);
    float* t = T34.data_ptr<float>();
    for (int g = 0; g < b; ++g) {
      const Eigen::Matrix4d& T = T_F_grasp[start + g];
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c)
          t[12 * g + 4 * r + c] = static_cast<float>(c == 3 ? T(r, c) - mean[r] : T(r, c));
    }
    if (grad) T34.set_requires_grad(true);
    torch::Tensor xyz;
    if (im.network.GraspFrameInput()) {
      // The cloud in grasp g's frame: Rᵀ(p − t), as rows (p − t)ᵀR; the control points fixed.
      const torch::Tensor R = T34.narrow(2, 0, 3);                  // [b, 3, 3]
      const torch::Tensor t = T34.narrow(2, 3, 1).transpose(1, 2);  // [b, 1, 3]
      const torch::Tensor cloud_G = torch::matmul(object.expand({b, n, 3}) - t, R);
      const torch::Tensor gripper = im.control_h.narrow(1, 0, 3).expand({b, controls, 3});
      xyz = torch::cat({cloud_G, gripper}, 1);
    } else {
      // Control points of grasp g: T34[g] · [c; 1], in the centred frame.
      const torch::Tensor gripper = torch::matmul(im.control_h, T34.transpose(1, 2));  // [b, C, 3]
      xyz = torch::cat({object.expand({b, n, 3}), gripper}, 1);
    }
    torch::Tensor features = torch::zeros({b, points, 1}, torch::kFloat32);
    features.narrow(1, 0, n).fill_(1.0f);
    const torch::Tensor values = xyz.detach().contiguous();
    const Grouping grouping = ComputeGrouping(values.data_ptr<float>(), b, points, im.network, 1);
    const torch::Tensor logit = im.net->Forward(xyz, features, grouping, false, &im.folded).logit;
    const torch::Tensor l = logit.detach().to(torch::kFloat64).contiguous();
    for (int g = 0; g < b; ++g) logits[start + g] = l.data_ptr<double>()[g];
    if (grad) {
      logit.sum().backward();
      const torch::Tensor d = T34.grad().to(torch::kFloat64).contiguous();
      const double* dd = d.data_ptr<double>();
      for (int g = 0; g < b; ++g)
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 4; ++c) (*dlogit_dT)[start + g](r, c) = dd[12 * g + 4 * r + c];
    }
  });
  return logits;
}

}  // namespace gf
