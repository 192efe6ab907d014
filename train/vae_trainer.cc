#include "train/vae_trainer.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/gripper.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "core/rng.h"
#include "train/compute_threads.h"
#include "train/fused_ops.h"
#include "train/grasp_vae.h"
#include "train/model_file.h"

#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace gf {

namespace {

constexpr uint64_t kPlanStream = 0x5641455041ull;     // "VAEPA", + epoch
constexpr uint64_t kSampleStream = 0x5641455341ull;   // "VAESA", + epoch
constexpr uint64_t kNoiseStream = 0x5641454e4full;    // "VAENO", + epoch
constexpr uint64_t kHeldoutStream = 0x564145484cull;  // "VAEHL"
constexpr uint64_t kPriorStream = 0x5641455052ull;    // "VAEPR", + object

std::vector<SampleRef> Positives(const TrainingData& data, const std::string& role) {
  std::vector<SampleRef> refs;
  for (size_t o = 0; o < data.objects.size(); ++o) {
    const TrainingObject& object = data.objects[o];
    if (object.role != role) continue;
    for (size_t g = 0; g < object.label.size(); ++g)
      if (object.label[g] == 1) refs.push_back({int32_t(o), int32_t(g)});
  }
  return refs;
}

template <typename T>
void Shuffle(std::vector<T>* items, Rng& rng) {
  for (size_t i = items->size(); i > 1; --i)
    std::swap((*items)[i - 1], (*items)[rng.UniformInt(0, static_cast<int64_t>(i) - 1)]);
}

// Grasps of one object that share one drawn cloud (observation, subset, augmentation, jitter).
struct CloudGroup {
  int32_t object = 0;
  std::vector<int32_t> grasps;
};

// `refs` (in their order) cut into groups of up to `per_cloud` grasps of the same object.
std::vector<CloudGroup> GroupByObject(const std::vector<SampleRef>& refs, int per_cloud) {
  std::vector<CloudGroup> groups;
  std::vector<int> open;  // per object: its group being filled, or -1
  for (const SampleRef& r : refs) {
    if (static_cast<size_t>(r.object) >= open.size()) open.resize(r.object + 1, -1);
    int& g = open[r.object];
    if (g < 0 || static_cast<int>(groups[g].grasps.size()) >= per_cloud) {
      g = static_cast<int>(groups.size());
      groups.push_back({r.object, {}});
    }
    groups[g].grasps.push_back(r.grasp);
  }
  return groups;
}

// The network input of `count` groups: their clouds [count, N, 3] (mean-centred) with grouping,
// and per grasp its cloud's row, its control points and its target, in the centred frame.
struct GroupBatch {
  std::vector<float> clouds, controls, rotation, translation;
  std::vector<int64_t> cloud_of;
};

struct GroupTensors {
  torch::Tensor clouds, cloud_of, controls, rotation, translation;
  Grouping grouping;
};

// Group i uses Rng(seed, stream, first_index + i), so a batch never depends on the threads.
GroupTensors BuildGroups(const TrainingData& data,
                         const CloudGroup* groups,
                         int count,
                         const SampleOptions& options,
                         const NetworkOptions& network,
                         uint64_t seed,
                         uint64_t stream,
                         uint64_t first_index,
                         int threads,
                         GroupBatch* b) {
  const int n = options.cloud_points;
  const int c = static_cast<int>(options.control_points.size());
  std::vector<size_t> first_grasp(count + 1, 0);
  for (int i = 0; i < count; ++i) first_grasp[i + 1] = first_grasp[i] + groups[i].grasps.size();
  const size_t grasps = first_grasp[count];
  b->clouds.resize(size_t(count) * n * 3);
  b->controls.resize(grasps * c * 3);
  b->rotation.resize(grasps * 9);
  b->translation.resize(grasps * 3);
  b->cloud_of.resize(grasps);
  ParallelFor(static_cast<size_t>(count), threads, [&](size_t i, int) {
    const CloudGroup& group = groups[i];
    const TrainingObject& object = data.objects[group.object];
    Rng rng(seed, stream, first_index + i);
    const auto& source = object.clouds[static_cast<size_t>(
        rng.UniformInt(0, static_cast<int64_t>(object.clouds.size()) - 1))];
    std::vector<Eigen::Vector3f> cloud = ResampleCloud(source, n, rng);
    std::vector<Eigen::Matrix4d> T;
    for (int32_t g : group.grasps) T.push_back(object.T_obj_grasp[g]);
    const Eigen::Matrix4d T_aug = DrawRigidAugmentation(options.augmentation, rng);
    if (options.augmentation.enabled) ApplyRigidAugmentation(T_aug, &cloud, &T);
    AddJitter(options.jitter, rng, &cloud);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3f& p : cloud) mean += p.cast<double>();
    mean /= n;
    float* xyz = b->clouds.data() + i * n * 3;
    for (int p = 0; p < n; ++p)
      for (int k = 0; k < 3; ++k) xyz[3 * p + k] = static_cast<float>(cloud[p][k] - mean[k]);
    for (size_t j = 0; j < T.size(); ++j) {
      const size_t g = first_grasp[i] + j;
      b->cloud_of[g] = static_cast<int64_t>(i);
      const Eigen::Matrix3d R = T[j].topLeftCorner<3, 3>();
      const Eigen::Vector3d t = T[j].topRightCorner<3, 1>() - mean;
      for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) b->rotation[g * 9 + 3 * r + k] = static_cast<float>(R(r, k));
        b->translation[g * 3 + r] = static_cast<float>(t[r]);
      }
      for (int q = 0; q < c; ++q) {
        const Eigen::Vector3d p = R * options.control_points[q] + t;
        for (int k = 0; k < 3; ++k) b->controls[(g * c + q) * 3 + k] = static_cast<float>(p[k]);
      }
    }
  });
  const auto f32 = torch::TensorOptions().dtype(torch::kFloat32);
  const int64_t G = static_cast<int64_t>(grasps);
  GroupTensors t;
  // Copies: autograd keeps some of these for the backward pass, after `b` is gone.
  t.clouds = torch::from_blob(b->clouds.data(), {count, n, 3}, f32).clone();
  t.cloud_of = torch::from_blob(b->cloud_of.data(), {G}, torch::kInt64).clone();
  t.controls = torch::from_blob(b->controls.data(), {G, c, 3}, f32).clone();
  t.rotation = torch::from_blob(b->rotation.data(), {G, 3, 3}, f32).clone();
  t.translation = torch::from_blob(b->translation.data(), {G, 3}, f32).clone();
  t.grouping = ComputeGrouping(t.clouds.data_ptr<float>(), count, n, network, threads);
  return t;
}

