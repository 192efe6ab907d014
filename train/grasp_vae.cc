#include "train/grasp_vae.h"

#include "train/training_data.h"

#include <stdexcept>

namespace gf {

GraspVaeNetImpl::GraspVaeNetImpl(const NetworkOptions& network,
                                 int latent,
                                 const Eigen::Vector3d& anchor,
                                 int controls)
    : network_(network), latent_(latent), controls_(controls) {
  network_.Check();
  if (latent < 1) throw std::invalid_argument("GraspVaeNet: latent < 1");
  if (controls < 1) throw std::invalid_argument("GraspVaeNet: controls < 1");
  anchor_ = register_buffer(
      "anchor", torch::tensor({float(anchor.x()), float(anchor.y()), float(anchor.z())}));
  backbone_ = register_module("backbone", GraspEvaluatorNet(network_, 1, false));
  const int fc = network_.fc;
  encoder_ = register_module("encoder",
                             torch::nn::Sequential(torch::nn::Linear(fc + 3 * controls_, fc),
                                                   torch::nn::ReLU(),
                                                   torch::nn::Linear(fc, fc),
                                                   torch::nn::ReLU(),
                                                   torch::nn::Linear(fc, 2 * latent_)));
  decoder_ = register_module("decoder",
                             torch::nn::Sequential(torch::nn::Linear(fc + latent_, fc),
                                                   torch::nn::ReLU(),
                                                   torch::nn::Linear(fc, fc),
                                                   torch::nn::ReLU(),
                                                   torch::nn::Linear(fc, 7)));
  // Start at the identity rotation, so early reconstructions are not dominated by the
  // normalisation of a near-zero quaternion.
  torch::NoGradGuard no_grad;
  torch::nn::LinearImpl& out = *decoder_->ptr<torch::nn::LinearImpl>(4);
  out.bias.zero_();
  out.bias[0] = 1.0;
}

torch::Tensor GraspVaeNetImpl::EmbedClouds(const torch::Tensor& cloud_xyz,
                                           const Grouping& grouping,
                                           const std::vector<FoldedLinear>* folded) {
  const torch::Tensor features =
      torch::ones({cloud_xyz.size(0), cloud_xyz.size(1), 1}, cloud_xyz.options());
  return backbone_->Embed(cloud_xyz, features, grouping, folded);
}

VaeCode GraspVaeNetImpl::Encode(const torch::Tensor& h, const torch::Tensor& control_xyz) {
  // Control points in decimetres: inputs of order 1, like h's.
  const torch::Tensor grasp = control_xyz.reshape({h.size(0), 3 * controls_}) * 10.0;
  const torch::Tensor c = encoder_->forward(torch::cat({h, grasp}, 1));
  return {c.narrow(1, 0, latent_), c.narrow(1, latent_, latent_)};
}

VaeGrasp GraspVaeNetImpl::Decode(const torch::Tensor& h, const torch::Tensor& z) {
  const torch::Tensor g = decoder_->forward(torch::cat({h, z}, 1));
  namespace F = torch::nn::functional;
  VaeGrasp out;
  out.quaternion = F::normalize(g.narrow(1, 0, 4), F::NormalizeFuncOptions().dim(1).eps(1e-8));
  // Grasp origin = anchor position − R·anchor (the anchor's position is output in decimetres).
  const torch::Tensor R = RotationFromQuaternion(out.quaternion);
  out.translation = 0.1 * g.narrow(1, 4, 3) - torch::matmul(R, anchor_.view({1, 3, 1})).squeeze(2);
  return out;
}

Eigen::Vector3d GraspVaeNetImpl::anchor() const {
  const torch::Tensor a = anchor_.to(torch::kFloat64).contiguous();
  return Eigen::Vector3d(a.data_ptr<double>()[0], a.data_ptr<double>()[1], a.data_ptr<double>()[2]);
}

Eigen::Vector3d ControlPointCentroid(const std::vector<Eigen::Vector3d>& control_points) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : control_points) c += p;
  return control_points.empty() ? c : Eigen::Vector3d(c / double(control_points.size()));
}

