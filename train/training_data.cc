#include "train/training_data.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/grasp_file.h"
#include "core/manifest.h"
#include "core/observation_file.h"
#include "core/parallel.h"
#include "core/rng.h"

#include <algorithm>
#include <map>
#include <numeric>

namespace gf {

namespace {

constexpr uint64_t kEpochStream = 0x45504f4348ull;  // "EPOCH"
constexpr uint64_t kEvalStream = 0x4556414cull;     // "EVAL"
constexpr uint64_t kLocalStream = 0x4c4f43414cull;  // "LOCAL"

bool IsHardNegative(const GraspSet& set, size_t i) {
  if (!set.reason.empty()) {
    const auto r = static_cast<GraspReason>(set.reason[i]);
    if (r == GraspReason::kLostWhileClosing || r == GraspReason::kLostWhileShaking) return true;
  }
  if (set.source.empty()) return false;
  const auto source = static_cast<GraspSource>(set.source[i]);
  return source == GraspSource::kPerturbed || source == GraspSource::kOnPolicy;
}

// Where a file's grasps come from, and what their parent_index refers to.
enum class GraspOrigin {
  kLabelled,  // the object's grasp file (read first)
  kMined,     // parent_index: a grasp of the object's grasp file
  kOnPolicy,  // parent_index: a grasp of the same file (its Base grasp)
};

// Appends the grasps of `set` to `object`. A mined or on-policy file that names each grasp's parent
// makes local sets of parent and children; without parent_index its grasps join no set.
void AddGrasps(const GraspSet& set,
               GraspOrigin origin,
               const std::string& path,
               TrainingObject* object) {
  const size_t before = object->T_obj_grasp.size();
  const bool with_sets = origin != GraspOrigin::kLabelled && !set.parent_index.empty();
  // Parents of a mined file are the grasp file's; of an on-policy file, its own grasps.
  const size_t offset = origin == GraspOrigin::kOnPolicy ? before : 0;
  const size_t parents = origin == GraspOrigin::kOnPolicy ? set.size() : before;
  if (with_sets) object->local_set.resize(before, -1);
  if (origin == GraspOrigin::kOnPolicy || !object->on_policy.empty())
    object->on_policy.resize(before, 0);
  for (size_t i = 0; i < set.size(); ++i) {
    if (with_sets) {
      const int64_t p = set.parent_index[i];
      if (p < 0 || p >= static_cast<int64_t>(parents)) {
        throw InputError(path +
                         ": field 'grasps/graspflow/parent_index': expected an index below " +
                         std::to_string(parents) + ", got " + std::to_string(p));
      }
      const auto parent = static_cast<int32_t>(offset + static_cast<size_t>(p));
      if (static_cast<size_t>(parent) < object->local_set.size())
        object->local_set[static_cast<size_t>(parent)] = parent;
      object->local_set.push_back(parent);
    } else if (!object->local_set.empty()) {
      object->local_set.push_back(-1);
    }
    if (!object->on_policy.empty()) object->on_policy.push_back(origin == GraspOrigin::kOnPolicy);
    object->T_obj_grasp.push_back(set.T_obj_grasp[i]);
    const bool positive = set.object_in_gripper[i] == 1;
    object->label.push_back(positive ? 1 : 0);
    object->hard.push_back(!positive && IsHardNegative(set, i) ? 1 : 0);
  }
}

template <typename T>
void Shuffle(std::vector<T>* items, Rng& rng) {
  for (size_t i = items->size(); i > 1; --i) {
    const size_t j = static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(i) - 1));
    std::swap((*items)[i - 1], (*items)[j]);
  }
}

}  // namespace

int64_t TrainingData::Count(const std::string& role, int label) const {
  int64_t n = 0;
  for (const TrainingObject& o : objects) {
    if (o.role != role) continue;
    n += std::count(o.label.begin(), o.label.end(), static_cast<uint8_t>(label));
  }
  return n;
}

int TrainingData::ObjectCount(const std::string& role) const {
  return static_cast<int>(std::count_if(
      objects.begin(), objects.end(), [&](const TrainingObject& o) { return o.role == role; }));
}

void DataOptions::Check() const {
  CheckOption(!objects_dir.empty(), "objects", "a folder with manifest.json");
  CheckOption(!grasps_dir.empty(), "grasps", "a folder of grasp files");
  CheckOption(!observations_dir.empty(), "observations", "a folder of observation files");
  CheckOption(
      eval_split == "test" || eval_split == "validation", "eval_split", "test or validation");
  CheckOption(validation_per_category >= 1, "validation_per_category", "at least 1");
}

