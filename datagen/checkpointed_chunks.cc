#include "datagen/checkpointed_chunks.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/progress.h"

#include <algorithm>
#include <filesystem>

namespace gf {

GraspSet LabelInCheckpointedChunks(const std::string& final_path,
                                   const std::string& parts_dir,
                                   int64_t total,
                                   int chunk_size,
                                   const GraspSet& header,
                                   const std::function<GraspSet(int64_t, int64_t)>& label,
                                   ProgressBar* progress) {
  GraspSet all = header;
  for (int64_t begin = 0; begin < total; begin += chunk_size) {
    const int64_t end = std::min<int64_t>(total, begin + chunk_size);
    const std::string part = parts_dir + "/chunk_" + std::to_string(begin / chunk_size) + ".h5";
    GraspSet chunk;
    if (FileExists(part)) {
      chunk = ReadGraspFile(part);
      if (static_cast<int64_t>(chunk.size()) != end - begin ||
          chunk.options_json != header.options_json) {
        throw InputError(part + ": checkpoint from a different run (delete " + parts_dir +
                         " to restart)");
      }
      if (progress != nullptr) progress->Advance(chunk.size());
    } else {
      chunk = label(begin, end);
      WriteGraspFile(part, chunk);
    }
    all.Append(chunk);
  }
  WriteGraspFile(final_path, all);
  std::filesystem::remove_all(parts_dir);
  return all;
}

}  // namespace gf
