// gf-train: trains the stability classifier (PointNet++ grasp evaluator) on labelled grasps and
// rendered observations.
#include "core/cli.h"
#include "train/trainer.h"

int main(int argc, char** argv) {
  gf::TrainOptions options;
  return gf::RunCommandLine(
      "gf-train",
      "Trains the PointNet++ grasp stability classifier on the grasp files (gf-datagen or "
      "ACRONYM)\n"
      "and rendered observations of an object set, split by object. Named configurations:\n"
      "--config configs/train/{standard,robust}.json (demo sizes) or *_paper.json (paper sizes).\n"
      "Writes <output>/model.pt (configuration embedded; gf-refine loads it), a checkpoint per\n"
      "epoch (--resume continues), metrics.csv and curve.png with held-out metrics per epoch.",
      argc,
      argv,
      1,
      [&](gf::OptionRegistry* r) { options.Register(r); },
      [&] {
        gf::RunTrain(options);
        return 0;
      });
}
