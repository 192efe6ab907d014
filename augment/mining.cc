#include "augment/mining.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/grasp_file.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "core/rng.h"
#include "core/transform.h"
#include "datagen/checkpointed_chunks.h"
#include "datagen/grasp_labeler.h"
#include "datasets/manifest.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <filesystem>

namespace gf {
namespace fs = std::filesystem;
namespace {

constexpr const char* kProducer = "gf-augment 0.1.0";

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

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
      range.rpy.allFinite() && (range.rpy.array() >= 0).all() && (range.rpy.array() <= M_PI).all(),
      name + "_rotation",
      "angles in [0, pi] radians");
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
  CheckOption(
      split.empty() || split == "train" || split == "test", "split", "\"\", \"train\" or \"test\"");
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
  r->Add("split", &split, "only train or test objects (empty: both)");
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
  const auto start = std::chrono::steady_clock::now();
  const ShardSpec shard = ShardSpec::Parse(options.shard);
  const GripperModel gripper = LoadGripper(ResolveGripperPath(options.gripper));
  const ObjectManifest manifest = ReadManifest(options.objects_dir + "/manifest.json");
  const std::vector<const ObjectRecord*> mine =
      SelectObjects(manifest, options.object_ids, options.split, shard, options.objects_dir);
  CreateDirectories(options.output_dir);
  WriteFileAtomically(options.output_dir + "/augment_options.json", OptionsToJson(options));
  MiningOptions portable = options;
  portable.objects_dir = portable.grasps_dir = portable.output_dir = portable.shard = "";
  portable.threads = 0;
  portable.progress = true;
  const std::string options_json = OptionsToJson(portable);
  const int per_parent = options.positive_per_grasp + options.negative_per_grasp;
  const int threads = ResolveThreadCount(options.threads);
  const PerturbationRange positive_range = options.PositiveRange();
  const PerturbationRange negative_range = options.NegativeRange();

  MiningSummary summary;
  const std::vector<const ObjectRecord*> todo =
      ObjectsWithoutOutput(mine, options.output_dir, &summary.objects.already_done);
  spdlog::info(
      "augment: shard {}/{}: {} objects ({} already done), {}+{} perturbations per "
      "positive, {} threads",
      shard.index,
      shard.count,
      mine.size(),
      summary.objects.already_done,
      options.positive_per_grasp,
      options.negative_per_grasp,
      threads);
  // The progress total needs every object's positive count; grasp files read fast.
  size_t total_items = 0;
  for (const ObjectRecord* r : todo) {
    try {
      const GraspSet parent = ReadGraspFile(options.grasps_dir + "/" + r->id + ".h5");
      total_items += ChooseParents(parent, options, r->id).size() * per_parent;
    } catch (const std::exception&) {
      // Reported with its reason when the object's turn comes.
    }
  }
  ProgressBar progress("augment", total_items, options.progress);
  for (const ObjectRecord* record : todo) {
    const std::string id = record->id;
    try {
      const std::string parent_path = options.grasps_dir + "/" + id + ".h5";
      if (!FileExists(parent_path)) throw InputError(parent_path + ": no grasp file to mine");
      const GraspSet parent = ReadGraspFile(parent_path);
      const std::vector<int64_t> parents = ChooseParents(parent, options, id);
      ObjectLabelerOptions labeler_options = ParentLabelerOptions(parent, parent_path);
      labeler_options.threads = threads;
      // Reuse the hulls datagen computed for this object (the cache checks that they match).
      labeler_options.hull_cache_dir = options.output_dir + "/.cache";
      const std::string datagen_hulls = options.grasps_dir + "/.cache/" + id + ".hulls";
      const std::string our_hulls = labeler_options.hull_cache_dir + "/" + id + ".hulls";
      if (FileExists(datagen_hulls) && !FileExists(our_hulls)) {
        CreateDirectories(labeler_options.hull_cache_dir);
        fs::copy_file(datagen_hulls, our_hulls);
      }
      ObjectLabeler labeler(*record, options.objects_dir, gripper, labeler_options);
      GraspSet header = labeler.Header();
      header.options_json = options_json;
      header.seed = options.seed;
      header.producer = kProducer;
      const int64_t total = static_cast<int64_t>(parents.size()) * per_parent;
      const uint64_t stream = HashString(id + "/mining");
      const auto label = [&](int64_t begin, int64_t end) {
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
          // Keyed by the parent's index in its file and j, so choosing other parents or chunks
          // never changes a perturbation.
          Rng rng(options.seed, stream, static_cast<uint64_t>(p) * per_parent + j);
          perturbations[k] = DrawPerturbation(kind[k] == 0 ? positive_range : negative_range, rng);
          poses[k] = ApplyPerturbation(parent.T_obj_grasp[p], perturbations[k]);
          parent_index[k] = p;
        }
        GraspSet chunk = labeler.Label(poses, &progress);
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
      };
      const GraspSet mined = LabelInCheckpointedChunks(options.output_dir + "/" + id + ".h5",
                                                       options.output_dir + "/.parts/" + id,
                                                       total,
                                                       options.chunk_size,
                                                       header,
                                                       label,
                                                       &progress);
      ++summary.objects.written;
      summary.parent_grasps += static_cast<int64_t>(parent.size());
      for (int label_value : parent.object_in_gripper) summary.parent_positives += label_value;
      summary.mined += static_cast<int64_t>(mined.size());
      for (size_t i = 0; i < mined.size(); ++i) {
        summary.mined_positives += mined.object_in_gripper[i];
        summary.hard_negatives += mined.mining[i] == 1 && mined.object_in_gripper[i] == 0;
      }
    } catch (const std::exception& e) {
      summary.objects.failed.emplace_back(id, e.what());
    }
  }
  progress.Finish();
  summary.seconds = SecondsSince(start);
  LogObjectBatch("augment", summary.objects, summary.seconds);
  if (summary.objects.written > 0) {
    spdlog::info(
        "  {} grasps mined ({} positive, {} hard negatives) from {} positives of {} grasps",
        summary.mined,
        summary.mined_positives,
        summary.hard_negatives,
        summary.parent_positives,
        summary.parent_grasps);
    spdlog::info("  positive share: {:.1f} % before, {:.1f} % after mining",
                 100.0 * summary.positive_fraction_before(),
                 100.0 * summary.positive_fraction_after());
  }
  LogObjectFailures(summary.objects);
  return summary;
}

}  // namespace gf
