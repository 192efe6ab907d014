#include "datagen/datagen.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/grasp_file.h"
#include "core/mesh_io.h"
#include "core/mesh_query.h"
#include "core/options.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "datagen/geometric_labels.h"
#include "datasets/manifest.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <memory>

namespace gf {
namespace fs = std::filesystem;
namespace {

constexpr const char* kProducer = "gf-datagen 0.1.0";

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

int ParseCount(const std::string& text, const std::string& what) {
  char* end = nullptr;
  const long value = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || value < 0 || value > 1000000) {
    throw OptionError("option 'shard': " + what + " '" + text + "' is not a count");
  }
  return static_cast<int>(value);
}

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

// Everything one object's chunks need, built once per object.
struct ObjectContext {
  const ObjectRecord* record = nullptr;
  std::unique_ptr<MeshQuery> query;
  std::unique_ptr<CandidateSampler> sampler;
  std::vector<HullPoints> hulls;
  GraspSet header;  // object and gripper info, run metadata; no grasps
};

// Per-thread state: one Bullet world each (Debian's Bullet has no BT_THREADSAFE).
struct Worker {
  std::unique_ptr<GraspSimulator> sim;
  double prefilter_seconds = 0.0;
  double sim_seconds = 0.0;
};

GraspSet LabelChunk(const ObjectContext& object,
                    const GripperModel& gripper,
                    const DatagenOptions& options,
                    int64_t begin,
                    int64_t end,
                    std::vector<Worker>* workers,
                    ProgressBar* progress) {
  const size_t n = static_cast<size_t>(end - begin);
  GraspSet chunk = object.header;
  chunk.T_obj_grasp.resize(n);
  chunk.object_in_gripper.assign(n, 0);
  chunk.closing_linear.assign(n, 0.0);
  chunk.closing_angular.assign(n, 0.0);
  chunk.shaking_linear.assign(n, 0.0);
  chunk.shaking_angular.assign(n, 0.0);
  chunk.reason.assign(n, 0);
  chunk.source.assign(n, 0);
  chunk.final_width.assign(n, 0.0);
  chunk.contact_count.assign(n, 0);
  chunk.candidate_index.assign(n, 0);
  ParallelFor(n, static_cast<int>(workers->size()), [&](size_t k, int thread) {
    Worker& worker = (*workers)[thread];
    const auto t0 = std::chrono::steady_clock::now();
    const GraspCandidate candidate = object.sampler->Get(begin + static_cast<int64_t>(k));
    const GeometricLabel label = LabelGeometry(*object.query, gripper, candidate.T_obj_grasp);
    chunk.T_obj_grasp[k] = candidate.T_obj_grasp;
    chunk.source[k] = static_cast<uint8_t>(ToSource(candidate.kind));
    chunk.candidate_index[k] = candidate.index;
    worker.prefilter_seconds += SecondsSince(t0);
    if (label == GeometricLabel::kCollision) {
      chunk.reason[k] = static_cast<uint8_t>(GraspReason::kCollision);
      chunk.final_width[k] = gripper.max_opening;
    } else if (label == GeometricLabel::kEmpty) {
      chunk.reason[k] = static_cast<uint8_t>(GraspReason::kEmpty);
      chunk.final_width[k] = gripper.min_opening;
    } else {
      const auto t1 = std::chrono::steady_clock::now();
      if (!worker.sim) {
        worker.sim = std::make_unique<GraspSimulator>(gripper, options.sim);
        worker.sim->SetObject(
            object.hulls, object.query->properties(), object.record->mass, object.record->friction);
      }
      const GraspTrialResult result = worker.sim->Run(candidate.T_obj_grasp);
      chunk.object_in_gripper[k] = result.held ? 1 : 0;
      chunk.reason[k] = result.reason;
      chunk.closing_linear[k] = result.closing_linear;
      chunk.closing_angular[k] = result.closing_angular;
      chunk.shaking_linear[k] = result.shaking_linear;
      chunk.shaking_angular[k] = result.shaking_angular;
      chunk.final_width[k] = result.final_width;
      chunk.contact_count[k] = result.contact_count;
      worker.sim_seconds += SecondsSince(t1);
    }
    if (progress != nullptr) progress->Advance();
  });
  return chunk;
}

ObjectContext PrepareObject(const ObjectRecord& record,
                            const GripperModel& gripper,
                            const DatagenOptions& options,
                            const std::string& options_json) {
  ObjectContext object;
  object.record = &record;
  const std::string mesh_path = options.objects_dir + "/" + record.mesh;
  const TriangleMesh mesh = ReadObjectPly(mesh_path);
  if (!ComputeTopology(mesh).IsWatertight()) {
    throw InputError(mesh_path + ": mesh: not watertight; physics needs a closed object");
  }
  object.query = std::make_unique<MeshQuery>(mesh);
  const MassProperties& props = object.query->properties();
  if (props.Extent().maxCoeff() > options.max_object_extent) {
    throw InputError(mesh_path + ": extent: " + std::to_string(props.Extent().maxCoeff()) +
                     " m is larger than max_object_extent");
  }
  object.sampler = std::make_unique<CandidateSampler>(
      *object.query, gripper, options.candidates, options.seed, record.id);
  object.hulls = DecomposeConvexCached(
      mesh, options.decomposition, options.output_dir + "/.cache/" + record.id + ".hulls");
  GraspSet& h = object.header;
  h.object.file = record.mesh;
  h.object.scale = 1.0;  // the stored mesh is already in metres
  h.object.mass = record.mass;
  h.object.friction = record.friction;
  h.object.volume = props.volume;
  h.object.density = props.volume > 0 ? record.mass / props.volume : 0.0;
  h.object.com = props.centroid;
  h.object.inertia = props.inertia_unit_density * h.object.density;
  h.gripper_type = gripper.name;
  h.gripper_configuration = {gripper.max_opening};
  h.options_json = options_json;
  h.seed = options.seed;
  h.producer = kProducer;
  return object;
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

void DatagenOptions::Check() const {
  CheckOption(!objects_dir.empty(), "objects", "a folder with manifest.json");
  CheckOption(!output_dir.empty(), "output", "an output folder");
  CheckOption(
      split.empty() || split == "train" || split == "test", "split", "\"\", \"train\" or \"test\"");
  CheckOption(threads >= 0, "threads", "0 (all cores) or a positive count");
  CheckOption(chunk_size >= 1, "chunk_size", "a positive count");
  CheckOption(max_object_extent > 0.0, "max_object_extent", "a positive length in metres");
  ShardSpec::Parse(shard);
  candidates.Check();
  sim.Check();
  decomposition.Check();
}

void DatagenOptions::Register(OptionRegistry* r) {
  r->Add("objects", &objects_dir, "object set folder (manifest.json from gf-datasets)");
  r->Add("output", &output_dir, "folder of the grasp files <id>.h5");
  r->Add("gripper", &gripper, "gripper config: a name in configs/grippers/ or a .json path");
  r->Add("seed", &seed, "seed of the candidates: (seed, object id, index) keys every draw");
  r->Add("shard",
         &shard,
         "K/N: this process labels objects K, K+N, ... (default: Slurm array variables)");
  r->Add("object_ids", &object_ids, "comma-separated object ids (empty: all)");
  r->Add("split", &split, "only train or test objects (empty: both)");
  r->Add("threads", &threads, "worker threads (0: all cores)");
  r->Add("chunk_size", &chunk_size, "candidates per checkpoint chunk");
  r->Add("max_object_extent", &max_object_extent, "objects larger than this are skipped, m");
  r->Add("progress", &progress, "show a progress bar");
  candidates.Register(r);
  sim.Register(r);
  decomposition.Register(r);
}

DatagenSummary RunDatagen(const DatagenOptions& options) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  const ShardSpec shard = ShardSpec::Parse(options.shard);
  const GripperModel gripper = LoadGripper(ResolveGripperPath(options.gripper));
  const ObjectManifest manifest = ReadManifest(options.objects_dir + "/manifest.json");
  for (const std::string& id : options.object_ids) {
    if (manifest.Find(id) == nullptr) {
      throw OptionError("option 'object_ids': '" + id + "' is not in " + options.objects_dir +
                        "/manifest.json");
    }
  }
  // The shard deal is over the whole sorted manifest, so filters never change which shard owns an
  // object.
  std::vector<const ObjectRecord*> mine;
  for (size_t i = 0; i < manifest.objects.size(); ++i) {
    const ObjectRecord& r = manifest.objects[i];
    const bool selected = options.object_ids.empty() ||
                          std::find(options.object_ids.begin(), options.object_ids.end(), r.id) !=
                              options.object_ids.end();
    if (selected && (options.split.empty() || r.split == options.split) && shard.Owns(i))
      mine.push_back(&r);
  }
  CreateDirectories(options.output_dir);
  WriteFileAtomically(options.output_dir + "/datagen_options.json", OptionsToJson(options));
  // The copy inside every grasp file leaves out where and how the run was executed (folders, shard,
  // threads), so the same labels give the same bytes wherever and however they were computed.
  DatagenOptions portable = options;
  portable.objects_dir = portable.output_dir = portable.shard = "";
  portable.threads = 0;
  portable.progress = true;
  const std::string options_json = OptionsToJson(portable);

  DatagenSummary summary;
  std::vector<const ObjectRecord*> todo;
  for (const ObjectRecord* r : mine) {
    if (FileExists(options.output_dir + "/" + r->id + ".h5")) {
      ++summary.objects_already_done;
    } else {
      todo.push_back(r);
    }
  }
  const int threads = ResolveThreadCount(options.threads);
  const int64_t per_object = options.candidates.PerObject();
  spdlog::info("datagen: shard {}/{}: {} objects ({} already done), {} candidates each, {} threads",
               shard.index,
               shard.count,
               mine.size(),
               summary.objects_already_done,
               per_object,
               threads);
  ProgressBar progress("datagen", todo.size() * static_cast<size_t>(per_object), options.progress);
  for (const ObjectRecord* record : todo) {
    const std::string final_path = options.output_dir + "/" + record->id + ".h5";
    const std::string parts_dir = options.output_dir + "/.parts/" + record->id;
    try {
      const ObjectContext object = PrepareObject(*record, gripper, options, options_json);
      std::vector<Worker> workers(threads);
      GraspSet all = object.header;
      const int64_t total = object.sampler->size();
      for (int64_t begin = 0; begin < total; begin += options.chunk_size) {
        const int64_t end = std::min<int64_t>(total, begin + options.chunk_size);
        const std::string part =
            parts_dir + "/chunk_" + std::to_string(begin / options.chunk_size) + ".h5";
        GraspSet chunk;
        if (FileExists(part)) {
          chunk = ReadGraspFile(part);
          if (static_cast<int64_t>(chunk.size()) != end - begin ||
              chunk.options_json != options_json) {
            throw InputError(part + ": checkpoint from a different run (delete " + parts_dir +
                             " to restart)");
          }
          progress.Advance(chunk.size());
        } else {
          chunk = LabelChunk(object, gripper, options, begin, end, &workers, &progress);
          WriteGraspFile(part, chunk);
        }
        all.Append(chunk);
      }
      WriteGraspFile(final_path, all);
      fs::remove_all(parts_dir);
      ++summary.objects_written;
      summary.candidates += static_cast<int64_t>(all.size());
      for (size_t i = 0; i < all.size(); ++i) {
        ++summary.per_reason.at(all.reason[i]);
        summary.simulated += all.reason[i] != static_cast<uint8_t>(GraspReason::kCollision) &&
                             all.reason[i] != static_cast<uint8_t>(GraspReason::kEmpty);
      }
      for (const Worker& w : workers) {
        summary.prefilter_seconds += w.prefilter_seconds;
        summary.sim_seconds += w.sim_seconds;
      }
    } catch (const std::exception& e) {
      summary.objects_failed.emplace_back(record->id, e.what());
    }
  }
  progress.Finish();
  summary.seconds = SecondsSince(start);

  spdlog::info("datagen: {} objects written, {} already done, {} failed in {}",
               summary.objects_written,
               summary.objects_already_done,
               summary.objects_failed.size(),
               FormatDuration(summary.seconds));
  if (summary.candidates > 0) {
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
  for (const auto& [id, reason] : summary.objects_failed) spdlog::error("  {}: {}", id, reason);
  return summary;
}

}  // namespace gf
