#include "datasets/render_observations.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/mesh_io.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "datasets/manifest.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <mutex>

namespace gf {
namespace {

constexpr const char* kProducer = "gf-datasets render 0.1.0";

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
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
  render.Register(r);
}

RenderObservationsSummary RunRenderObservations(const RenderObservationsOptions& options) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  const ObjectManifest manifest = ReadManifest(options.objects_dir + "/manifest.json");
  std::vector<const ObjectRecord*> selected;
  for (const std::string& id : options.object_ids) {
    if (manifest.Find(id) == nullptr) {
      throw OptionError("option 'object_ids': '" + id + "' is not in " + options.objects_dir +
                        "/manifest.json");
    }
  }
  for (const ObjectRecord& r : manifest.objects) {
    if (options.object_ids.empty() ||
        std::find(options.object_ids.begin(), options.object_ids.end(), r.id) !=
            options.object_ids.end()) {
      selected.push_back(&r);
    }
  }
  CreateDirectories(options.output_dir);
  WriteFileAtomically(options.output_dir + "/render_options.json", OptionsToJson(options));
  // The copy inside each file leaves out where and how the run was executed.
  RenderObservationsOptions portable = options;
  portable.objects_dir = portable.output_dir = "";
  portable.object_ids.clear();
  portable.threads = 0;
  portable.progress = true;
  const std::string options_json = OptionsToJson(portable);

  RenderObservationsSummary summary;
  const std::vector<const ObjectRecord*> todo =
      ObjectsWithoutOutput(selected, options.output_dir, &summary.objects.already_done);
  const int threads = ResolveThreadCount(options.threads);
  spdlog::info("render: {} objects ({} already done), {} clouds x {} views each, {} threads",
               selected.size(),
               summary.objects.already_done,
               options.clouds_per_object,
               options.render.views_per_cloud,
               threads);
  ProgressBar progress("render", todo.size() * options.clouds_per_object, options.progress);
  std::vector<double> thread_seconds(threads, 0.0);
  std::vector<int64_t> thread_rays(threads, 0);
  for (const ObjectRecord* record : todo) {
    try {
      const std::string mesh_path = options.objects_dir + "/" + record->mesh;
      const MeshQuery query(ReadObjectPly(mesh_path));
      ObservationSet set;
      set.object_id = record->id;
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
          set.clouds[c] = RenderFusedCloud(
              query, options.render, options.seed, record->id, static_cast<int>(c));
        } catch (const std::exception& e) {
          errors[c] = e.what();
        }
        thread_seconds[thread] += SecondsSince(t0);
        progress.Advance();
      });
      for (const std::string& error : errors) {
        if (!error.empty()) throw std::runtime_error(error);
      }
      WriteObservationFile(options.output_dir + "/" + record->id + ".h5", set);
      ++summary.objects.written;
      summary.views += static_cast<int64_t>(set.size()) * options.render.views_per_cloud;
    } catch (const std::exception& e) {
      summary.objects.failed.emplace_back(record->id, e.what());
    }
  }
  progress.Finish();
  summary.seconds = SecondsSince(start);
  for (double s : thread_seconds) summary.render_seconds += s;
  LogObjectBatch("render", summary.objects, summary.seconds);
  if (summary.views > 0 && summary.render_seconds > 0) {
    spdlog::info("  {} views, {:.1f} views/s per thread",
                 summary.views,
                 summary.views / summary.render_seconds);
  }
  LogObjectFailures(summary.objects);
  return summary;
}

}  // namespace gf
