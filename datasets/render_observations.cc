#include "datasets/render_observations.h"

#include "core/depth_image.h"
#include "core/file_utils.h"
#include "core/mesh_io.h"
#include "core/object_batch.h"
#include "core/parallel.h"
#include "core/progress.h"

#include <spdlog/spdlog.h>

#include <chrono>

namespace gf {
namespace {

constexpr const char* kProducer = "gf-datasets render 0.1.0";

// View v of cloud c as a depth camera's driver writes it. The renderer casts the ray of pixel u
// through u + 0.5; the standard pinhole convention (core/depth_image.h) has pixel centres at whole
// coordinates, so the principal point moves by half a pixel to describe the same rays.
void WriteDepthView(const RenderObservationsOptions& options,
                    const std::string& object_id,
                    int cloud,
                    int view,
                    const DepthView& depth) {
  CameraIntrinsics camera = options.render.camera;
  camera.cx -= 0.5;
  camera.cy -= 0.5;
  const std::string stem = options.output_dir + "/depth/" + object_id + "_c" +
                           std::to_string(cloud) + "_v" + std::to_string(view);
  CreateDirectories(options.output_dir + "/depth");
  WriteDepthPng(stem + ".png", camera, depth.points_camera);
  WriteCameraJson(stem + ".json", camera, depth.T_obj_camera);
}

}  // namespace

void RenderObservationsOptions::Check() const {
  CheckOption(!objects_dir.empty(), "objects", "a folder with manifest.json");
  CheckOption(!output_dir.empty(), "output", "an output folder");
  CheckOption(clouds_per_object >= 1, "clouds", "at least 1 cloud per object");
  CheckOption(threads >= 0, "threads", "0 (all cores) or a positive count");
  render.Check();
}

void RenderObservationsOptions::Register(OptionRegistry* r) {
  r->Add("objects", &objects_dir, "object set folder (manifest.json from gf-datasets)");
  r->Add("output", &output_dir, "folder of the observation files <id>.h5");
  r->Add("seed", &seed, "seed of the views: (seed, object id, cloud) keys every draw");
  r->Add("clouds", &clouds_per_object, "fused clouds per object, each from its own random views");
  r->Add("object_ids", &object_ids, "comma-separated object ids (empty: all)");
  r->Add("threads", &threads, "worker threads (0: all cores)");
  r->Add("progress", &progress, "show a progress bar");
  r->Add(
      "depth_png",
      &depth_png,
      "also write each view as a 16-bit depth PNG (mm) with its camera JSON under <output>/depth/");
  render.Register(r);
}

RenderObservationsSummary RunRenderObservations(const RenderObservationsOptions& options) {
  options.Check();
  ObjectBatchSpec spec;
  spec.stage = "render";
  spec.objects_dir = options.objects_dir;
  spec.object_ids = options.object_ids;
  spec.output_dir = options.output_dir;
  spec.options_json = OptionsToJson(options);
  const ObjectBatch batch(spec);
  // The copy inside each file leaves out where and how the run was executed.
  RenderObservationsOptions portable = options;
  portable.objects_dir = portable.output_dir = "";
  portable.object_ids.clear();
  portable.threads = 0;
  portable.progress = true;
  portable.depth_png = false;  // the clouds do not depend on it
  const std::string options_json = OptionsToJson(portable);

  RenderObservationsSummary summary;
  const int threads = ResolveThreadCount(options.threads);
  spdlog::info("render: {} objects ({} already done), {} clouds x {} views each, {} threads",
               batch.selected().size(),
               batch.already_done(),
               options.clouds_per_object,
               options.render.views_per_cloud,
               threads);
  ProgressBar progress("render", batch.todo().size() * options.clouds_per_object, options.progress);
  std::vector<double> thread_seconds(threads, 0.0);
  const auto render_object = [&](const ObjectRecord& record) {
    const MeshQuery query(ReadObjectPly(options.objects_dir + "/" + record.mesh));
    ObservationSet set;
    set.object_id = record.id;
    set.part_names = query.mesh().part_names;
    set.camera = options.render.camera;
    set.seed = options.seed;
    set.options_json = options_json;
    set.producer = kProducer;
    set.clouds.resize(options.clouds_per_object);
    std::vector<std::string> errors(options.clouds_per_object);
    ParallelFor(set.clouds.size(), threads, [&](size_t c, int thread) {
      const auto t0 = std::chrono::steady_clock::now();
      try {
        std::vector<DepthView> views;
        set.clouds[c] = RenderFusedCloud(query,
                                         options.render,
                                         options.seed,
                                         record.id,
                                         static_cast<int>(c),
                                         options.depth_png ? &views : nullptr);
        for (size_t v = 0; v < views.size(); ++v) {
          WriteDepthView(options, record.id, static_cast<int>(c), static_cast<int>(v), views[v]);
        }
      } catch (const std::exception& e) {
        errors[c] = e.what();
      }
      thread_seconds[thread] += SecondsSince(t0);
      progress.Advance();
    });
    for (const std::string& error : errors) {
      if (!error.empty()) throw std::runtime_error(error);
    }
    WriteObservationFile(batch.OutputPath(record), set);
    summary.views += static_cast<int64_t>(set.size()) * options.render.views_per_cloud;
  };
  summary.objects = batch.Run(render_object, &progress);
  summary.seconds = batch.Seconds();
  for (double s : thread_seconds) summary.render_seconds += s;
  batch.LogSummary(summary.objects, [&] {
    if (summary.views > 0 && summary.render_seconds > 0) {
      spdlog::info("  {} views, {:.1f} views/s per thread",
                   summary.views,
                   summary.views / summary.render_seconds);
    }
  });
  return summary;
}

}  // namespace gf
