// Shared by the procedural generator and the importer: storing one object and closing a run.
#pragma once

#include "core/manifest.h"
#include "core/mesh.h"
#include "datasets/object_set.h"

#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace gf {

// Writes <output_dir>/meshes/<id>.ply and returns its manifest record (split left for
// AssignSplits).
ObjectRecord WriteObject(const TriangleMesh& mesh,
                         const std::string& id,
                         const std::string& category,
                         const std::string& source,
                         double scale,
                         const ObjectDefaults& defaults,
                         const std::string& output_dir);

struct ObjectResults {
  std::vector<ObjectRecord> written;                        // in item order
  std::vector<std::pair<std::string, std::string>> failed;  // (source, reason), in item order
  // (id, what the repair did) for the written objects whose repair said something (import).
  std::vector<std::pair<std::string, std::string>> repaired;
};

// Runs make_object(k) for k in [0, count) on `threads` threads with a progress bar. An exception
// fails item k — reported as (source(k), message) — and the others go on.
ObjectResults BuildObjects(size_t count,
                           int threads,
                           const std::string& label,
                           const std::function<std::string(size_t)>& source,
                           const std::function<ObjectRecord(size_t)>& make_object);

// Merges `records` into <output_dir>/manifest.json (created when missing), assigns splits to new
// objects, and writes <command>_options.json and <command>_report.json (written ids, failures with
// their reasons, and what the repair did to each written object). Returns the summary.
ObjectSetSummary FinishObjectSet(const std::string& output_dir,
                                 const std::string& command,
                                 const std::string& options_json,
                                 const ObjectDefaults& defaults,
                                 const ObjectResults& results);

}  // namespace gf
