// The trained grasp VAE as the refine stage's base sampler (gf-refine --sampler vae).
//
// Torch-free on purpose (pimpl), like train/stability_evaluator.h: refine includes this header and
// links gf_train without compiling libtorch headers. The model is the one `gf-train --model vae`
// writes; its network, latent size and gripper are embedded.
#pragma once

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace gf {

struct GripperModel;

class GraspVaeSampler {
 public:
  // A model.pt written by gf-train --model vae, or the folder holding it. Throws InputError naming
  // the file when it is missing or not a grasp VAE (a stability model is named as such).
  static std::unique_ptr<GraspVaeSampler> Load(const std::string& model_path);
  ~GraspVaeSampler();
  GraspVaeSampler(const GraspVaeSampler&) = delete;
  GraspVaeSampler& operator=(const GraspVaeSampler&) = delete;

  const std::string& gripper_name() const;
  int cloud_points() const;
  int latent() const;
  // Throws InputError naming the model file and the field when the model was trained for another
  // gripper (its name or control points differ from `gripper`).
  void CheckGripper(const GripperModel& gripper) const;

  // T_F_grasp decoded from `codes` (count·latent() numbers; z ~ N(0, I) for sampling) on the
  // observed cloud cloud_F (frame F). Deterministic: the cloud is resampled to cloud_points() with
  // a fixed key. Throws std::invalid_argument for an empty or non-finite cloud.
  std::vector<Eigen::Matrix4d> Decode(const std::vector<Eigen::Vector3f>& cloud_F,
                                      const std::vector<float>& codes) const;

  struct Impl;

 private:
  explicit GraspVaeSampler(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace gf