// Standard normal draws, row i from Rng(seed, stream, first + i).
torch::Tensor Noise(int64_t count, int latent, uint64_t seed, uint64_t stream, uint64_t first) {
  torch::Tensor e = torch::empty({count, latent}, torch::kFloat32);
  float* d = e.data_ptr<float>();
  for (int64_t i = 0; i < count; ++i) {
    Rng rng(seed, stream, first + static_cast<uint64_t>(i));
    for (int k = 0; k < latent; ++k) d[i * latent + k] = static_cast<float>(rng.Normal());
  }
  return e;
}

struct Run {
  const TrainingData& data;
  const TrainOptions& options;
  SampleOptions sample_options;
  torch::Tensor control;  // [C, 3] float, grasp frame
  int threads = 1;
};

// The training draws: the network's cloud size, jitter and augmentation, the gripper's points.
SampleOptions TrainingSamples(const TrainOptions& options, const GripperModel& gripper) {
  SampleOptions s;
  s.cloud_points = options.network.cloud_points;
  s.jitter = options.jitter;
  s.augmentation = options.augmentation;
  s.control_points = gripper.control_points;
  return s;
}

torch::Tensor ControlPoints(const GripperModel& gripper) {
  torch::Tensor c = torch::empty({int64_t(gripper.control_points.size()), 3}, torch::kFloat32);
  for (size_t i = 0; i < gripper.control_points.size(); ++i)
    for (int k = 0; k < 3; ++k) c[i][k] = static_cast<float>(gripper.control_points[i][k]);
  return c;
}