void DataOptions::Register(OptionRegistry* r) {
  r->Add("objects", &objects_dir, "object set folder (manifest.json with the train/test split)");
  r->Add("grasps", &grasps_dir, "folder of grasp files <id>.h5 (gf-datagen or ACRONYM)");
  r->Add(
      "observations", &observations_dir, "folder of observation files <id>.h5 (rendered clouds)");
  r->Add("mined", &mined_dir, "optional folder of mined grasp files <id>.h5 (train objects only)");
  r->Add("onpolicy",
         &onpolicy_dir,
         "optional folder of on-policy grasp files <id>.h5 (gf-evaluate --training_output), train "
         "objects only");
  r->Add("heldout_mined",
         &heldout_mined_dir,
         "optional folder of grasps mined on the test objects: held-out local-set metrics only");
  r->Add("eval_split",
         &eval_split,
         "held-out objects: test, or validation (train objects held out, for tuning)");
  r->Add("validation_per_category",
         &validation_per_category,
         "train objects per category held out when eval_split is validation");
}

TrainingData LoadTrainingData(const DataOptions& options, std::vector<std::string>* skipped) {
  options.Check();
  const ObjectManifest manifest = ReadManifest(options.objects_dir + "/manifest.json");
  std::map<std::string, std::string> role;
  for (const ObjectRecord& r : manifest.objects) role[r.id] = r.split;
  if (options.eval_split == "validation") {
    for (const std::string& id : ValidationObjectIds(manifest, options.validation_per_category))
      role[id] = "validation";
  }
  TrainingData data;
  int onpolicy_files = 0;
  for (const ObjectRecord& r : manifest.objects) {
    const std::string object_role = role[r.id];
    if (object_role != "train" && object_role != options.eval_split) continue;
    const std::string grasp_path = options.grasps_dir + "/" + r.id + ".h5";
    const std::string cloud_path = options.observations_dir + "/" + r.id + ".h5";
    if (!FileExists(grasp_path)) {
      if (skipped) skipped->push_back(r.id + ": no grasp file " + grasp_path);
      continue;
    }
    if (!FileExists(cloud_path)) {
      if (skipped) skipped->push_back(r.id + ": no observation file " + cloud_path);
      continue;
    }
    TrainingObject object;
    object.id = r.id;
    object.category = r.category;
    object.role = object_role;
    const ObservationSet observations = ReadObservationFile(cloud_path);
    if (observations.clouds.empty() || observations.points_per_cloud() == 0) {
      throw InputError(cloud_path +
                       ": field 'observations': expected at least one non-empty cloud");
    }
    for (const ObservedCloud& c : observations.clouds) object.clouds.push_back(c.points_obj);
    AddGrasps(ReadGraspFile(grasp_path), GraspOrigin::kLabelled, grasp_path, &object);
    // Train objects (validation ones too: they are train objects of the manifest) use the mined
    // folder; test objects only the held-out one, for their metrics.
    const std::string& mined_dir =
        r.split == "train" ? options.mined_dir : options.heldout_mined_dir;
    if (!mined_dir.empty()) {
      const std::string mined_path = mined_dir + "/" + r.id + ".h5";
      if (FileExists(mined_path))
        AddGrasps(ReadGraspFile(mined_path), GraspOrigin::kMined, mined_path, &object);
    }
    if (object_role == "train" && !options.onpolicy_dir.empty()) {
      const std::string path = options.onpolicy_dir + "/" + r.id + ".h5";
      if (FileExists(path)) {
        AddGrasps(ReadGraspFile(path), GraspOrigin::kOnPolicy, path, &object);
        ++onpolicy_files;
      }
    }
    data.objects.push_back(std::move(object));
  }
  // A wrong folder would otherwise train exactly as without it.
  if (!options.onpolicy_dir.empty() && onpolicy_files == 0) {
    throw InputError("onpolicy: no on-policy grasp file <id>.h5 of a train object in '" +
                     options.onpolicy_dir +
                     "' (expected gf-evaluate --split train --training_output)");
  }
  return data;
}

