// Observation renderer benchmark: depth views and fused clouds per second on one thread.
//
//   build/bin/gf-bench-render [--objects DIR] [--clouds 4] [--width 640 --height 480]
//
// Without --objects it generates the demo object set (10 categories × 3) in a temporary folder.
// Prints per-view figures (rays cast, points kept, ms per view) and fused clouds per second,
// single-threaded (rendering is independent per cloud, so it scales with cores).
#include "core/cli.h"
#include "core/manifest.h"
#include "core/mesh_io.h"
#include "core/rng.h"
#include "datasets/object_set.h"
#include "datasets/observation_renderer.h"

#include <chrono>
#include <cstdio>
#include <filesystem>

namespace gf {
namespace {

struct BenchOptions {
  std::string objects_dir;  // empty: generate the demo set
  int clouds = 4;
  RenderOptions render;
  void Register(OptionRegistry* r) {
    r->Add("objects", &objects_dir, "object set folder (empty: generate the demo set)");
    r->Add("clouds", &clouds, "fused clouds per object");
    render.Register(r);
  }
};

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

int Run(const BenchOptions& options) {
  std::string objects = options.objects_dir;
  if (objects.empty()) {
    objects = std::filesystem::temp_directory_path() / "gf-bench-render/objects";
    std::filesystem::remove_all(objects);
    GenerateObjectsOptions generate;
    generate.output_dir = objects;
    RunGenerateObjects(generate);
  }
  const ObjectManifest manifest = ReadManifest(objects + "/manifest.json");
  int64_t views = 0, rays = 0, points = 0, clouds = 0;
  double view_seconds = 0.0, cloud_seconds = 0.0;
  for (const ObjectRecord& record : manifest.objects) {
    const MeshQuery query(ReadObjectPly(objects + "/" + record.mesh));
    for (int c = 0; c < options.clouds; ++c) {
      // Views alone (ray casting and noise) ...
      for (const Eigen::Matrix4d& T : DrawViewPoses(query, options.render, 0, record.id, c)) {
        Rng rng(0, 1, static_cast<uint64_t>(views));
        const double t0 = Now();
        const DepthView view =
            RenderDepthView(query, options.render.camera, T, options.render.noise, &rng);
        view_seconds += Now() - t0;
        ++views;
        rays += view.rays_cast;
        points += static_cast<int64_t>(view.points_camera.size());
      }
      // ... and the whole fused cloud (views, fusion, voxel grid, resampling).
      const double t0 = Now();
      RenderFusedCloud(query, options.render, 0, record.id, c);
      cloud_seconds += Now() - t0;
      ++clouds;
    }
  }
  std::printf("render benchmark: %zu objects, %d x %d camera, %d views per cloud, 1 thread\n",
              manifest.objects.size(),
              options.render.camera.width,
              options.render.camera.height,
              options.render.views_per_cloud);
  std::printf("  views/s           %8.1f   (%.2f ms per view)\n",
              views / view_seconds,
              1e3 * view_seconds / views);
  std::printf("  rays per view     %8.0f   (%.2f M rays/s)\n",
              static_cast<double>(rays) / views,
              rays / view_seconds / 1e6);
  std::printf("  points per view   %8.0f\n", static_cast<double>(points) / views);
  std::printf("  fused clouds/s    %8.1f   (%d points each)\n",
              clouds / cloud_seconds,
              options.render.points_per_cloud);
  return 0;
}

}  // namespace
}  // namespace gf

int main(int argc, char** argv) {
  gf::BenchOptions options;
  return gf::RunCommandLine(
      "gf-bench-render",
      "Times the observation renderer (one thread).",
      argc,
      argv,
      1,
      [&](gf::OptionRegistry* r) { options.Register(r); },
      [&] { return Run(options); });
}
