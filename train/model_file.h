// Model and checkpoint files of gf-train (internal to gf_train: includes torch).
//
// model.pt is a libtorch archive holding: "format" ("graspflow-stability-evaluator"), "version",
// "network" (the NetworkOptions as JSON: enough to rebuild the module), "options" (the whole
// training configuration as JSON, for reports), "gripper_name", "control_points" (6×3 float64,
// grasp frame, m) and "model" (parameters and batch-norm statistics). A checkpoint adds the Adam
// state, the epoch and the metrics history.
// The grasp VAE's model.pt (gf-train --model vae) has the same fields with format
// "graspflow-grasp-vae", plus "latent" (the code's dimension).
#pragma once

#include "train/grasp_vae.h"
#include "train/pointnet2.h"

#include <Eigen/Core>
#include <torch/torch.h>

#include <string>
#include <vector>

namespace gf {

struct GripperModel;

struct ModelFile {
  GraspEvaluatorNet net{nullptr};
  NetworkOptions network;
  std::string options_json;
  std::string gripper_name;
  std::vector<Eigen::Vector3d> control_points;
};

// Atomic. The module may live on any device; the file always loads on the CPU.
void WriteModelFile(const std::string& path,
                    GraspEvaluatorNet& net,
                    const std::string& options_json,
                    const std::string& gripper_name,
                    const std::vector<Eigen::Vector3d>& control_points);
// Throws InputError naming the file when it is missing or not a gf-train model. Every reader here
// reads the file in a child process first (libtorch crashes on some damaged archives; model_file.cc).
ModelFile ReadModelFile(const std::string& path);

struct CheckpointInfo {
  int epoch = 0;  // epochs completed
  std::string history_json;
  std::string resume_key;
};
struct VaeModelFile {
  GraspVaeNet net{nullptr};
  NetworkOptions network;
  int latent = 2;
  std::string options_json;
  std::string gripper_name;
  std::vector<Eigen::Vector3d> control_points;
};
void WriteVaeModelFile(const std::string& path,
                       GraspVaeNet& net,
                       const std::string& options_json,
                       const std::string& gripper_name,
                       const std::vector<Eigen::Vector3d>& control_points);
// Throws InputError naming the file when it is missing or not a grasp VAE of gf-train (a stability
// model is named as such).
VaeModelFile ReadVaeModelFile(const std::string& path);

// `module`: the network (a GraspEvaluatorNet or GraspVaeNet) whose parameters the optimizer holds.
void WriteCheckpoint(const std::string& path,
                     torch::nn::Module& module,
                     torch::optim::Adam& optimizer,
                     const CheckpointInfo& info);
// Loads parameters and optimizer state into `net` / `optimizer` (already built with the same
// options). Throws InputError naming the file.
CheckpointInfo ReadCheckpoint(const std::string& path,
                              torch::nn::Module& module,
                              torch::optim::Adam& optimizer);

// NetworkOptions from their JSON (OptionsToJson); throws InputError naming `where`.
NetworkOptions NetworkOptionsFromJson(const std::string& json, const std::string& where);

}  // namespace gf