std::vector<SampleRef> PlanEpoch(
    const TrainingData& data, const EpochMix& mix, int64_t max_samples, uint64_t seed, int epoch) {
  const double pair_share = mix.pair_share;
  std::vector<SampleRef> positives, hard, easy, on_policy;
  // Local sets of the train objects with both labels: their positive and negative members.
  std::map<std::pair<int32_t, int32_t>, std::pair<std::vector<int32_t>, std::vector<int32_t>>> sets;
  for (size_t o = 0; o < data.objects.size(); ++o) {
    const TrainingObject& object = data.objects[o];
    if (object.role != "train") continue;
    for (size_t g = 0; g < object.label.size(); ++g) {
      const SampleRef ref{static_cast<int32_t>(o), static_cast<int32_t>(g)};
      if (object.label[g]) {
        positives.push_back(ref);
      } else if (mix.onpolicy_share > 0 && !object.on_policy.empty() && object.on_policy[g]) {
        on_policy.push_back(ref);
      } else {
        (object.hard[g] ? hard : easy).push_back(ref);
      }
      if (pair_share > 0 && !object.local_set.empty() && object.local_set[g] >= 0) {
        auto& members = sets[{ref.object, object.local_set[g]}];
        (object.label[g] ? members.first : members.second).push_back(ref.grasp);
      }
    }
  }
  Rng rng(seed, kEpochStream, static_cast<uint64_t>(epoch));
  std::vector<std::pair<int32_t, const std::pair<std::vector<int32_t>, std::vector<int32_t>>*>>
      mixed;
  for (const auto& [key, members] : sets)
    if (!members.first.empty() && !members.second.empty()) mixed.push_back({key.first, &members});
  // Units of the plan: a ranking pair (two adjacent samples) or a single sample. A pair stands for
  // a positive and a negative, so the epoch keeps 2 × positives samples, half of them positive; the
  // single negatives left keep the hard share.
  const int64_t count = static_cast<int64_t>(positives.size());
  const int64_t pairs =
      mixed.empty() ? 0 : std::min<int64_t>(std::llround(pair_share * count), count);
  std::vector<std::pair<SampleRef, SampleRef>> units;
  const SampleRef kSingle{-1, -1};
  for (int64_t k = 0; k < pairs; ++k) {
    const auto& [object, members] =
        mixed[static_cast<size_t>(rng.UniformInt(0, int64_t(mixed.size()) - 1))];
    const auto pick = [&](const std::vector<int32_t>& from) {
      return from[static_cast<size_t>(rng.UniformInt(0, int64_t(from.size()) - 1))];
    };
    const int32_t positive = pick(members->first);
    const int32_t negative = pick(members->second);
    units.push_back({SampleRef{object, positive, 1}, SampleRef{object, negative}});
  }
  // Single positives: all of them without pairs; with pairs, a draw without repeats.
  std::vector<SampleRef> single_positives = positives;
  if (pairs > 0) {
    Shuffle(&single_positives, rng);
    single_positives.resize(static_cast<size_t>(count - pairs));
  }
  for (const SampleRef& p : single_positives) units.push_back({p, kSingle});
  const int64_t negatives = count - pairs;
  const int64_t from_onpolicy =
      on_policy.empty() ? 0 : std::llround(mix.onpolicy_share * negatives);
  const int64_t rest = negatives - from_onpolicy;
  int64_t from_hard = hard.empty() ? 0 : std::llround(mix.hard_share * rest);
  if (easy.empty()) from_hard = hard.empty() ? 0 : rest;
  for (int64_t i = 0; i < negatives; ++i) {
    const std::vector<SampleRef>& pool = i < from_onpolicy               ? on_policy
                                         : i < from_onpolicy + from_hard ? hard
                                                                         : easy;
    if (pool.empty()) break;
    units.push_back(
        {pool[static_cast<size_t>(rng.UniformInt(0, int64_t(pool.size()) - 1))], kSingle});
  }
  Shuffle(&units, rng);
  std::vector<SampleRef> plan;
  plan.reserve(units.size() * 2);
  for (const auto& [first, second] : units) {
    plan.push_back(first);
    if (first.pair_next) plan.push_back(second);
  }
  if (max_samples > 0 && static_cast<int64_t>(plan.size()) > max_samples) plan.resize(max_samples);
  if (!plan.empty()) plan.back().pair_next = 0;
  return plan;
}

