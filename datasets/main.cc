// gf-datasets: build object sets (procedural or imported) for the rest of the toolchain.
#include "core/cli.h"
#include "datasets/import_acronym.h"
#include "datasets/object_set.h"
#include "datasets/render_observations.h"

#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstring>
#include <string>

namespace {

const char* kUsage =
    "Usage: gf-datasets <command> [options]\n"
    "\n"
    "Commands:\n"
    "  generate   procedural objects of the paper's 10 categories (mug, hammer, bottle, box, "
    "cylinder,\n"
    "             scissors, spatula, fork, pan, bowl) with part labels\n"
    "  import     a folder of mesh files in any format assimp reads, validated and repaired\n"
    "  import-acronym\n"
    "             ACRONYM grasp files and their ShapeNetSem meshes: objects at each file's scale,\n"
    "             repaired, and the labelled grasps in this project's layout (for gf-train)\n"
    "  render     partial point clouds of an object set from virtual depth cameras (views fused)\n"
    "\n"
    "generate and import write <output>/manifest.json and <output>/meshes/<id>.ply;\n"
    "import-acronym writes <output>/objects/ (the same) and <output>/grasps/<id>.h5; render "
    "writes\n"
    "<output>/<id>.h5. 'gf-datasets <command> --help' lists a command's options.\n";

// Exit 1 when any item failed: the others are written, but a script must notice.
int ExitCode(const gf::ObjectSetSummary& summary) { return summary.failed.empty() ? 0 : 1; }

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    std::fputs(kUsage, argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  const std::string command = argv[1];
  if (command == "generate") {
    gf::GenerateObjectsOptions options;
    return gf::RunCommandLine(
        "gf-datasets generate",
        "Generates labelled, watertight procedural objects.",
        argc,
        argv,
        2,
        [&](gf::OptionRegistry* r) { options.Register(r); },
        [&] { return ExitCode(gf::RunGenerateObjects(options)); });
  }
  if (command == "import") {
    gf::ImportObjectsOptions options;
    return gf::RunCommandLine(
        "gf-datasets import",
        "Imports, validates and repairs a folder of mesh files.",
        argc,
        argv,
        2,
        [&](gf::OptionRegistry* r) { options.Register(r); },
        [&] { return ExitCode(gf::RunImportObjects(options)); });
  }
  if (command == "import-acronym") {
    gf::ImportAcronymOptions options;
    return gf::RunCommandLine(
        "gf-datasets import-acronym",
        "Imports ACRONYM grasp files with their meshes: objects/ and grasps/ for gf-train.",
        argc,
        argv,
        2,
        [&](gf::OptionRegistry* r) { options.Register(r); },
        [&] { return ExitCode(gf::RunImportAcronym(options).objects); });
  }
  if (command == "render") {
    gf::RenderObservationsOptions options;
    return gf::RunCommandLine(
        "gf-datasets render",
        "Renders fused partial point clouds of every object from random depth-camera views.",
        argc,
        argv,
        2,
        [&](gf::OptionRegistry* r) { options.Register(r); },
        [&] { return gf::RunRenderObservations(options).objects.failed.empty() ? 0 : 1; });
  }
  spdlog::error("unknown command '{}'\n{}", command, kUsage);
  return 2;
}
