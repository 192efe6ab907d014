// RunDatagen: labelled grasps for every object of an object set.
//
// Per object: candidates (antipodal, random, far; datagen/candidates.h) → geometric labels
// (collision, empty; datagen/geometric_labels.h) → a Bullet trial for the survivors
// (datagen/grasp_sim.h) → grasps/<id>.h5 in the ACRONYM layout (core/grasp_file.h).
//
// Scale-out and restarts: objects are dealt to shards round-robin by their sorted index (--shard
// K/N, or Slurm's SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT); an object's candidates are
// simulated in chunks that are checkpointed under <output>/.parts/<id>/, so a run killed at any
// moment (kill -9 included) and started again redoes at most the chunks in flight, and the finished
// files equal those of an uninterrupted run. A finished <id>.h5 is never recomputed.
#pragma once

#include "core/batch_report.h"
#include "core/manifest.h"
#include "core/object_batch.h"
#include "datagen/candidates.h"
#include "datagen/convex_decomposition.h"
#include "datagen/grasp_sim.h"
#include "datagen/label_votes.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace gf {

struct DatagenOptions {
  std::string objects_dir = "objects";  // holds manifest.json
  std::string output_dir = "grasps";
  std::string gripper = "franka_panda";  // a name in configs/grippers/ or a .json path
  uint64_t seed = 0;                     // keys every candidate: (seed, object id, index)
  std::string shard;                     // "K/N"; empty: Slurm array variables or the whole set
  std::vector<std::string> object_ids;   // only these objects (empty: all in the manifest)
  std::string split;                     // only "train" or "test" objects (empty: both)
  int threads = 0;                       // 0: all cores
  int chunk_size = 2000;                 // candidates per checkpoint
  double max_object_extent = 0.6;        // m; larger objects are reported and skipped
  bool progress = true;
  CandidateOptions candidates;
  GraspSimOptions sim;
  ConvexDecompositionOptions decomposition;
  // --votes K: K jittered trials per simulated grasp, labelled by majority (keyed by `seed`).
  VoteOptions votes;
  void Check() const;
  void Register(OptionRegistry* registry);
  // The options as JSON, as stored in the grasp files and datagen_options.json. With votes = 1 the
  // vote options are left out, so single-trial runs give the bytes they gave before --votes.
  std::string ToJson() const;
};

struct DatagenSummary {
  ObjectBatchReport objects;
  int64_t candidates = 0;
  int64_t simulated = 0;
  std::array<int64_t, 6> per_reason{};  // indexed by GraspReason
  double seconds = 0.0;
  double prefilter_seconds = 0.0;  // thread-seconds spent on geometric labels
  double sim_seconds = 0.0;        // thread-seconds spent in Bullet trials
  int64_t positives() const { return per_reason[0]; }
};

DatagenSummary RunDatagen(const DatagenOptions& options);

}  // namespace gf
