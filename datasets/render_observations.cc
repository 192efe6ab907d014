#include "datasets/render_observations.h"

#include "core/mesh_io.h"
#include "core/object_batch.h"
#include "core/parallel.h"
#include "core/progress.h"

#include <spdlog/spdlog.h>

#include <chrono>

namespace gf {
namespace {

constexpr const char* kProducer = "gf-datasets render 0.1.0";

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
        set.clouds[c] =
            RenderFusedCloud(query, options.render, options.seed, record.id, static_cast<int>(c));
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
