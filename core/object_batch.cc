#include "core/object_batch.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/options.h"
#include "core/progress.h"

#include <algorithm>
#include <cstdlib>
#include <exception>
#include <utility>

namespace gf {
namespace {

int ParseCount(const std::string& text, const std::string& what) {
  char* end = nullptr;
  const long value = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || value < 0 || value > 1000000) {
    throw OptionError("option 'shard': " + what + " '" + text + "' is not a count");
  }
  return static_cast<int>(value);
}

}  // namespace

ShardSpec ShardSpec::Parse(const std::string& text) {
  ShardSpec shard;
  if (text.empty()) {
    const char* id = std::getenv("SLURM_ARRAY_TASK_ID");
    if (id == nullptr) return shard;
    const char* count = std::getenv("SLURM_ARRAY_TASK_COUNT");
    const char* min = std::getenv("SLURM_ARRAY_TASK_MIN");
    if (count == nullptr)
      throw OptionError(
          "option 'shard': SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not");
    shard.count = ParseCount(count, "SLURM_ARRAY_TASK_COUNT");
    shard.index =
        ParseCount(id, "SLURM_ARRAY_TASK_ID") - (min ? ParseCount(min, "SLURM_ARRAY_TASK_MIN") : 0);
  } else {
    const size_t slash = text.find('/');
    if (slash == std::string::npos)
      throw OptionError("option 'shard': expected K/N, got '" + text + "'");
    shard.index = ParseCount(text.substr(0, slash), "K");
    shard.count = ParseCount(text.substr(slash + 1), "N");
  }
  if (shard.count < 1 || shard.index < 0 || shard.index >= shard.count) {
    throw OptionError("option 'shard': expected 0 <= K < N, got " + std::to_string(shard.index) +
                      "/" + std::to_string(shard.count));
  }
  return shard;
}

bool IsObjectSplit(const std::string& split) {
  return split.empty() || split == "train" || split == "test" || split == "validation";
}

std::vector<const ObjectRecord*> SelectObjects(const ObjectManifest& manifest,
                                               const std::vector<std::string>& object_ids,
                                               const std::string& split,
                                               const ShardSpec& shard,
                                               const std::string& manifest_dir) {
  if (!IsObjectSplit(split))
    throw OptionError("option 'split': expected " + std::string(kObjectSplits) + ", got '" + split +
                      "'");
  for (const std::string& id : object_ids) {
    if (manifest.Find(id) == nullptr) {
      throw OptionError("option 'object_ids': '" + id + "' is not in " + manifest_dir +
                        "/manifest.json");
    }
  }
  const std::vector<std::string> validation =
      split == "validation" ? ValidationObjectIds(manifest, 1) : std::vector<std::string>();
  const auto in_split = [&](const ObjectRecord& r) {
    if (split == "validation")
      return std::find(validation.begin(), validation.end(), r.id) != validation.end();
    return split.empty() || r.split == split;
  };
  std::vector<const ObjectRecord*> selected;
  for (size_t i = 0; i < manifest.objects.size(); ++i) {
    const ObjectRecord& r = manifest.objects[i];
    const bool listed = object_ids.empty() ||
                        std::find(object_ids.begin(), object_ids.end(), r.id) != object_ids.end();
    if (listed && in_split(r) && shard.Owns(i)) selected.push_back(&r);
  }
  return selected;
}

std::vector<const ObjectRecord*> ObjectsWithoutOutput(
    const std::vector<const ObjectRecord*>& objects,
    const std::string& output_dir,
    int* already_done) {
  std::vector<const ObjectRecord*> todo;
  for (const ObjectRecord* r : objects) {
    if (FileExists(output_dir + "/" + r->id + ".h5")) {
      ++*already_done;
    } else {
      todo.push_back(r);
    }
  }
  return todo;
}

ObjectBatch::ObjectBatch(ObjectBatchSpec spec)
    : spec_(std::move(spec)), start_(std::chrono::steady_clock::now()) {
  manifest_ = ReadManifest(spec_.objects_dir + "/manifest.json");
  selected_ =
      SelectObjects(manifest_, spec_.object_ids, spec_.split, spec_.shard, spec_.objects_dir);
  todo_ =
      spec_.resume ? ObjectsWithoutOutput(selected_, spec_.output_dir, &already_done_) : selected_;
  if (!spec_.output_dir.empty()) CreateDirectories(spec_.output_dir);
  if (!spec_.options_json.empty()) {
    WriteFileAtomically(spec_.output_dir + "/" + spec_.stage + "_options.json", spec_.options_json);
  }
}

ObjectBatchReport ObjectBatch::Run(const ObjectFunction& per_object,
                                   ProgressBar* progress,
                                   const SkipRule& skip) const {
  ObjectBatchReport report;
  report.already_done = already_done_;
  for (const ObjectRecord* record : todo_) {
    const std::string why = skip ? skip(*record) : std::string();
    if (!why.empty()) {
      report.skipped.emplace_back(record->id, why);
      continue;
    }
    try {
      per_object(*record);
      ++report.written;
    } catch (const std::exception& e) {
      report.failed.emplace_back(record->id, e.what());
    }
  }
  if (progress != nullptr) progress->Finish();
  return report;
}

void ObjectBatch::LogSummary(const ObjectBatchReport& report,
                             const std::function<void()>& details) const {
  LogObjectBatch(spec_.stage, report, Seconds());
  if (details) details();
  LogObjectFailures(report);
}

std::string ObjectBatch::OutputPath(const ObjectRecord& record) const {
  return spec_.output_dir + "/" + record.id + ".h5";
}

double ObjectBatch::Seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

}  // namespace gf