double Beta(const VaeOptions& vae, double epochs_done) {
  if (vae.kl_anneal_epochs <= 0) return vae.kl_weight;
  return vae.kl_weight * std::min(1.0, epochs_done / vae.kl_anneal_epochs);
}

// Losses of one pass over `count` groups from `first` (z = μ + σ·ε with ε keyed per grasp).
struct PassLosses {
  torch::Tensor recon, kl;  // per grasp
};
PassLosses Pass(const Run& run,
                GraspVaeNet& net,
                const std::vector<CloudGroup>& groups,
                size_t first,
                size_t count,
                const SampleOptions& sample_options,
                uint64_t stream,
                const std::vector<FoldedLinear>* folded,
                bool sample_z,
                uint64_t noise_stream) {
  GroupBatch storage;
  GroupTensors t = BuildGroups(run.data,
                               groups.data() + first,
                               static_cast<int>(count),
                               sample_options,
                               run.options.network,
                               run.options.seed,
                               stream,
                               first,
                               run.threads,
                               &storage);
  const torch::Tensor h =
      net->EmbedClouds(t.clouds, t.grouping, folded).index_select(0, t.cloud_of);
  const VaeCode code = net->Encode(h, t.controls);
  torch::Tensor z = code.mu;
  if (sample_z) {
    // Noise keyed by the grasp's place in the epoch: group index · 4096 + position in the group.
    std::vector<float> eps(storage.cloud_of.size() * run.options.vae.latent);
    size_t g = 0;
    for (size_t i = 0; i < count; ++i) {
      for (size_t j = 0; j < groups[first + i].grasps.size(); ++j, ++g) {
        Rng rng(run.options.seed, noise_stream, (first + i) * 4096 + j);
        for (int k = 0; k < run.options.vae.latent; ++k)
          eps[g * run.options.vae.latent + k] = static_cast<float>(rng.Normal());
      }
    }
    const torch::Tensor e =
        torch::from_blob(eps.data(), {int64_t(g), run.options.vae.latent}, torch::kFloat32).clone();
    z = code.mu + torch::exp(0.5 * code.log_var) * e;
  }
  const VaeGrasp grasp = net->Decode(h, z);
  return {ControlPointError(grasp, t.rotation, t.translation, run.control), KlDivergence(code)};
}

