// Sizes of the PointNet++ grasp evaluator (6-DoF GraspNet's evaluator, as GraspFlow uses it).
//
// Torch-free: the trainer's options, the model file and the benchmarks all read these. The defaults
// are the CPU-sized demo network; PaperNetworkOptions() returns the paper's sizes (also in
// configs/train/*_paper.json).
//
// Input: `cloud_points` object points plus the gripper's 6 control points, each with one feature
// (1 = object, 0 = gripper). Three set-abstraction levels: farthest-point sampling of `centroids`,
// ball query of `samples` points within `radius`, a shared MLP (linear + batch-norm + ReLU per
// layer) on [relative xyz, features], max-pool; the third level groups all points. Then a trunk FC
// (linear + BN + ReLU), the success head (hidden layers, then one logit) and the pose head (one
// hidden layer, then 6 rotation numbers — the first two columns of the rotation matrix, Zhou et
// al.'s 6-D representation — and 3 translation numbers).
#pragma once

#include "core/options.h"

#include <cstdint>
#include <string>
#include <vector>

namespace gf {

struct NetworkOptions {
  int cloud_points = 512;
  int sa1_centroids = 64;
  double sa1_radius = 0.04;  // m
  int sa1_samples = 32;
  std::string sa1_mlp = "32,32,64";
  int sa2_centroids = 16;
  double sa2_radius = 0.08;  // m
  int sa2_samples = 32;
  std::string sa2_mlp = "64,64,128";
  std::string sa3_mlp = "128,128,256";
  int fc = 128;                    // trunk width
  std::string head_mlp = "64,32";  // hidden layers of the success head
  int pose_hidden = 64;            // hidden layer of the pose head
  // The frame the network sees a grasp in. "object": the mean-centred cloud and the control points
  // moved by the grasp (6-DoF GraspNet's evaluator). "grasp": the cloud moved into the gripper's
  // frame and the control points where they sit in it, so the points between the fingers are at the
  // same coordinates for every grasp and a rigid motion of cloud and grasp changes nothing.
  std::string input_frame = "object";

  bool GraspFrameInput() const { return input_frame == "grasp"; }

  void Check() const;
  void Register(OptionRegistry* registry);

  // Parsed MLP widths (Check() guarantees they parse).
  std::vector<int> Sa1Mlp() const;
  std::vector<int> Sa2Mlp() const;
  std::vector<int> Sa3Mlp() const;
  std::vector<int> HeadMlp() const;
  // Points per network input: cloud_points + the gripper's control points.
  int InputPoints(int control_points = 6) const { return cloud_points + control_points; }
};

// The paper's sizes: 1024 points; 128 centroids, r 0.02 m, 64 samples, [64,64,128]; 32 centroids,
// r 0.04 m, 128 samples, [128,128,256]; group-all [256,512,1024]; FC 1024→512; heads 128,64 / 128.
NetworkOptions PaperNetworkOptions();

// "64,64,128" → {64, 64, 128}; throws OptionError naming `field` unless all are positive integers.
std::vector<int> ParseWidths(const std::string& text, const std::string& field);

// Floating-point operations (multiply and add counted separately) of one forward pass of one grasp
// through the linear layers. `nominal`: as a textbook PointNet++ computes them (the first layer of
// each set abstraction applied to every grouped point). `executed`: as this implementation does,
// which applies the first layer once per point and once per centroid and gathers the results
// (linear, so exact). Batch-norm, ReLU and max-pool are not counted.
struct NetworkFlops {
  double nominal = 0.0;
  double executed = 0.0;
};
NetworkFlops CountForwardFlops(const NetworkOptions& options, int control_points = 6);

}  // namespace gf
