// RunRenderObservations: rendered partial clouds for every object of an object set.
//
// Writes <output>/<id>.h5 (the observations/ group, core/observation_file.h) per object and
// <output>/render_options.json (and, with depth_png, each view's depth image under
// <output>/depth/). Finished files are kept on a rerun, so an interrupted run continues where it
// stopped; an object that fails (unreadable mesh, invisible) is reported and skipped.
#pragma once

#include "core/batch_report.h"
#include "datasets/observation_renderer.h"

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace gf {

struct RenderObservationsOptions {
  std::string objects_dir = "objects";  // holds manifest.json
  std::string output_dir = "observations";
  uint64_t seed = 0;  // keys every view: (seed, object id, cloud index)
  int clouds_per_object = 8;
  std::vector<std::string> object_ids;  // only these (empty: all)
  int threads = 0;                      // 0: all cores
  bool progress = true;
  // Also write every view as a depth camera's driver would (core/depth_image.h):
  // <output>/depth/<id>_c<cloud>_v<view>.png (16-bit, mm) and .json (intrinsics, T_obj_camera).
  bool depth_png = false;
  RenderOptions render;
  void Check() const;
  void Register(OptionRegistry* registry);
};

struct RenderObservationsSummary {
  ObjectBatchReport objects;
  int64_t views = 0;
  int64_t rays = 0;
  double seconds = 0.0;
  double render_seconds = 0.0;  // thread-seconds spent rendering
};

RenderObservationsSummary RunRenderObservations(const RenderObservationsOptions& options);

}  // namespace gf