void TrainOnPlan(const Run& run,
                 GraspVaeNet& net,
                 torch::optim::Adam& optimizer,
                 const std::vector<CloudGroup>& plan,
                 int epoch,
                 VaeEpochMetrics* m) {
  const TrainOptions& options = run.options;
  net->train();
  const auto start = std::chrono::steady_clock::now();
  ProgressBar bar(
      "epoch " + std::to_string(m->epoch) + "/" + std::to_string(options.epochs) + " clouds",
      plan.size(),
      options.progress);
  double recon_sum = 0, kl_sum = 0, loss_sum = 0;
  int64_t samples = 0;
  const size_t total = plan.size();
  for (size_t begin = 0; begin < total; begin += options.batch_size) {
    const size_t batch_count = std::min<size_t>(options.batch_size, total - begin);
    if (batch_count < 2) break;
    size_t batch_grasps = 0;
    for (size_t i = begin; i < begin + batch_count; ++i) batch_grasps += plan[i].grasps.size();
    m->beta = Beta(options.vae, epoch + double(begin) / double(total));
    optimizer.zero_grad();
    const std::vector<size_t> cuts = MicroBatchCuts(batch_count, options.micro_batch);
    for (size_t k = 0; k + 1 < cuts.size(); ++k) {
      const size_t first = begin + cuts[k], count = cuts[k + 1] - cuts[k];
      const PassLosses l = Pass(run,
                                net,
                                plan,
                                first,
                                count,
                                run.sample_options,
                                kSampleStream + static_cast<uint64_t>(epoch),
                                nullptr,
                                true,
                                kNoiseStream + static_cast<uint64_t>(epoch));
      const double grasps = static_cast<double>(l.recon.size(0));
      const torch::Tensor recon = l.recon.sum(), kl = l.kl.sum();
      const torch::Tensor loss = recon + m->beta * kl;
      (loss / double(batch_grasps)).backward();
      recon_sum += recon.item<double>();
      kl_sum += kl.item<double>();
      loss_sum += loss.item<double>();
      samples += static_cast<int64_t>(grasps);
      bar.Advance(count);
    }
    optimizer.step();
  }
  bar.Finish();
  m->samples = samples;
  m->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  m->samples_per_second = m->seconds > 0 ? samples / m->seconds : 0.0;
  const double n = std::max<double>(1.0, samples);
  m->reconstruction = recon_sum / n;
  m->kl = kl_sum / n;
  m->loss = loss_sum / n;
}

// Held-out reconstruction (z = μ) and KL of the held-out positives, folded batch-norm.
void EvaluateReconstruction(const Run& run,
                            GraspVaeNet& net,
                            const std::vector<FoldedLinear>& folded,
                            const std::vector<CloudGroup>& heldout,
                            VaeEpochMetrics* m) {
  torch::NoGradGuard no_grad;
  net->eval();
  SampleOptions plain = run.sample_options;
  plain.jitter = 0.0;
  plain.augmentation.enabled = false;
  double recon = 0, kl = 0;
  int64_t grasps = 0;
  const int micro = std::max(1, run.options.micro_batch);
  for (size_t first = 0; first < heldout.size(); first += micro) {
    const size_t count = std::min<size_t>(micro, heldout.size() - first);
    const PassLosses l =
        Pass(run, net, heldout, first, count, plain, kHeldoutStream, &folded, false, 0);
    recon += l.recon.sum().item<double>();
    kl += l.kl.sum().item<double>();
    grasps += l.recon.size(0);
  }
  const double n = std::max<double>(1.0, grasps);
  m->heldout_reconstruction = recon / n;
  m->heldout_kl = kl / n;
  m->heldout_grasps = grasps;
}

// Precision and coverage of prior samples on the first cloud of every held-out object with
// positives (pooled over objects: samples and positives counted together).
void EvaluatePrior(const Run& run,
                   GraspVaeNet& net,
                   const std::vector<FoldedLinear>& folded,
                   VaeEpochMetrics* m) {
  const VaeOptions& vae = run.options.vae;
  double precise = 0, samples = 0, covered = 0, positives = 0;
  for (size_t o = 0; o < run.data.objects.size(); ++o) {
    const TrainingObject& object = run.data.objects[o];
    if (object.role != run.options.data.eval_split || object.clouds.empty()) continue;
    std::vector<Eigen::Matrix4d> reference;
    for (size_t g = 0; g < object.label.size(); ++g)
      if (object.label[g] == 1) reference.push_back(object.T_obj_grasp[g]);
    if (reference.empty()) continue;
    const torch::Tensor z =
        Noise(vae.eval_samples, vae.latent, run.options.seed, kPriorStream + o, 0);
    const std::vector<float> codes(z.data_ptr<float>(), z.data_ptr<float>() + z.numel());
    const std::vector<Eigen::Matrix4d> drawn =
        DecodeGraspsOnCloud(net, folded, object.clouds[0], codes);
    const SampleMatch match = MatchGrasps(drawn, reference, vae.match_translation, vae.match_angle);
    precise += match.precision * drawn.size();
    samples += drawn.size();
    covered += match.coverage * reference.size();
    positives += reference.size();
  }
  m->precision = samples > 0 ? precise / samples : 0.0;
  m->coverage = positives > 0 ? covered / positives : 0.0;
}