std::vector<SampleRef> PlanEvaluation(const TrainingData& data,
                                      const std::string& role,
                                      int64_t max_grasps,
                                      uint64_t seed) {
  std::vector<SampleRef> by_label[2];
  for (size_t o = 0; o < data.objects.size(); ++o) {
    const TrainingObject& object = data.objects[o];
    if (object.role != role) continue;
    for (size_t g = 0; g < object.label.size(); ++g) {
      if (object.IsMined(g)) continue;
      by_label[object.label[g]].push_back({static_cast<int32_t>(o), static_cast<int32_t>(g)});
    }
  }
  std::vector<SampleRef> plan;
  const bool cap = max_grasps > 0 && int64_t(by_label[0].size() + by_label[1].size()) > max_grasps;
  for (int label = 0; label < 2; ++label) {
    std::vector<SampleRef>& refs = by_label[label];
    if (cap && int64_t(refs.size()) > max_grasps / 2) {
      Rng rng(seed, kEvalStream, static_cast<uint64_t>(label));
      Shuffle(&refs, rng);
      refs.resize(static_cast<size_t>(max_grasps / 2));
    }
    plan.insert(plan.end(), refs.begin(), refs.end());
  }
  std::sort(plan.begin(), plan.end(), [](const SampleRef& a, const SampleRef& b) {
    return a.object != b.object ? a.object < b.object : a.grasp < b.grasp;
  });
  return plan;
}

LocalSetPlan PlanLocalSets(const TrainingData& data,
                           const std::string& role,
                           int max_sets,
                           uint64_t seed) {
  // Members of each set, keyed by (object, parent) in order.
  std::map<std::pair<int32_t, int32_t>, std::vector<int32_t>> members;
  for (size_t o = 0; o < data.objects.size(); ++o) {
    const TrainingObject& object = data.objects[o];
    if (object.role != role) continue;
    for (size_t g = 0; g < object.local_set.size(); ++g) {
      if (object.local_set[g] < 0) continue;
      members[{static_cast<int32_t>(o), object.local_set[g]}].push_back(static_cast<int32_t>(g));
    }
  }
  std::vector<std::pair<int32_t, const std::vector<int32_t>*>> sets;
  for (const auto& [key, grasps] : members) {
    const TrainingObject& object = data.objects[static_cast<size_t>(key.first)];
    int positives = 0;
    for (const int32_t g : grasps) positives += object.label[static_cast<size_t>(g)];
    if (positives == 0 || positives == static_cast<int>(grasps.size())) continue;
    sets.push_back({key.first, &grasps});
  }
  if (max_sets > 0 && static_cast<int>(sets.size()) > max_sets) {
    Rng rng(seed, kLocalStream, 0);
    Shuffle(&sets, rng);
    sets.resize(static_cast<size_t>(max_sets));
  }
  LocalSetPlan plan;
  for (const auto& [object, grasps] : sets) {
    for (const int32_t g : *grasps) {
      plan.refs.push_back({object, g});
      plan.set.push_back(plan.set_count);
    }
    ++plan.set_count;
  }
  return plan;
}

std::vector<Eigen::Vector3f> ResampleCloud(const std::vector<Eigen::Vector3f>& cloud,
                                           int count,
                                           Rng& rng) {
  const int n = static_cast<int>(cloud.size());
  std::vector<int> order(static_cast<size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  std::vector<Eigen::Vector3f> out;
  out.reserve(static_cast<size_t>(count));
  // Partial Fisher–Yates: the first min(n, count) positions become a uniform random subset.
  const int distinct = std::min(n, count);
  for (int i = 0; i < distinct; ++i) {
    const int j = static_cast<int>(rng.UniformInt(i, n - 1));
    std::swap(order[i], order[j]);
    out.push_back(cloud[static_cast<size_t>(order[i])]);
  }
  while (static_cast<int>(out.size()) < count)
    out.push_back(cloud[static_cast<size_t>(rng.UniformInt(0, n - 1))]);
  return out;
}

void AddJitter(double sigma, Rng& rng, std::vector<Eigen::Vector3f>* cloud) {
  if (sigma <= 0) return;
  const double clip = 3.0 * sigma;
  for (Eigen::Vector3f& p : *cloud)
    for (int k = 0; k < 3; ++k)
      p[k] += static_cast<float>(std::clamp(rng.Normal(0.0, sigma), -clip, clip));
}

Eigen::Vector3d CentredNetworkCloud(const std::vector<Eigen::Vector3f>& cloud_F,
                                    int count,
                                    float* xyz) {
  // The key of the stability evaluator's resampling ("STABI"), which the VAE shares.
  constexpr uint64_t kResampleSeed = 0x5354414249ull;
  Rng rng(kResampleSeed, 0, cloud_F.size());
  const std::vector<Eigen::Vector3f> cloud =
      static_cast<int>(cloud_F.size()) == count ? cloud_F : ResampleCloud(cloud_F, count, rng);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3f& p : cloud) mean += p.cast<double>();
  mean /= count;
  for (int i = 0; i < count; ++i)
    for (int k = 0; k < 3; ++k) xyz[3 * i + k] = static_cast<float>(cloud[i][k] - mean[k]);
  return mean;
}

