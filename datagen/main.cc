// gf-datagen: labelled grasps for an object set, from a parallel Bullet gripper simulation.
#include "core/cli.h"
#include "datagen/datagen.h"

int main(int argc, char** argv) {
  gf::DatagenOptions options;
  return gf::RunCommandLine(
      "gf-datagen",
      "Samples antipodal and random grasp candidates for every object of an object set, labels "
      "them\n"
      "geometrically (collision, empty closing volume), simulates the rest in Bullet (close, then "
      "shake\n"
      "10 cm along the approach and +-30 deg about the closing axis) and writes <output>/<id>.h5 "
      "in the\n"
      "ACRONYM layout. Resumable (re-run the same command after a crash) and shardable (--shard "
      "K/N or a\n"
      "Slurm job array, see scripts/slurm/datagen.sbatch).",
      argc,
      argv,
      1,
      [&](gf::OptionRegistry* r) { options.Register(r); },
      [&] {
        const gf::DatagenSummary summary = gf::RunDatagen(options);
        return summary.objects.failed.empty() ? 0 : 1;
      });
}
