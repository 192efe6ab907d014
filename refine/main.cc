// gf-refine: GraspFlow refinement of grasps on an observed cloud with the S, E and H classifiers.
#include "core/cli.h"
#include "refine/refine.h"

int main(int argc, char** argv) {
  gf::RefineOptions options;
  return gf::RunCommandLine(
      "gf-refine",
      "Refines 6-DoF grasps on an observed object cloud with GraspFlow (the discriminator "
      "gradient\n"
      "flow of Taunyazov et al.), combining the stability (S, a gf-train model), execution (E, "
      "Panda\n"
      "IK in a scene) and handover (H, part-aware) classifiers by product. Initial grasps come "
      "from a\n"
      "base sampler (gpd, antipodal, uniform) or a file; baselines: --method graspnet | mh. "
      "Writes\n"
      "<out>.h5 and <out>.csv ranked by the product of the classifiers' probabilities.\n"
      "Example: gf-refine --cloud obs/mug_000.h5 --model model.pt --classifiers S,E --sampler gpd\n"
      "         --n 200 --top 10 --out refined/mug_000.h5\n"
      "Batch: gf-refine --objects objects --observations observations --split test --output_dir "
      "refined",
      argc,
      argv,
      1,
      [&](gf::OptionRegistry* r) { options.Register(r); },
      [&] {
        if (!options.objects.empty()) return gf::RunRefineObjects(options).failed.empty() ? 0 : 1;
        gf::RunRefine(options);
        return 0;
      });
}