torch::Tensor RotationFromQuaternion(const torch::Tensor& q) {
  const torch::Tensor w = q.select(1, 0), x = q.select(1, 1), y = q.select(1, 2),
                      z = q.select(1, 3);
  const torch::Tensor r0 =
      torch::stack({1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)}, 1);
  const torch::Tensor r1 =
      torch::stack({2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)}, 1);
  const torch::Tensor r2 =
      torch::stack({2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}, 1);
  return torch::stack({r0, r1, r2}, 1);
}

torch::Tensor ControlPointError(const VaeGrasp& predicted,
                                const torch::Tensor& target_rotation,
                                const torch::Tensor& target_translation,
                                const torch::Tensor& control) {
  // Points of grasp (R, t): c·Rᵀ + t, [B, C, 3].
  const auto place = [&](const torch::Tensor& R, const torch::Tensor& t) {
    return torch::matmul(control.unsqueeze(0), R.transpose(1, 2)) + t.unsqueeze(1);
  };
  const torch::Tensor p =
      place(RotationFromQuaternion(predicted.quaternion), predicted.translation);
  const torch::Tensor flip =
      torch::tensor({-1.0f, -1.0f, 1.0f}, target_rotation.options()).view({1, 1, 3});
  const auto error = [&](const torch::Tensor& R) {
    // Distances with a tiny floor: the norm's gradient is undefined at an exact match.
    return ((p - place(R, target_translation)).pow(2).sum(2) + 1e-12).sqrt().mean(1);
  };
  return torch::minimum(error(target_rotation), error(target_rotation * flip));
}

torch::Tensor KlDivergence(const VaeCode& code) {
  return -0.5 * (1 + code.log_var - code.mu.pow(2) - code.log_var.exp()).sum(1);
}

std::vector<Eigen::Matrix4d> DecodeGraspsOnCloud(GraspVaeNet& net,
                                                 const std::vector<FoldedLinear>& folded,
                                                 const std::vector<Eigen::Vector3f>& cloud_F,
                                                 const std::vector<float>& codes) {
  const NetworkOptions& o = net->network();
  const int n = o.cloud_points, latent = net->latent();
  if (cloud_F.empty()) throw std::invalid_argument("DecodeGraspsOnCloud: empty cloud");
  if (codes.size() % latent != 0) throw std::invalid_argument("DecodeGraspsOnCloud: code size");
  torch::Tensor xyz = torch::empty({1, n, 3}, torch::kFloat32);
  float* x = xyz.data_ptr<float>();
  const Eigen::Vector3d mean = CentredNetworkCloud(cloud_F, n, x);

  torch::NoGradGuard no_grad;
  net->eval();
  const int64_t count = static_cast<int64_t>(codes.size()) / latent;
  std::vector<Eigen::Matrix4d> out;
  if (count == 0) return out;
  const torch::Tensor h = net->EmbedClouds(xyz, ComputeGrouping(x, 1, n, o, 1), &folded);
  const torch::Tensor z =
      torch::from_blob(const_cast<float*>(codes.data()), {count, latent}, torch::kFloat32);
  const VaeGrasp g = net->Decode(h.expand({count, h.size(1)}), z);
  const torch::Tensor R = RotationFromQuaternion(g.quaternion).to(torch::kFloat64).contiguous();
  const torch::Tensor t = g.translation.to(torch::kFloat64).contiguous();
  const double* r = R.data_ptr<double>();
  const double* tt = t.data_ptr<double>();
  out.reserve(count);
  for (int64_t i = 0; i < count; ++i) {
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col) T(row, col) = r[9 * i + 3 * row + col];
      T(row, 3) = tt[3 * i + row] + mean[row];
    }
    out.push_back(T);
  }
  return out;
}

}  // namespace gf
