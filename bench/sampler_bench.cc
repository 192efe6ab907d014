// gf-bench-samplers: the base samplers on every cloud of an observations folder — grasps returned
// of those requested, the seconds per call, and what each scene rule dropped. With --scenes, the
// cloud <stem>.h5 is placed by the scene <scenes>/<stem>.json when it exists (gf-evaluate writes
// both: report/observations/ and report/scenes/), else by --scene.
#include "core/cli.h"
#include "core/gripper.h"
#include "core/options.h"
#include "refine/cloud_input.h"
#include "refine/sampler_scene.h"
#include "refine/samplers.h"
#include "refine/scene.h"
#include "train/compute_threads.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace gf {
namespace {

struct BenchOptions {
  std::string observations;
  std::string scenes;  // optional: per-cloud scenes
  std::string scene = "panda_table";
  std::vector<std::string> samplers = {"gpd", "antipodal", "uniform"};
  int threads = 1;
  bool cameras = true;
  SamplerOptions sampler;
  void Register(OptionRegistry* r) {
    r->Add("observations", &observations, "folder of observation .h5 files (cloud 0 of each)");
    r->Add("scenes", &scenes, "folder of <cloud stem>.json scenes (optional)");
    r->Add("scene", &scene, "the scene of a cloud without its own");
    r->Add("samplers", &samplers, "samplers to run");
    r->Add("threads", &threads, "threads");
    r->Add("cameras", &cameras, "give the samplers the clouds' camera poses");
    sampler.Register(r);  // --n: grasps requested per call (200)
  }
};

struct Totals {
  int calls = 0, short_calls = 0;
  int64_t returned = 0, requested = 0;
  double seconds = 0.0, worst_seconds = 0.0;
  SamplerCounts counts;
};

int Run(BenchOptions options) {
  CheckOption(std::filesystem::is_directory(options.observations),
              "observations",
              "a folder of observation files");
  SetComputeThreads(1);  // the VAE's libtorch single-threaded, as in RunRefine
  const GripperModel gripper = LoadGripper(ResolveGripperPath("franka_panda"));
  std::vector<std::string> clouds;
  for (const auto& entry : std::filesystem::directory_iterator(options.observations)) {
    if (entry.path().extension() == ".h5") clouds.push_back(entry.path().string());
  }
  std::sort(clouds.begin(), clouds.end());
  std::printf("%-28s %-10s %9s %8s  %s\n", "cloud", "sampler", "returned", "seconds", "attempts");
  std::map<std::string, Totals> totals;
  for (const std::string& path : clouds) {
    const ObjectCloud cloud = LoadObjectCloud(path, 0);
    const std::string stem = std::filesystem::path(path).stem().string();
    const std::string own = options.scenes + "/" + stem + ".json";
    Scene scene = LoadScene(!options.scenes.empty() && std::filesystem::exists(own)
                                ? own
                                : ResolveScenePath(options.scene));
    PlaceOnTable(cloud.points, &scene);
    const SamplerScene sampler_scene =
        MakeSamplerScene(scene,
                         options.cameras ? cloud.T_obj_camera : std::vector<Eigen::Matrix4d>{},
                         options.sampler.scene_rules.table);
    for (const std::string& name : options.samplers) {
      SamplerOptions one = options.sampler;
      one.sampler = name;
      one.count = options.sampler.count;
      one.threads = options.threads;
      SamplerCounts counts;
      const auto start = std::chrono::steady_clock::now();
      const size_t returned =
          SampleGrasps(cloud.points, gripper, one, 0, cloud.object_id, sampler_scene, &counts)
              .size();
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::printf("%-28s %-10s %4zu/%-4d %8.3f  %s\n",
                  stem.c_str(),
                  name.c_str(),
                  returned,
                  options.sampler.count,
                  seconds,
                  counts.Summary().c_str());
      Totals& t = totals[name];
      ++t.calls;
      t.short_calls += static_cast<int>(returned) < options.sampler.count;
      t.returned += static_cast<int64_t>(returned);
      t.requested += options.sampler.count;
      t.seconds += seconds;
      t.worst_seconds = std::max(t.worst_seconds, seconds);
      t.counts += counts;
    }
  }
  std::printf("\n%zu clouds, %d grasps requested per call, %d thread(s)\n",
              clouds.size(),
              options.sampler.count,
              options.threads);
  for (const auto& [name, t] : totals) {
    std::printf("%-10s returned %lld/%lld, %d calls short; %.3f s per call (worst %.3f); %s\n",
                name.c_str(),
                static_cast<long long>(t.returned),
                static_cast<long long>(t.requested),
                t.short_calls,
                t.seconds / std::max(t.calls, 1),
                t.worst_seconds,
                t.counts.Summary().c_str());
  }
  return 0;
}

}  // namespace
}  // namespace gf

int main(int argc, char** argv) {
  gf::BenchOptions options;
  return gf::RunCommandLine(
      "gf-bench-samplers",
      "Base samplers on every cloud of a folder: grasps returned, seconds, scene-rule drops.",
      argc,
      argv,
      1,
      [&](gf::OptionRegistry* r) { options.Register(r); },
      [&] { return gf::Run(options); });
}