Eigen::Matrix4d WriteNetworkInput(const std::vector<Eigen::Vector3f>& cloud,
                                  const Eigen::Matrix4d& T_F_grasp,
                                  const std::vector<Eigen::Vector3d>& control_points,
                                  bool grasp_frame,
                                  float* xyz,
                                  float* features) {
  Eigen::Matrix4d T_net_F = Eigen::Matrix4d::Identity();
  if (grasp_frame) {
    T_net_F = T_F_grasp.inverse();
  } else {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3f& p : cloud) mean += p.cast<double>();
    mean /= static_cast<double>(std::max<size_t>(cloud.size(), 1));
    T_net_F.topRightCorner<3, 1>() = -mean;
  }
  const Eigen::Matrix3d R = T_net_F.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = T_net_F.topRightCorner<3, 1>();
  const Eigen::Vector3f t_f = t.cast<float>();
  size_t k = 0;
  for (const Eigen::Vector3f& p : cloud) {
    // The object frame's shift in float, as the evaluator's CentredNetworkCloud does it.
    const Eigen::Vector3f q =
        grasp_frame ? (R * p.cast<double>() + t).cast<float>().eval() : (p + t_f).eval();
    for (int c = 0; c < 3; ++c) xyz[3 * k + c] = q[c];
    features[k++] = 1.0f;
  }
  // In the grasp frame exactly the identity (T_F_grasp⁻¹ · T_F_grasp would carry rounding).
  Eigen::Matrix4d T_net_grasp = Eigen::Matrix4d::Identity();
  if (!grasp_frame) T_net_grasp = T_net_F * T_F_grasp;
  const Eigen::Matrix3d Rg = T_net_grasp.topLeftCorner<3, 3>();
  const Eigen::Vector3d tg = T_net_grasp.topRightCorner<3, 1>();
  for (const Eigen::Vector3d& c : control_points) {
    const Eigen::Vector3d q = Rg * c + tg;
    for (int d = 0; d < 3; ++d) xyz[3 * k + d] = static_cast<float>(q[d]);
    features[k++] = 0.0f;
  }
  return T_net_grasp;
}

void BuildSamples(const TrainingData& data,
                  const SampleRef* refs,
                  int count,
                  const SampleOptions& options,
                  uint64_t seed,
                  uint64_t stream,
                  uint64_t first_index,
                  int threads,
                  SampleBatch* batch) {
  const int points = options.cloud_points + static_cast<int>(options.control_points.size());
  batch->batch = count;
  batch->points = points;
  batch->xyz.resize(static_cast<size_t>(count) * points * 3);
  batch->features.resize(static_cast<size_t>(count) * points);
  batch->label.resize(static_cast<size_t>(count));
  batch->rotation.resize(static_cast<size_t>(count) * 9);
  batch->translation.resize(static_cast<size_t>(count) * 3);
  ParallelFor(static_cast<size_t>(count), threads, [&](size_t i, int) {
    const TrainingObject& object = data.objects[static_cast<size_t>(refs[i].object)];
    const size_t g = static_cast<size_t>(refs[i].grasp);
    const bool second_of_pair = i > 0 && refs[i - 1].pair_next;
    Rng rng(seed, stream, first_index + i - (second_of_pair ? 1 : 0));
    const auto& source = object.clouds[static_cast<size_t>(
        rng.UniformInt(0, static_cast<int64_t>(object.clouds.size()) - 1))];
    std::vector<Eigen::Vector3f> cloud = ResampleCloud(source, options.cloud_points, rng);
    std::vector<Eigen::Matrix4d> T = {object.T_obj_grasp[g]};
    const Eigen::Matrix4d T_aug = DrawRigidAugmentation(options.augmentation, rng);
    if (options.augmentation.enabled) ApplyRigidAugmentation(T_aug, &cloud, &T);
    AddJitter(options.jitter, rng, &cloud);
    const Eigen::Matrix4d T_net_grasp = WriteNetworkInput(cloud,
                                                          T[0],
                                                          options.control_points,
                                                          options.grasp_frame,
                                                          batch->xyz.data() + i * points * 3,
                                                          batch->features.data() + i * points);
    batch->label[i] = object.label[g] ? 1.0f : 0.0f;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c)
        batch->rotation[i * 9 + 3 * r + c] = static_cast<float>(T_net_grasp(r, c));
      batch->translation[i * 3 + r] = static_cast<float>(T_net_grasp(r, 3));
    }
  });
}

}  // namespace gf
