#include "train/grasp_vae_sampler.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/gripper.h"
#include "train/fused_ops.h"
#include "train/grasp_vae.h"
#include "train/model_file.h"

#include <torch/torch.h>

#include <stdexcept>

namespace gf {

struct GraspVaeSampler::Impl {
  mutable GraspVaeNet net{nullptr};
  std::vector<FoldedLinear> folded;
  std::string path;
  std::string gripper_name;
  std::vector<Eigen::Vector3d> control_points;
  int cloud_points = 0;
  int latent = 0;
};

GraspVaeSampler::GraspVaeSampler(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GraspVaeSampler::~GraspVaeSampler() = default;

std::unique_ptr<GraspVaeSampler> GraspVaeSampler::Load(const std::string& model_path) {
  std::string path = model_path;
  if (!path.empty() && FileExists(path + "/model.pt")) path += "/model.pt";
  KeepFreedMemoryInProcess();
  VaeModelFile file = ReadVaeModelFile(path);
  auto impl = std::make_unique<Impl>();
  impl->net = file.net;
  impl->net->eval();
  for (auto& p : impl->net->parameters()) p.set_requires_grad(false);
  impl->folded = impl->net->Folded();
  impl->path = path;
  impl->gripper_name = file.gripper_name;
  impl->control_points = file.control_points;
  impl->cloud_points = file.network.cloud_points;
  impl->latent = file.latent;
  return std::unique_ptr<GraspVaeSampler>(new GraspVaeSampler(std::move(impl)));
}

const std::string& GraspVaeSampler::gripper_name() const { return impl_->gripper_name; }
int GraspVaeSampler::cloud_points() const { return impl_->cloud_points; }
int GraspVaeSampler::latent() const { return impl_->latent; }

void GraspVaeSampler::CheckGripper(const GripperModel& gripper) const {
  if (gripper.name != impl_->gripper_name) {
    throw InputError(impl_->path + ": field 'gripper_name': the VAE was trained for gripper '" +
                     impl_->gripper_name + "', but refine uses '" + gripper.name + "'");
  }
  bool same = gripper.control_points.size() == impl_->control_points.size();
  for (size_t i = 0; same && i < gripper.control_points.size(); ++i)
    same = (gripper.control_points[i] - impl_->control_points[i]).norm() < 1e-6;
  if (!same) {
    throw InputError(impl_->path + ": field 'control_points': the VAE's " +
                     std::to_string(impl_->control_points.size()) +
                     " control points differ from gripper '" + gripper.name +
                     "' (its config changed since training; retrain the VAE)");
  }
}

std::vector<Eigen::Matrix4d> GraspVaeSampler::Decode(const std::vector<Eigen::Vector3f>& cloud_F,
                                                     const std::vector<float>& codes) const {
  if (cloud_F.empty()) throw std::invalid_argument("GraspVaeSampler::Decode: empty cloud");
  for (const Eigen::Vector3f& p : cloud_F) {
    if (!p.allFinite())
      throw std::invalid_argument("GraspVaeSampler::Decode: non-finite point in the cloud");
  }
  if (codes.size() % impl_->latent != 0) {
    throw std::invalid_argument("GraspVaeSampler::Decode: codes are not a multiple of latent()");
  }
  return DecodeGraspsOnCloud(impl_->net, impl_->folded, cloud_F, codes);
}

}  // namespace gf
