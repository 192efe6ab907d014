#include "datagen/datagen.h"

#include "core/grasp_file.h"
#include "core/manifest.h"
#include "core/object_batch.h"
#include "core/options.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "datagen/checkpointed_chunks.h"
#include "datagen/grasp_labeler.h"

#include <spdlog/spdlog.h>

#include <chrono>

namespace gf {
namespace {

constexpr const char* kProducer = "gf-datagen 0.1.0";

GraspSource ToSource(CandidateKind kind) {
  switch (kind) {
    case CandidateKind::kAntipodal:
      return GraspSource::kAntipodal;
    case CandidateKind::kRandom:
      return GraspSource::kRandom;
    case CandidateKind::kFar:
      return GraspSource::kFarNegative;
  }
  return GraspSource::kRandom;
}

// Labels candidates [begin, end) of one object: sampled in parallel (each keyed by its index),
// then labelled by the shared ObjectLabeler.
GraspSet LabelChunk(ObjectLabeler* labeler,
                    const CandidateSampler& sampler,
                    const GraspSet& header,
                    int64_t begin,
                    int64_t end,
                    double* sampling_seconds,
                    ProgressBar* progress) {
  const size_t n = static_cast<size_t>(end - begin);
  std::vector<GraspCandidate> candidates(n);
  const auto t0 = std::chrono::steady_clock::now();
  ParallelFor(n, labeler->threads(), [&](size_t k, int) {
    candidates[k] = sampler.Get(begin + static_cast<int64_t>(k));
  });
  *sampling_seconds += SecondsSince(t0) * labeler->threads();
  std::vector<Eigen::Matrix4d> poses(n);
  for (size_t k = 0; k < n; ++k) poses[k] = candidates[k].T_obj_grasp;
  GraspSet chunk = labeler->Label(poses, progress);
  chunk.options_json = header.options_json;
  chunk.seed = header.seed;
  chunk.producer = header.producer;
  chunk.source.resize(n);
  chunk.candidate_index.resize(n);
  for (size_t k = 0; k < n; ++k) {
    chunk.source[k] = static_cast<uint8_t>(ToSource(candidates[k].kind));
    chunk.candidate_index[k] = candidates[k].index;
  }
  return chunk;
}

// The labels by reason, after the batch line.
void LogDatagenCounts(const DatagenSummary& summary, int votes) {
  if (summary.candidates == 0) return;
  if (votes > 1) {
    spdlog::info("  {} votes per simulated grasp: {} Bullet trials, labels by majority",
                 votes,
                 summary.simulated * votes);
  }
  spdlog::info(
      "  {} candidates, {} simulated, {} positive ({:.1f} % of all, {:.1f} % of simulated)",
      summary.candidates,
      summary.simulated,
      summary.positives(),
      100.0 * summary.positives() / summary.candidates,
      summary.simulated ? 100.0 * summary.positives() / summary.simulated : 0.0);
  for (int r = 0; r < kNumGraspReasons; ++r) {
    if (summary.per_reason[r] > 0) {
      spdlog::info("  {:>13}: {}", ToString(static_cast<GraspReason>(r)), summary.per_reason[r]);
    }
  }
}

}  // namespace

void DatagenOptions::Check() const {
  CheckOption(!objects_dir.empty(), "objects", "a folder with manifest.json");
  CheckOption(!output_dir.empty(), "output", "an output folder");
  CheckOption(IsObjectSplit(split), "split", kObjectSplits);
  CheckOption(threads >= 0, "threads", "0 (all cores) or a positive count");
  CheckOption(chunk_size >= 1, "chunk_size", "a positive count");
  CheckOption(max_object_extent > 0.0, "max_object_extent", "a positive length in metres");
  ShardSpec::Parse(shard);
  candidates.Check();
  sim.Check();
  decomposition.Check();
  votes.Check();
}

namespace {

// Every option but the vote options, which ToJson leaves out for single-trial runs.
void RegisterAllButVotes(DatagenOptions* o, OptionRegistry* r) {
  r->Add("objects", &o->objects_dir, "object set folder (manifest.json from gf-datasets)");
  r->Add("output", &o->output_dir, "folder of the grasp files <id>.h5");
  r->Add("gripper", &o->gripper, "gripper config: a name in configs/grippers/ or a .json path");
  r->Add("seed", &o->seed, "seed of the candidates: (seed, object id, index) keys every draw");
  r->Add("shard",
         &o->shard,
         "K/N: this process labels objects K, K+N, ... (default: Slurm array variables)");
  r->Add("object_ids", &o->object_ids, "comma-separated object ids (empty: all)");
  r->Add("split",
         &o->split,
         "only these objects: train, test, validation (gf-train --eval_split's) or empty (all)");
  r->Add("threads", &o->threads, "worker threads (0: all cores)");
  r->Add("chunk_size", &o->chunk_size, "candidates per checkpoint chunk");
  r->Add("max_object_extent", &o->max_object_extent, "objects larger than this are skipped, m");
  r->Add("progress", &o->progress, "show a progress bar");
  o->candidates.Register(r);
  o->sim.Register(r);
  o->decomposition.Register(r);
}

}  // namespace

void DatagenOptions::Register(OptionRegistry* r) {
  RegisterAllButVotes(this, r);
  votes.Register(r);
}

std::string DatagenOptions::ToJson() const {
  DatagenOptions copy = *this;
  OptionRegistry registry;
  RegisterAllButVotes(&copy, &registry);
  if (votes.votes != 1) copy.votes.Register(&registry);
  return registry.ToJsonString();
}

DatagenSummary RunDatagen(const DatagenOptions& options) {
  options.Check();
  const GripperModel gripper = LoadGripper(ResolveGripperPath(options.gripper));
  ObjectBatchSpec spec;
  spec.stage = "datagen";
  spec.objects_dir = options.objects_dir;
  spec.object_ids = options.object_ids;
  spec.split = options.split;
  spec.shard = ShardSpec::Parse(options.shard);
  spec.output_dir = options.output_dir;
  spec.options_json = options.ToJson();
  const ObjectBatch batch(spec);
  // The copy inside every grasp file leaves out where and how the run was executed (folders, shard,
  // threads), so the same labels give the same bytes wherever and however they were computed.
  DatagenOptions portable = options;
  portable.objects_dir = portable.output_dir = portable.shard = "";
  portable.threads = 0;
  portable.progress = true;
  const std::string options_json = portable.ToJson();

  DatagenSummary summary;
  const int threads = ResolveThreadCount(options.threads);
  const int64_t per_object = options.candidates.PerObject();
  spdlog::info("datagen: shard {}/{}: {} objects ({} already done), {} candidates each, {} threads",
               spec.shard.index,
               spec.shard.count,
               batch.selected().size(),
               batch.already_done(),
               per_object,
               threads);
  ProgressBar progress(
      "datagen", batch.todo().size() * static_cast<size_t>(per_object), options.progress);
  const auto label_object = [&](const ObjectRecord& record) {
    ObjectLabelerOptions labeler_options;
    labeler_options.sim = options.sim;
    labeler_options.decomposition = options.decomposition;
    labeler_options.max_object_extent = options.max_object_extent;
    labeler_options.hull_cache_dir = options.output_dir + "/.cache";
    labeler_options.threads = threads;
    labeler_options.votes = options.votes;
    labeler_options.vote_seed = options.seed;
    ObjectLabeler labeler(record, options.objects_dir, gripper, labeler_options);
    const CandidateSampler sampler(
        labeler.query(), gripper, options.candidates, options.seed, record.id);
    GraspSet header = labeler.Header();
    header.options_json = options_json;
    header.seed = options.seed;
    header.producer = kProducer;
    double sampling_seconds = 0.0;
    const GraspSet all = LabelInCheckpointedChunks(
        batch.OutputPath(record),
        options.output_dir + "/.parts/" + record.id,
        sampler.size(),
        options.chunk_size,
        header,
        [&](int64_t begin, int64_t end) {
          return LabelChunk(&labeler, sampler, header, begin, end, &sampling_seconds, &progress);
        },
        &progress);
    summary.candidates += static_cast<int64_t>(all.size());
    for (size_t i = 0; i < all.size(); ++i) {
      ++summary.per_reason.at(all.reason[i]);
      summary.simulated += all.reason[i] != static_cast<uint8_t>(GraspReason::kCollision) &&
                           all.reason[i] != static_cast<uint8_t>(GraspReason::kEmpty);
    }
    summary.prefilter_seconds += sampling_seconds + labeler.prefilter_seconds();
    summary.sim_seconds += labeler.sim_seconds();
  };
  summary.objects = batch.Run(label_object, &progress);
  summary.seconds = batch.Seconds();
  batch.LogSummary(summary.objects, [&] { LogDatagenCounts(summary, options.votes.votes); });
  return summary;
}

}  // namespace gf
