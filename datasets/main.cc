// gf-datasets: build object sets (procedural or imported) for the rest of the toolchain.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "core/options.h"
#include "datasets/object_set.h"

namespace {

const char* kUsage =
    "Usage: gf-datasets <command> [options]\n"
    "\n"
    "Commands:\n"
    "  generate   procedural objects of the paper's 10 categories (mug, hammer, bottle, box, cylinder,\n"
    "             scissors, spatula, fork, pan, bowl) with part labels\n"
    "  import     a folder of mesh files in any format assimp reads, validated and repaired\n"
    "\n"
    "Both write <output>/manifest.json and <output>/meshes/<id>.ply. 'gf-datasets <command> --help'\n"
    "lists a command's options.\n";

template <typename Options, typename Run>
int RunCommand(const std::string& command, const char* summary, int argc, char** argv, Run run) {
  Options options;
  gf::OptionRegistry registry("gf-datasets " + command, summary);
  options.Register(&registry);
  if (registry.Parse(argc, argv, 2) == gf::OptionRegistry::ParseResult::kHelp) {
    std::fputs(registry.Help().c_str(), stdout);
    return 0;
  }
  const gf::ObjectSetSummary result = run(options);
  // Exit 1 when any item failed: the others are written, but a script must notice.
  return result.failed.empty() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    std::fputs(kUsage, argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  const std::string command = argv[1];
  try {
    if (command == "generate") {
      return RunCommand<gf::GenerateObjectsOptions>(
          command, "Generates labelled, watertight procedural objects.", argc, argv,
          [](const auto& o) { return gf::RunGenerateObjects(o); });
    }
    if (command == "import") {
      return RunCommand<gf::ImportObjectsOptions>(
          command, "Imports, validates and repairs a folder of mesh files.", argc, argv,
          [](const auto& o) { return gf::RunImportObjects(o); });
    }
    spdlog::error("unknown command '{}'\n{}", command, kUsage);
    return 2;
  } catch (const gf::OptionError& e) {
    spdlog::error("{} (see gf-datasets {} --help)", e.what(), command);
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
