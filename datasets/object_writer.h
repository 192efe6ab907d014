// Shared by the procedural generator and the importer: storing one object and closing a run.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "core/mesh.h"
#include "datasets/manifest.h"
#include "datasets/object_set.h"

namespace gf {

// Writes <output_dir>/meshes/<id>.ply and returns its manifest record (split left for AssignSplits).
ObjectRecord WriteObject(const TriangleMesh& mesh,
                         const std::string& id,
                         const std::string& category,
                         const std::string& source,
                         double scale,
                         const ObjectDefaults& defaults,
                         const std::string& output_dir);

// Merges `records` into <output_dir>/manifest.json (created when missing), assigns splits to new
// objects, and writes <command>_options.json and <command>_report.json. Returns the summary.
ObjectSetSummary FinishObjectSet(const std::string& output_dir,
                                 const std::string& command,
                                 const std::string& options_json,
                                 const ObjectDefaults& defaults,
                                 const std::vector<ObjectRecord>& records,
                                 const std::vector<std::pair<std::string, std::string>>& failed);

}  // namespace gf
