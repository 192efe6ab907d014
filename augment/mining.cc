#include "augment/mining.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/grasp_file.h"
#include "core/manifest.h"
#include "core/object_batch.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "core/rng.h"
#include "core/transform.h"
#include "datagen/checkpointed_chunks.h"
#include "datagen/grasp_labeler.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <filesystem>

namespace gf {
namespace fs = std::filesystem;
namespace {

constexpr const char* kProducer = "gf-augment 0.1.0";

// The simulation the parent grasps were labelled with, read from the options stored in their file,
// so that mined labels mean what the parents' labels mean.
ObjectLabelerOptions ParentLabelerOptions(const GraspSet& parent, const std::string& path) {
  ObjectLabelerOptions labeler;
  if (parent.options_json.empty()) {
    spdlog::warn(
        "{}: no graspflow/options_json (not written by gf-datagen); mining with the "
        "default simulation options",
        path);
    return labeler;
  }
  DatagenOptions datagen;
  OptionRegistry registry;
  datagen.Register(&registry);
  registry.LoadJsonText(parent.options_json, path + ": graspflow/options_json");
  labeler.sim = datagen.sim;
  labeler.decomposition = datagen.decomposition;
  labeler.max_object_extent = datagen.max_object_extent;
  // A parent labelled by votes (gf-datagen --votes K): its perturbations are voted on alike.
  labeler.votes = datagen.votes;
  labeler.vote_seed = datagen.seed;
  return labeler;
}

// Indices of the positive grasps that get perturbed: all, or max_parents of them drawn at random
// (keyed by the object), in file order.
std::vector<int64_t> ChooseParents(const GraspSet& parent,
                                   const MiningOptions& options,
                                   const std::string& object_id) {
  std::vector<int64_t> positives;
  for (size_t i = 0; i < parent.size(); ++i) {
    if (parent.object_in_gripper[i] == 1) positives.push_back(static_cast<int64_t>(i));
  }
  const size_t keep = options.max_parents > 0 ? static_cast<size_t>(options.max_parents) : 0;
  if (keep == 0 || positives.size() <= keep) return positives;
  Rng rng(options.seed, HashString(object_id + "/parents"));
  for (size_t i = 0; i < keep; ++i) {
    std::swap(positives[i],
              positives[i + static_cast<size_t>(rng.UniformInt(0, positives.size() - 1 - i))]);
  }
  positives.resize(keep);
  std::sort(positives.begin(), positives.end());
  return positives;
}

void CheckRange(const PerturbationRange& range, const std::string& name) {
  CheckOption(range.translation.allFinite() && (range.translation.array() >= 0).all(),
              name + "_translation",
              "lengths >= 0 in metres");
  CheckOption(
      range.rpy.allFinite() && (range.rpy.array() >= 0).all() && (range.rpy.array() <= kPi).all(),
      name + "_rotation",
      "angles in [0, pi] radians");
}

// What every object's mining shares: the run's options, the gripper, the options stored in every
// mined file (without folders, shard and threads, so the bytes do not depend on where the run was).
struct MiningContext {
  explicit MiningContext(const MiningOptions& run_options)
      : options(run_options),
        gripper(LoadGripper(ResolveGripperPath(run_options.gripper))),
        per_parent(run_options.positive_per_grasp + run_options.negative_per_grasp),
        threads(ResolveThreadCount(run_options.threads)),
        positive_range(run_options.PositiveRange()),
        negative_range(run_options.NegativeRange()) {
    MiningOptions portable = run_options;
    portable.objects_dir = portable.grasps_dir = portable.output_dir = portable.shard = "";
    portable.threads = 0;
    portable.progress = true;
    options_json = OptionsToJson(portable);
  }
  const MiningOptions& options;
  GripperModel gripper;
  std::string options_json;
  int per_parent;
  int threads;
  PerturbationRange positive_range;
  PerturbationRange negative_range;
};

// The progress total: every object's chosen positives times the perturbations per parent (grasp
// files read fast). A file that cannot be read is reported with its reason when its turn comes.
size_t CountPerturbations(const ObjectBatch& batch, const MiningContext& context) {
  size_t total = 0;
  for (const ObjectRecord* r : batch.todo()) {
    try {
      const GraspSet parent = ReadGraspFile(context.options.grasps_dir + "/" + r->id + ".h5");
      total += ChooseParents(parent, context.options, r->id).size() * context.per_parent;
    } catch (const std::exception&) {
    }
  }
  return total;
}

// Perturbations [begin, end) of one object's parents, labelled. Each is keyed by the parent's
// index in its file and its number j, so choosing other parents or chunks never changes a draw.
GraspSet MinePerturbations(const MiningContext& context,
                           const GraspSet& parent,
                           const std::vector<int64_t>& parents,
                           uint64_t stream,
                           const GraspSet& header,
                           int64_t begin,
                           int64_t end,
                           ObjectLabeler* labeler,
                           ProgressBar* progress) {
  const MiningOptions& options = context.options;
  const int per_parent = context.per_parent;
  const size_t n = static_cast<size_t>(end - begin);
  std::vector<Eigen::Matrix4d> poses(n);
  std::vector<std::array<double, 6>> perturbations(n);
  std::vector<int64_t> parent_index(n);
  std::vector<uint8_t> kind(n);
  for (size_t k = 0; k < n; ++k) {
    const int64_t item = begin + static_cast<int64_t>(k);
    const int64_t p = parents[item / per_parent];
    const int j = static_cast<int>(item % per_parent);
    kind[k] = j < options.positive_per_grasp ? 0 : 1;
    Rng rng(options.seed, stream, static_cast<uint64_t>(p) * per_parent + j);
    perturbations[k] =
        DrawPerturbation(kind[k] == 0 ? context.positive_range : context.negative_range, rng);
    poses[k] = ApplyPerturbation(parent.T_obj_grasp[p], perturbations[k]);
    parent_index[k] = p;
  }
  GraspSet chunk = labeler->Label(poses, progress);
  chunk.options_json = header.options_json;
  chunk.seed = header.seed;
  chunk.producer = header.producer;
  chunk.source.assign(n, static_cast<uint8_t>(GraspSource::kPerturbed));
  chunk.candidate_index.resize(n);
  for (size_t k = 0; k < n; ++k) chunk.candidate_index[k] = begin + static_cast<int64_t>(k);
  chunk.parent_index = std::move(parent_index);
  chunk.mining = std::move(kind);
  chunk.perturbation = std::move(perturbations);
  return chunk;
}

// One object: its positives perturbed and labelled in checkpointed chunks into <output>/<id>.h5.
void MineObject(const ObjectRecord& record,
                const MiningContext& context,
                ProgressBar* progress,
                MiningSummary* summary) {
  const MiningOptions& options = context.options;
  const std::string& id = record.id;
  const std::string parent_path = options.grasps_dir + "/" + id + ".h5";
  if (!FileExists(parent_path)) throw InputError(parent_path + ": no grasp file to mine");
  const GraspSet parent = ReadGraspFile(parent_path);
  const std::vector<int64_t> parents = ChooseParents(parent, options, id);
  ObjectLabelerOptions labeler_options = ParentLabelerOptions(parent, parent_path);
  labeler_options.threads = context.threads;
  // Reuse the hulls datagen computed for this object (the cache checks that they match).
  labeler_options.hull_cache_dir = options.output_dir + "/.cache";
  const std::string datagen_hulls = options.grasps_dir + "/.cache/" + id + ".hulls";
  const std::string our_hulls = labeler_options.hull_cache_dir + "/" + id + ".hulls";
  if (FileExists(datagen_hulls) && !FileExists(our_hulls)) {
    CreateDirectories(labeler_options.hull_cache_dir);
    fs::copy_file(datagen_hulls, our_hulls);
  }
  ObjectLabeler labeler(record, options.objects_dir, context.gripper, labeler_options);
  GraspSet header = labeler.Header();
  header.options_json = context.options_json;
  header.seed = options.seed;
  header.producer = kProducer;
  const int64_t total = static_cast<int64_t>(parents.size()) * context.per_parent;
  const uint64_t stream = HashString(id + "/mining");
  const GraspSet mined = LabelInCheckpointedChunks(
      options.output_dir + "/" + id + ".h5",
      options.output_dir + "/.parts/" + id,
      total,
      options.chunk_size,
      header,
      [&](int64_t begin, int64_t end) {
        return MinePerturbations(
            context, parent, parents, stream, header, begin, end, &labeler, progress);
      },
      progress);
  summary->parent_grasps += static_cast<int64_t>(parent.size());
  for (int label_value : parent.object_in_gripper) summary->parent_positives += label_value;
  summary->mined += static_cast<int64_t>(mined.size());
  for (size_t i = 0; i < mined.size(); ++i) {
    summary->mined_positives += mined.object_in_gripper[i];
    summary->hard_negatives += mined.mining[i] == 1 && mined.object_in_gripper[i] == 0;
  }
}

// The mining counts, after the batch line.
void LogMiningCounts(const MiningSummary& summary) {
  if (summary.objects.written == 0) return;
  spdlog::info("  {} grasps mined ({} positive, {} hard negatives) from {} positives of {} grasps",
               summary.mined,
               summary.mined_positives,
               summary.hard_negatives,
               summary.parent_positives,
               summary.parent_grasps);
  spdlog::info("  positive share: {:.1f} % before, {:.1f} % after mining",
               100.0 * summary.positive_fraction_before(),
               100.0 * summary.positive_fraction_after());
}

}  // namespace

std::array<double, 6> DrawPerturbation(const PerturbationRange& range, Rng& rng) {
  std::array<double, 6> p{};
  for (int i = 0; i < 3; ++i) p[i] = rng.Uniform(-range.translation[i], range.translation[i]);
  for (int i = 0; i < 3; ++i) p[3 + i] = rng.Uniform(-range.rpy[i], range.rpy[i]);
  return p;
}

Eigen::Matrix4d ApplyPerturbation(const Eigen::Matrix4d& T_obj_parent,
                                  const std::array<double, 6>& perturbation) {
  const Eigen::Matrix4d T_parent_child = MakeTransform(
      RpyToRotation(Eigen::Vector3d(perturbation[3], perturbation[4], perturbation[5])),
      Eigen::Vector3d(perturbation[0], perturbation[1], perturbation[2]));
  return T_obj_parent * T_parent_child;
}

double MiningSummary::positive_fraction_before() const {
  return parent_grasps > 0 ? static_cast<double>(parent_positives) / parent_grasps : 0.0;
}

double MiningSummary::positive_fraction_after() const {
  const int64_t all = parent_grasps + mined;
  return all > 0 ? static_cast<double>(parent_positives + mined_positives) / all : 0.0;
}

void MiningOptions::Check() const {
  CheckOption(!objects_dir.empty(), "objects", "a folder with manifest.json");
  CheckOption(!grasps_dir.empty(), "grasps", "a folder of grasp files");
  CheckOption(!output_dir.empty(), "output", "an output folder");
  CheckOption(output_dir != grasps_dir, "output", "a folder other than --grasps");
  CheckOption(IsObjectSplit(split), "split", kObjectSplits);
  CheckOption(threads >= 0, "threads", "0 (all cores) or a positive count");
  CheckOption(chunk_size >= 1, "chunk_size", "a positive count");
  CheckOption(max_parents >= 0, "max_parents", "0 (all positives) or a positive count");
  CheckOption(positive_per_grasp >= 0, "positive_per_grasp", "a count >= 0");
  CheckOption(negative_per_grasp >= 0, "negative_per_grasp", "a count >= 0");
  CheckOption(positive_per_grasp + negative_per_grasp >= 1,
              "positive_per_grasp",
              "at least one perturbation per grasp (positive or negative)");
  CheckRange(PositiveRange(), "positive");
  CheckRange(NegativeRange(), "negative");
  ShardSpec::Parse(shard);
}

void MiningOptions::Register(OptionRegistry* r) {
  r->Add("objects", &objects_dir, "object set folder (manifest.json from gf-datasets)");
  r->Add("grasps", &grasps_dir, "folder of the labelled grasp files <id>.h5 to mine");
  r->Add("output", &output_dir, "folder of the mined grasp files <id>.h5");
  r->Add("gripper", &gripper, "gripper config: a name in configs/grippers/ or a .json path");
  r->Add("seed", &seed, "seed of the perturbations");
  r->Add("shard", &shard, "K/N: this process mines objects K, K+N, ... (default: Slurm array)");
  r->Add("object_ids", &object_ids, "comma-separated object ids (empty: all)");
  r->Add("split",
         &split,
         "only these objects: train, test, validation (gf-train --eval_split's) or empty (all)");
  r->Add("threads", &threads, "worker threads (0: all cores)");
  r->Add("chunk_size", &chunk_size, "perturbations per checkpoint chunk");
  r->Add("progress", &progress, "show a progress bar");
  r->Add("max_parents", &max_parents, "positives perturbed per object, at random (0: all)");
  r->Add("positive_per_grasp", &positive_per_grasp, "positive-mining perturbations per positive");
  r->Add("positive_translation", &positive_translation, "positive mining: ± m per axis");
  r->Add("positive_rotation", &positive_rotation, "positive mining: ± rad per Euler angle");
  r->Add("negative_per_grasp", &negative_per_grasp, "hard-negative perturbations per positive");
  r->Add("negative_translation", &negative_translation, "hard negatives: ± m per axis");
  r->Add("negative_roll", &negative_rpy[0], "hard negatives: ± rad roll");
  r->Add("negative_pitch", &negative_rpy[1], "hard negatives: ± rad pitch");
  r->Add("negative_yaw", &negative_rpy[2], "hard negatives: ± rad yaw");
}

PerturbationRange MiningOptions::PositiveRange() const {
  return {Eigen::Vector3d::Constant(positive_translation),
          Eigen::Vector3d::Constant(positive_rotation)};
}

PerturbationRange MiningOptions::NegativeRange() const {
  return {Eigen::Vector3d::Constant(negative_translation), negative_rpy};
}

MiningSummary RunMining(const MiningOptions& options) {
  options.Check();
  ObjectBatchSpec spec;
  spec.stage = "augment";
  spec.objects_dir = options.objects_dir;
  spec.object_ids = options.object_ids;
  spec.split = options.split;
  spec.shard = ShardSpec::Parse(options.shard);
  spec.output_dir = options.output_dir;
  spec.options_json = OptionsToJson(options);
  const MiningContext context(options);
  const ObjectBatch batch(spec);

  MiningSummary summary;
  spdlog::info(
      "augment: shard {}/{}: {} objects ({} already done), {}+{} perturbations per "
      "positive, {} threads",
      spec.shard.index,
      spec.shard.count,
      batch.selected().size(),
      batch.already_done(),
      options.positive_per_grasp,
      options.negative_per_grasp,
      context.threads);
  ProgressBar progress("augment", CountPerturbations(batch, context), options.progress);
  summary.objects = batch.Run(
      [&](const ObjectRecord& record) { MineObject(record, context, &progress, &summary); },
      &progress);
  summary.seconds = batch.Seconds();
  batch.LogSummary(summary.objects, [&] { LogMiningCounts(summary); });
  return summary;
}

}  // namespace gf