void LogEpoch(const VaeEpochMetrics& m, int epochs) {
  spdlog::info(
      "epoch {}/{}  lr {:.2e}  beta {:.4f}  loss {:.4f} (recon {:.4f} m, KL {:.3f})  |  held-out "
      "recon {:.4f} m, KL {:.3f}, prior samples: precision {:.3f}, coverage {:.3f}  {:.0f} "
      "grasps/s",
      m.epoch,
      epochs,
      m.lr,
      m.beta,
      m.loss,
      m.reconstruction,
      m.kl,
      m.heldout_reconstruction,
      m.heldout_kl,
      m.precision,
      m.coverage,
      m.samples_per_second);
}

// The files derived from the last epoch's state: model.pt, metrics.csv and curve.png.
void WriteVaeRunOutputs(const TrainOptions& options,
                        const std::string& model_path,
                        const std::string& options_json,
                        const GripperModel& gripper,
                        GraspVaeNet& net,
                        const std::vector<VaeEpochMetrics>& history) {
  WriteVaeModelFile(model_path, net, options_json, gripper.name, gripper.control_points);
  WriteVaeMetricsCsv(options.output_dir + "/metrics.csv", history);
  WriteVaeLearningCurve(options.output_dir + "/curve.png", history);
}

}  // namespace

void VaeOptions::Check() const {
  CheckOption(latent >= 1 && latent <= 64, "vae_latent", "an integer in [1, 64]");
  CheckOption(grasps_per_cloud >= 1 && grasps_per_cloud <= 4096,
              "vae_grasps_per_cloud",
              "an integer in [1, 4096]");
  CheckOption(kl_weight >= 0 && kl_weight < 10, "vae_kl_weight", "a weight in [0, 10)");
  CheckOption(kl_anneal_epochs >= 0, "vae_kl_anneal_epochs", "≥ 0 epochs (0: no annealing)");
  CheckOption(
      eval_samples >= 1 && eval_samples <= 100000, "vae_eval_samples", "an integer in [1, 100000]");
  CheckOption(match_translation > 0 && match_translation < 1,
              "vae_match_translation",
              "a distance in (0, 1) m");
  CheckOption(match_angle > 0 && match_angle < 3.15, "vae_match_angle", "an angle in (0, π] rad");
}

void VaeOptions::Register(OptionRegistry* r) {
  r->Add("vae_latent", &latent, "VAE: dimension of the latent code");
  r->Add("vae_grasps_per_cloud",
         &grasps_per_cloud,
         "VAE: grasps of an object per drawn cloud (batch_size and micro_batch count clouds)");
  r->Add("vae_kl_weight", &kl_weight, "VAE: weight of the KL term after annealing");
  r->Add(
      "vae_kl_anneal_epochs", &kl_anneal_epochs, "VAE: epochs over which the KL weight ramps up");
  r->Add("vae_eval_samples", &eval_samples, "VAE: prior samples per held-out object per epoch");
  r->Add("vae_match_translation",
         &match_translation,
         "VAE: precision/coverage translation threshold, m");
  r->Add("vae_match_angle", &match_angle, "VAE: precision/coverage rotation threshold, rad");
}

