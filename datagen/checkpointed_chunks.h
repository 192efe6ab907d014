// Long per-object labelling that survives kill -9: the work is cut into chunks, each written to
// <parts_dir>/chunk_<k>.h5 when done; a restarted run reads the finished chunks back and labels
// only the rest. Used by datagen (candidates) and augment (perturbations).
#pragma once

#include "core/grasp_file.h"

#include <cstdint>
#include <functional>
#include <string>

namespace gf {

class ProgressBar;

// Labels items [0, total) as chunks [begin, end) of at most chunk_size with label(begin, end),
// appends them to `header` (object, gripper and run metadata, no grasps) and writes the whole set
// to final_path atomically; then removes parts_dir. A checkpoint whose size or options_json differs
// from this run's is refused with an InputError naming it. Reused chunks advance `progress` (may
// be null) by their size; label() is expected to advance it for the chunks it labels.
GraspSet LabelInCheckpointedChunks(const std::string& final_path,
                                   const std::string& parts_dir,
                                   int64_t total,
                                   int chunk_size,
                                   const GraspSet& header,
                                   const std::function<GraspSet(int64_t, int64_t)>& label,
                                   ProgressBar* progress);

}  // namespace gf
