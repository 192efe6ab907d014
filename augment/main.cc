// gf-augment: positive and hard-negative mining of labelled grasps (augment/mining.h).
#include "augment/mining.h"
#include "core/cli.h"

int main(int argc, char** argv) {
  gf::MiningOptions options;
  return gf::RunCommandLine(
      "gf-augment",
      "Mines perturbations of positive grasps and labels them in the datagen simulation.",
      argc,
      argv,
      1,
      [&](gf::OptionRegistry* r) { options.Register(r); },
      [&] { return gf::RunMining(options).objects.failed.empty() ? 0 : 1; });
}