SampleMatch MatchGrasps(const std::vector<Eigen::Matrix4d>& samples,
                        const std::vector<Eigen::Matrix4d>& reference,
                        double translation,
                        double angle) {
  SampleMatch match;
  if (samples.empty() || reference.empty()) return match;
  // Rotation angle θ between R_a and R_b: tr(R_aᵀ R_b) = 1 + 2 cos θ; the finger swap negates the
  // x and y columns of R_b, so its trace is −t_xx − t_yy + t_zz.
  const double min_trace = 1.0 + 2.0 * std::cos(angle);
  const double max_d2 = translation * translation;
  std::vector<char> covered(reference.size(), 0);
  int precise = 0;
  for (const Eigen::Matrix4d& s : samples) {
    bool near = false;
    for (size_t r = 0; r < reference.size(); ++r) {
      const Eigen::Matrix4d& g = reference[r];
      if ((s.block<3, 1>(0, 3) - g.block<3, 1>(0, 3)).squaredNorm() > max_d2) continue;
      const Eigen::Matrix3d M = s.topLeftCorner<3, 3>().transpose() * g.topLeftCorner<3, 3>();
      const double trace = M(0, 0) + M(1, 1) + M(2, 2);
      const double swapped = -M(0, 0) - M(1, 1) + M(2, 2);
      if (std::max(trace, swapped) < min_trace) continue;
      near = true;
      covered[r] = 1;
    }
    precise += near;
  }
  match.precision = double(precise) / samples.size();
  match.coverage = double(std::count(covered.begin(), covered.end(), 1)) / double(reference.size());
  return match;
}

