#include "datasets/object_writer.h"

#include "core/file_utils.h"
#include "core/mesh_io.h"
#include "core/parallel.h"
#include "core/progress.h"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

namespace gf {

ObjectRecord WriteObject(const TriangleMesh& mesh,
                         const std::string& id,
                         const std::string& category,
                         const std::string& source,
                         double scale,
                         const ObjectDefaults& defaults,
                         const std::string& output_dir) {
  ObjectRecord record;
  record.id = id;
  record.category = category;
  record.source = source;
  record.mesh = "meshes/" + id + ".ply";
  record.scale = scale;
  record.mass = defaults.mass;
  record.friction = defaults.friction;
  record.parts = mesh.part_names;
  const MassProperties props = ComputeMassProperties(mesh);
  record.volume = props.volume;
  record.extent = props.Extent();
  record.centroid = props.centroid;
  record.watertight = ComputeTopology(mesh).IsWatertight();
  WriteObjectPly(output_dir + "/" + record.mesh, mesh);
  return record;
}

ObjectResults BuildObjects(size_t count,
                           int threads,
                           const std::string& label,
                           const std::function<std::string(size_t)>& source,
                           const std::function<ObjectRecord(size_t)>& make_object) {
  std::vector<ObjectRecord> records(count);
  std::vector<std::string> errors(count);
  ProgressBar progress(label, count);
  ParallelFor(count, threads, [&](size_t k, int) {
    try {
      records[k] = make_object(k);
    } catch (const std::exception& e) {
      errors[k] = e.what();
    }
    progress.Advance();
  });
  progress.Finish();
  ObjectResults results;
  for (size_t k = 0; k < count; ++k) {
    if (errors[k].empty()) {
      results.written.push_back(records[k]);
    } else {
      results.failed.emplace_back(source(k), errors[k]);
    }
  }
  return results;
}

ObjectSetSummary FinishObjectSet(const std::string& output_dir,
                                 const std::string& command,
                                 const std::string& options_json,
                                 const ObjectDefaults& defaults,
                                 const ObjectResults& results) {
  const std::vector<ObjectRecord>& records = results.written;
  const std::vector<std::pair<std::string, std::string>>& failed = results.failed;
  ObjectSetSummary summary;
  summary.manifest_path = output_dir + "/manifest.json";
  ObjectManifest manifest;
  if (FileExists(summary.manifest_path)) manifest = ReadManifest(summary.manifest_path);
  for (const ObjectRecord& record : records) {
    // A re-run that rewrites an object keeps its split, so the held-out set never changes under a
    // user.
    ObjectRecord merged = record;
    if (const ObjectRecord* existing = manifest.Find(record.id)) merged.split = existing->split;
    // An explicit --split is the user's decision for the objects of this run, rewritten ones too.
    if (!defaults.split.empty()) merged.split = defaults.split;
    manifest.Upsert(merged);
    summary.written.push_back(record.id);
  }
  AssignSplits(defaults.test_fraction, defaults.split_seed, &manifest);
  WriteManifest(summary.manifest_path, manifest);
  WriteFileAtomically(output_dir + "/" + command + "_options.json", options_json);

  nlohmann::ordered_json report;
  report["command"] = command;
  report["written"] = summary.written;
  report["failed"] = nlohmann::ordered_json::array();
  for (const auto& [source, reason] : failed) {
    report["failed"].push_back({{"source", source}, {"reason", reason}});
  }
  if (!results.repaired.empty()) {
    report["repaired"] = nlohmann::ordered_json::array();
    for (const auto& [id, how] : results.repaired) {
      report["repaired"].push_back({{"id", id}, {"repair", how}});
    }
  }
  WriteFileAtomically(output_dir + "/" + command + "_report.json", report.dump(2) + "\n");
  summary.failed = failed;

  size_t test = 0;
  for (const ObjectRecord& r : manifest.objects) test += r.split == "test";
  spdlog::info(
      "{}: {} objects written, {} failed; manifest {} now lists {} objects ({} train, {} test)",
      command,
      summary.written.size(),
      failed.size(),
      summary.manifest_path,
      manifest.objects.size(),
      manifest.objects.size() - test,
      test);
  for (const auto& [source, reason] : failed) spdlog::error("  failed: {}", reason);
  return summary;
}

}  // namespace gf
