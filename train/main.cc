// gf-train: trains the stability classifier (PointNet++ grasp evaluator) on labelled grasps and
// rendered observations.
#include "core/cli.h"
#include "train/trainer.h"
#include "train/vae_trainer.h"

int main(int argc, char** argv) {
  gf::TrainOptions options;
  return gf::RunCommandLine(
      "gf-train",
      "Trains the PointNet++ grasp stability classifier on the grasp files (gf-datagen or "
      "ACRONYM)\n"
      "and rendered observations of an object set, split by object. Named configurations:\n"
      "--config configs/train/{standard,robust}.json (demo sizes) or *_paper.json (paper sizes).\n"
      "--model vae (configs/train/vae.json, vae_paper.json) trains the 6-DoF GraspNet grasp VAE\n"
      "on the positives instead: gf-refine --sampler vae --vae_model <output> samples with it.\n"
      "Writes <output>/model.pt (configuration embedded; gf-refine loads it), a checkpoint per\n"
      "epoch (--resume continues), metrics.csv and curve.png with held-out metrics per epoch.",
      argc,
      argv,
      1,
      [&](gf::OptionRegistry* r) { options.Register(r); },
      [&] {
        if (options.model == "vae") {
          gf::RunTrainVae(options);
        } else {
          gf::RunTrain(options);
        }
        return 0;
      });
}