VaeTrainSummary TrainVae(const TrainingData& data,
                         const TrainOptions& options,
                         const GripperModel& gripper) {
  options.Check();
  if (options.model != "vae") {
    throw OptionError("option 'model': TrainVae trains the grasp VAE; got '" + options.model + "'");
  }
  if (options.device != "cpu") throw OptionError("option 'device': the VAE trains on the cpu only");
  KeepFreedMemoryInProcess();
  const auto start_time = std::chrono::steady_clock::now();
  const int threads = SetComputeThreads(options.threads);
  const std::string eval_role = options.data.eval_split;

  VaeTrainSummary summary;
  summary.train_objects = data.ObjectCount("train");
  summary.heldout_objects = data.ObjectCount(eval_role);
  summary.train_positives = data.Count("train", 1);
  if (summary.train_positives < 2) {
    throw InputError("training data: the VAE needs positive grasps among the train objects, got " +
                     std::to_string(summary.train_positives));
  }
  for (const TrainingObject& o : data.objects) {
    if (o.clouds.empty()) throw InputError(o.id + ": expected at least one observed cloud");
  }

  CreateDirectories(options.output_dir + "/checkpoints");
  const std::string model_path = options.output_dir + "/model.pt";
  const std::string options_json = ModelOptionsJson(options);
  const std::string resume_key = ResumeKey(options);
  WriteFileAtomically(options.output_dir + "/train_options.json", OptionsToJson(options));

  torch::manual_seed(options.seed);
  GraspVaeNet net(options.network,
                  options.vae.latent,
                  ControlPointCentroid(gripper.control_points),
                  static_cast<int>(gripper.control_points.size()));
  torch::optim::Adam optimizer(
      net->parameters(), torch::optim::AdamOptions(options.lr).weight_decay(options.weight_decay));
  std::vector<VaeEpochMetrics> history;
  if (options.resume) {
    const int last = LastCheckpoint(options.output_dir);
    if (last > 0) {
      const std::string path = CheckpointPath(options.output_dir, last);
      const CheckpointInfo info = ReadCheckpoint(path, *net, optimizer);
      if (info.resume_key != resume_key) {
        throw OptionError("--resume: " + path +
                          " was written with different options; use a new --output or the same "
                          "options (only folders, threads, device and epochs may change)");
      }
      history = VaeHistoryFromJson(info.history_json, path);
      summary.resumed_from_epoch = info.epoch;
      spdlog::info("resuming after epoch {} from {}", info.epoch, path);
      // A run killed between its checkpoint and the files below ends with them complete.
      WriteVaeRunOutputs(options, model_path, options_json, gripper, net, history);
    }
  }

  const Run run{data, options, TrainingSamples(options, gripper), ControlPoints(gripper), threads};

  std::vector<SampleRef> heldout_refs = Positives(data, eval_role);
  if (options.eval_grasps > 0 && static_cast<int64_t>(heldout_refs.size()) > options.eval_grasps) {
    Rng rng(options.seed, kHeldoutStream);
    Shuffle(&heldout_refs, rng);
    heldout_refs.resize(options.eval_grasps);
    std::sort(heldout_refs.begin(), heldout_refs.end(), [](const SampleRef& a, const SampleRef& b) {
      return a.object != b.object ? a.object < b.object : a.grasp < b.grasp;
    });
  }
  const std::vector<CloudGroup> heldout = GroupByObject(heldout_refs, options.vae.grasps_per_cloud);
  spdlog::info("train (vae): {} objects, {} positives; held-out ({}): {} objects, {} positives",
               summary.train_objects,
               static_cast<long long>(summary.train_positives),
               eval_role,
               summary.heldout_objects,
               heldout_refs.size());

  const std::vector<SampleRef> positives = Positives(data, "train");
  for (int epoch = static_cast<int>(history.size()); epoch < options.epochs; ++epoch) {
    VaeEpochMetrics m;
    m.epoch = epoch + 1;
    m.lr = options.lr * std::pow(options.lr_decay, epoch);
    for (auto& group : optimizer.param_groups())
      static_cast<torch::optim::AdamOptions&>(group.options()).lr(m.lr);
    // Every train positive once, in groups of grasps_per_cloud sharing a cloud, shuffled; capped
    // at epoch_samples grasps.
    std::vector<SampleRef> order = positives;
    Rng plan_rng(options.seed, kPlanStream + static_cast<uint64_t>(epoch));
    Shuffle(&order, plan_rng);
    std::vector<CloudGroup> plan = GroupByObject(order, options.vae.grasps_per_cloud);
    Shuffle(&plan, plan_rng);
    if (options.epoch_samples > 0) {
      int64_t grasps = 0;
      size_t keep = 0;
      while (keep < plan.size() && grasps < options.epoch_samples)
        grasps += plan[keep++].grasps.size();
      plan.resize(keep);
    }
    TrainOnPlan(run, net, optimizer, plan, epoch, &m);
    const std::vector<FoldedLinear> folded = net->Folded();
    if (!heldout.empty()) {
      EvaluateReconstruction(run, net, folded, heldout, &m);
      EvaluatePrior(run, net, folded, &m);
    }
    history.push_back(m);
    LogEpoch(m, options.epochs);
    CheckpointInfo info;
    info.epoch = m.epoch;
    info.history_json = VaeHistoryToJson(history);
    info.resume_key = resume_key;
    WriteCheckpoint(CheckpointPath(options.output_dir, info.epoch), *net, optimizer, info);
    WriteVaeRunOutputs(options, model_path, options_json, gripper, net, history);
  }
  summary.history = history;
  summary.model_path = model_path;
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  return summary;
}

VaeTrainSummary RunTrainVae(const TrainOptions& options) {
  options.Check();
  const GripperModel gripper = LoadGripper(ResolveGripperPath(options.gripper));
  std::vector<std::string> skipped;
  const TrainingData data = LoadTrainingData(options.data, &skipped);
  for (const std::string& s : skipped) spdlog::warn("skipped {}", s);
  VaeTrainSummary summary = TrainVae(data, options, gripper);
  summary.skipped_objects = skipped;
  WriteVaeTrainSummary(options.output_dir + "/train_summary.json", summary);
  if (!summary.history.empty()) {
    const VaeEpochMetrics& last = summary.history.back();
    spdlog::info(
        "gf-train: {} (grasp VAE) after {} epochs: held-out ({}) reconstruction {:.4f} m, KL "
        "{:.3f}; prior samples precision {:.3f}, coverage {:.3f}; {:.0f} samples/s; {:.1f} s",
        summary.model_path,
        last.epoch,
        options.data.eval_split,
        last.heldout_reconstruction,
        last.heldout_kl,
        last.precision,
        last.coverage,
        last.samples_per_second,
        summary.seconds);
  }
  return summary;
}

}  // namespace gf
