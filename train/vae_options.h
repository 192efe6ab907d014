// Settings of the grasp VAE (gf-train --model vae, train/vae_trainer.h); torch-free.
#pragma once

#include "core/options.h"

namespace gf {

struct VaeOptions {
  int latent = 2;  // the code's dimension (the paper's 2)
  // Grasps of one object trained on one drawn cloud (one backbone pass serves them all); the
  // batch_size and micro_batch of the training options count clouds.
  int grasps_per_cloud = 16;
  // Weight of KL(q(z|x) ‖ N(0, I)) against the control-point error (m): β ramps linearly from 0
  // to kl_weight over the first kl_anneal_epochs epochs (per optimizer step), so the encoder
  // learns to use the code before the prior pulls it in.
  double kl_weight = 0.01;
  double kl_anneal_epochs = 2.0;
  // Held-out sample quality after every epoch: `eval_samples` grasps decoded from z ~ N(0, I) on
  // one cloud of each held-out object; a sample is precise when a held-out positive of that object
  // lies within match_translation and match_angle (the finger-swapped pose counts), and a positive
  // is covered when a sample lies that close.
  int eval_samples = 100;
  double match_translation = 0.01;  // m
  double match_angle = 0.2618;      // rad (15°)
  void Check() const;
  void Register(OptionRegistry* registry);
};

}  // namespace gf
