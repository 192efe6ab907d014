// The loop every per-object stage runs: render, datagen, augment, refine's batch mode and evaluate.
//
//   select the objects (ids, split, shard) → skip those a previous run finished (<output>/<id>.h5
//   exists, written atomically) → the options beside the output → the stage's function per object,
//   a failure isolated to its object → the batch report on the console.
//
// A stage supplies its per-object function and its own summary lines; ObjectBatch owns the rest,
// so every stage resumes, reports and fails the same way.
#pragma once

#include "core/batch_report.h"
#include "core/manifest.h"

#include <chrono>
#include <functional>
#include <string>
#include <vector>

namespace gf {

class ProgressBar;

struct ShardSpec {
  int index = 0;  // 0-based
  int count = 1;
  // "K/N" (0 ≤ K < N); "" reads Slurm's array variables, or means 0/1 outside Slurm.
  static ShardSpec Parse(const std::string& text);
  bool Owns(size_t item) const { return static_cast<int>(item % count) == index; }
};

// The objects of `manifest` this shard works on: those in object_ids (all when empty) and in
// `split` ("train", "test", "validation" = ValidationObjectIds(manifest, 1), or all when empty).
// The shard deal is over the whole sorted manifest, so the filters never change which shard owns an
// object. Throws OptionError for a split IsObjectSplit refuses, or naming an id that the manifest
// (read from manifest_dir) lacks.
// Whether `split` is a selection SelectObjects knows: "" (all), "train", "test" or "validation";
// the stages' Check() use it with kObjectSplits as the expected value.
bool IsObjectSplit(const std::string& split);
inline constexpr const char kObjectSplits[] = "train, test, validation or empty (all)";

std::vector<const ObjectRecord*> SelectObjects(const ObjectManifest& manifest,
                                               const std::vector<std::string>& object_ids,
                                               const std::string& split,
                                               const ShardSpec& shard,
                                               const std::string& manifest_dir);

// The objects whose output <output_dir>/<id>.h5 does not exist yet; those that have one (finished
// by an earlier run, written atomically) are counted in *already_done. How every per-object stage
// resumes.
std::vector<const ObjectRecord*> ObjectsWithoutOutput(
    const std::vector<const ObjectRecord*>& objects,
    const std::string& output_dir,
    int* already_done);

struct ObjectBatchSpec {
  std::string stage;                    // names the log lines and <stage>_options.json
  std::string objects_dir;              // holds manifest.json
  std::vector<std::string> object_ids;  // only these (empty: all)
  std::string split;       // "train", "test", "validation" (ValidationObjectIds) or "" (all)
  ShardSpec shard;         // the whole set by default
  std::string output_dir;  // created; "" when the stage writes elsewhere
  // Written to <output_dir>/<stage>_options.json when not empty: the options the run used.
  std::string options_json;
  bool resume = true;  // skip the objects whose <output_dir>/<id>.h5 exists
};

class ObjectBatch {
 public:
  // Reads the manifest, selects the objects and, when resuming, counts those already done; creates
  // the output folder and writes the options. Throws InputError / OptionError naming the file or
  // the option (nothing is written then).
  explicit ObjectBatch(ObjectBatchSpec spec);
  ObjectBatch(const ObjectBatch&) = delete;  // selected_ and todo_ point into manifest_
  ObjectBatch& operator=(const ObjectBatch&) = delete;

  // Why an object is skipped (not failed, not written); "" runs it.
  using SkipRule = std::function<std::string(const ObjectRecord&)>;
  using ObjectFunction = std::function<void(const ObjectRecord&)>;

  // Calls `per_object` for every object still to do, in manifest order. An exception fails its
  // object only: the reason goes into the report and the batch goes on. Finishes `progress` when
  // given.
  ObjectBatchReport Run(const ObjectFunction& per_object,
                        ProgressBar* progress = nullptr,
                        const SkipRule& skip = nullptr) const;

  // "<stage>: N objects written, ...", then `details` (the stage's own lines), then one line per
  // failed object, so the reasons end the summary.
  void LogSummary(const ObjectBatchReport& report,
                  const std::function<void()>& details = nullptr) const;

  const ObjectBatchSpec& spec() const { return spec_; }
  const ObjectManifest& manifest() const { return manifest_; }
  const std::vector<const ObjectRecord*>& selected() const { return selected_; }
  const std::vector<const ObjectRecord*>& todo() const { return todo_; }
  int already_done() const { return already_done_; }
  // <output_dir>/<id>.h5: the file whose existence marks the object as done.
  std::string OutputPath(const ObjectRecord& record) const;
  // Since construction.
  double Seconds() const;

 private:
  ObjectBatchSpec spec_;
  std::chrono::steady_clock::time_point start_;
  ObjectManifest manifest_;
  std::vector<const ObjectRecord*> selected_;  // point into manifest_
  std::vector<const ObjectRecord*> todo_;
  int already_done_ = 0;
};

}  // namespace gf
