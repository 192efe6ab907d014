// libFuzzer targets for every reader of outside data (issue 19; make fuzz, docs/reliability.md).
// One source, one binary per reader: CMake compiles it once per name in kReaders with
// GF_FUZZ_READER set to that name (tests/fuzz/CMakeLists.txt).
//
// The readers take paths, so each input is written to a file of this process with the reader's
// extension. A reader's refusal (a std::exception) is a normal end; a crash, a sanitizer report, a
// hang (-timeout) or memory above -rss_limit_mb is a finding. assimp and PCL read in child
// processes (core/child_process.h): there the target checks our containment and the checks before
// the third-party reader, not the reader itself.
#include "core/depth_image.h"
#include "core/grasp_file.h"
#include "core/gripper.h"
#include "core/manifest.h"
#include "core/mesh_io.h"
#include "core/observation_file.h"
#include "core/options.h"
#include "refine/cloud_input.h"
#include "refine/scene.h"

#include "tests/fuzz/contained.h"
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#ifndef GF_FUZZ_READER
#error "compile with -DGF_FUZZ_READER=\"<reader name>\""
#endif

namespace gf {
namespace {

// Every option type the registry parses, as a stage's options struct has them.
void LoadOptionsJson(const std::string& path) {
  bool flag = false;
  int count = 0;
  int64_t big = 0;
  uint64_t seed = 0;
  double step = 0.0;
  std::string name;
  std::vector<std::string> list;
  OptionRegistry registry("gf-fuzz");
  registry.Add("flag", &flag, "");
  registry.Add("count", &count, "");
  registry.Add("big", &big, "");
  registry.Add("seed", &seed, "");
  registry.Add("step", &step, "");
  registry.Add("name", &name, "");
  registry.Add("list", &list, "");
  registry.LoadJsonFile(path);
}

struct Reader {
  const char* name;
  // The extension the input is written with; for readers of several formats the first input byte
  // picks one of `extensions` and the rest is the file.
  std::vector<std::string> extensions;
  void (*read)(const std::string& path);
};

const Reader kReaders[] = {
    {"grasp_file", {".h5"}, [](const std::string& p) { ReadGraspFile(p); }},
    {"observation_file", {".h5"}, [](const std::string& p) { ReadObservationFile(p); }},
    {"manifest", {".json"}, [](const std::string& p) { ReadManifest(p); }},
    {"gripper", {".json"}, [](const std::string& p) { LoadGripper(p); }},
    {"scene", {".json"}, [](const std::string& p) { LoadScene(p); }},
    {"options", {".json"}, LoadOptionsJson},
    {"object_ply", {".ply"}, [](const std::string& p) { ReadObjectPly(p); }},
    {"grasp_list", {".csv", ".json"}, [](const std::string& p) { ReadInitialGrasps(p); }},
    {"mesh",
     {".obj", ".ply", ".stl", ".off", ".glb"},
     [](const std::string& p) {
       MeshLoadOptions options;
       options.reader_timeout_seconds = 10;
       LoadMesh(p, options);
     }},
    {"cloud", {".pcd", ".ply"}, [](const std::string& p) { LoadObjectCloud(p, 0); }},
    // gf-refine --scene scan's depth images, for the default camera (640x480) gf-datasets render
    // --depth_png writes the seeds with; and the camera JSON beside them.
    {"depth_png", {".png"}, [](const std::string& p) { ReadDepthPng(p, CameraIntrinsics{}); }},
    {"camera_json", {".json"}, [](const std::string& p) { ReadCameraJson(p); }},
};

const Reader& ThisReader() {
  for (const Reader& reader : kReaders)
    if (std::strcmp(reader.name, GF_FUZZ_READER) == 0) return reader;
  std::abort();  // a name CMake passed that the table does not have
}

}  // namespace
}  // namespace gf

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const gf::Reader& reader = gf::ThisReader();
  size_t choice = 0;
  if (reader.extensions.size() > 1) {
    if (size == 0) return 0;
    choice = data[0] % reader.extensions.size();
    ++data;
    --size;
  }
  const std::string path = "/tmp/gf_fuzz_" + std::to_string(getpid()) + reader.extensions[choice];
  gf::ReadFuzzInput(path, data, size, reader.read);
  return 0;
}
