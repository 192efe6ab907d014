// Datagen benchmark: prefilter and simulation throughput, label fidelity, memory.
//
//   build/bin/gf-bench-datagen [--objects DIR] [--fidelity_trials 1000] [--threads 2]
//
// Without --objects it generates the demo object set (10 categories × 3) in a temporary folder.
// Prints: prefilter candidates/s/core, simulated trials/s/core (one thread), positives/s of a full
// 2-thread RunDatagen, peak RSS, and label fidelity = agreement of the default simulation settings
// with a high-fidelity reference (time step / 4, 4× solver iterations) on grasps that reach
// physics. Next to it, the ceiling any setting can reach: how often the reference (and the default)
// reproduces its own label when the grasp moves by --jitter (0.1 mm) along its frame's diagonal. A
// label that flips under a 0.1 mm shift is decided by the chaos of stick and slip at the pads, not
// by the step size, so no default agrees with one reference run more often than the reference
// agrees with itself.
//
// The well-posed reference is therefore a vote (--reference_votes 5): the fine setting at the grasp
// moved by --jitter in a random direction and turned by --jitter_deg about a random axis through
// the TCP, once per vote (datagen/label_votes.h, keyed by --reference_seed). A grasp is decided
// when at least --decided of the votes agree; the vote fidelity is the agreement of the default's
// single trial (and of its own --votes K majorities, at jitters keyed by --seed) with the
// reference's majority on decided grasps.
//
// What-ifs: --sim_* (and --dt_divisor, --iterations) change only the measured setting. The
// reference's trials cost ~3 minutes; --reference_cache FILE keeps them between runs.
#include "core/cli.h"
#include "core/errors.h"
#include "core/file_utils.h"
#include "core/manifest.h"
#include "core/mesh_io.h"
#include "core/mesh_query.h"
#include "core/options.h"
#include "core/transform.h"
#include "datagen/candidates.h"
#include "datagen/convex_decomposition.h"
#include "datagen/datagen.h"
#include "datagen/geometric_labels.h"
#include "datagen/grasp_sim.h"
#include "datagen/label_votes.h"
#include "datasets/object_set.h"

#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

namespace gf {
namespace {

struct BenchOptions {
  std::string objects_dir;  // empty: generate the demo set
  int fidelity_trials = 1000;
  int threads = 2;
  uint64_t seed = 1;
  double jitter = 1e-4;     // m
  double jitter_deg = 0.1;  // of the vote reference's trials
  int reference_votes = 5;  // fine trials per grasp in the vote reference
  int decided = 4;          // a grasp is decided when this many of them agree
  uint64_t reference_seed = 1001;
  std::vector<std::string> votes = {"3", "5"};  // the default's --votes K compared as well
  // What-if: the measured setting at dt / divisor and this many iterations (0: the default's); the
  // references stay those of the default setting.
  int dt_divisor = 1;
  int iterations = 0;
  // The measured setting before dt_divisor and iterations apply (--sim_*; the references are
  // always built from GraspSimOptions' defaults).
  GraspSimOptions measured;
  // The reference's trials of the compared grasps, read from this file when it exists and was made
  // with the same reference settings, else computed and written to it: what-if runs then cost only
  // the measured setting's trials.
  std::string reference_cache;
  bool full_run = true;
  void Register(OptionRegistry* r) {
    measured.Register(r);
    r->Add("reference_cache",
           &reference_cache,
           "CSV of the reference's trials: read when it matches, else written (empty: none)");
    r->Add(
        "jitter", &jitter, "pose shift (m) of the reproducibility check and of every vote's trial");
    r->Add("jitter_deg", &jitter_deg, "turn (deg, about a random axis through the TCP) of a vote");
    r->Add(
        "reference_votes", &reference_votes, "fine trials per grasp in the vote reference (odd)");
    r->Add("decided", &decided, "a grasp is decided when at least this many reference votes agree");
    r->Add("reference_seed", &reference_seed, "seed of the reference votes' jitters");
    r->Add("votes", &votes, "the default's --votes K (odd) compared with the vote reference");
    r->Add("dt_divisor", &dt_divisor, "what-if: measure the setting dt / this (references fixed)");
    r->Add("iterations", &iterations, "what-if: and this many solver iterations (0: default)");
    r->Add("full_run", &full_run, "also time a full 2-thread RunDatagen");
    r->Add("objects", &objects_dir, "object set folder (empty: generate the demo set)");
    r->Add(
        "fidelity_trials", &fidelity_trials, "grasps reaching physics compared with the reference");
    r->Add("threads", &threads, "threads of the full-run part");
    r->Add("seed", &seed, "candidate seed");
  }
  void Check() const {
    CheckOption(fidelity_trials >= 1, "fidelity_trials", "a positive count");
    CheckOption(jitter >= 0 && jitter_deg >= 0, "jitter", "a distance and an angle >= 0");
    CheckOption(
        reference_votes >= 1 && reference_votes % 2 == 1, "reference_votes", "an odd count");
    // More than half: a decided grasp's majority is then unambiguous.
    CheckOption(2 * decided > reference_votes && decided <= reference_votes,
                "decided",
                "a count above half of reference_votes and at most all of them");
    CheckOption(dt_divisor >= 1, "dt_divisor", "a positive divisor");
    measured.Check();
    CheckOption(iterations >= 0, "iterations", "0 (the default's) or a positive count");
  }
};

// One --votes K of the default setting against the vote reference: agreement on decided grasps and
// the cost of the labels (one thread).
struct VoteTally {
  VoteOptions options;
  int64_t agree = 0;
  int64_t trials = 0;
  int64_t grasps = 0;
  double seconds = 0.0;
  int64_t repeats =
      0;  // a second, independent draw of the K jitters (seed + 1) gives the same label
};

// Percentage and its binomial standard error.
std::string Share(int64_t part, int64_t whole) {
  const double p = whole > 0 ? double(part) / whole : 0.0;
  char text[64];
  std::snprintf(text,
                sizeof text,
                "%.1f %% (+- %.1f)",
                100 * p,
                whole > 0 ? 100 * std::sqrt(p * (1 - p) / whole) : 0.0);
  return text;
}

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double PeakRssMiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;
}

// The reference's trials of one compared grasp: one fine trial at the grasp, one at the grasp
// shifted by --jitter, and the held count of the fine votes.
struct ReferenceTrials {
  bool held = false;
  bool shifted_held = false;
  int held_votes = 0;
};

// What makes two caches interchangeable: every setting the reference trials depend on.
std::string ReferenceKey(const BenchOptions& options,
                         const GraspSimOptions& reference,
                         const std::string& objects) {
  char text[512];
  std::snprintf(text,
                sizeof text,
                "# reference dt %.17g iterations %d votes %d jitter %.17g jitter_deg %.17g "
                "reference_seed %llu seed %llu fidelity_trials %d objects %s",
                reference.time_step,
                reference.solver_iterations,
                options.reference_votes,
                options.jitter,
                options.jitter_deg,
                static_cast<unsigned long long>(options.reference_seed),
                static_cast<unsigned long long>(options.seed),
                options.fidelity_trials,
                std::filesystem::absolute(objects).lexically_normal().c_str());
  return text;
}

// Reads the cache; empty when the file does not exist. Throws InputError for a file of other
// settings or a malformed row.
std::map<std::string, ReferenceTrials> ReadReferenceCache(const std::string& path,
                                                          const std::string& key) {
  std::map<std::string, ReferenceTrials> rows;
  std::ifstream in(path);
  if (!in) return rows;
  std::string line;
  if (!std::getline(in, line) || line != key) {
    throw InputError(path + ": a reference cache of other settings (first line: expected '" + key +
                     "'); remove it or name another --reference_cache");
  }
  int number = 1;
  while (std::getline(in, line)) {
    ++number;
    std::istringstream fields(line);
    std::string grasp;
    ReferenceTrials t;
    int held = 0, shifted = 0;
    if (!(fields >> grasp >> held >> shifted >> t.held_votes) || (held | shifted) > 1) {
      throw InputError(path + ": line " + std::to_string(number) +
                       ": expected 'object/candidate held shifted_held held_votes'");
    }
    t.held = held == 1;
    t.shifted_held = shifted == 1;
    rows[grasp] = t;
  }
  return rows;
}

void WriteReferenceCache(const std::string& path,
                         const std::string& key,
                         const std::map<std::string, ReferenceTrials>& rows) {
  std::ostringstream out;
  out << key << '\n';
  for (const auto& [grasp, t] : rows) {
    out << grasp << ' ' << t.held << ' ' << t.shifted_held << ' ' << t.held_votes << '\n';
  }
  WriteFileAtomically(path, out.str());
}

int Run(const BenchOptions& options) {
  options.Check();
  std::string objects = options.objects_dir;
  const std::string scratch = std::filesystem::temp_directory_path() / "gf-bench-datagen";
  if (objects.empty()) {
    objects = scratch + "/objects";
    std::filesystem::remove_all(scratch);
    GenerateObjectsOptions generate;
    generate.output_dir = objects;
    generate.objects_per_category = 3;
    RunGenerateObjects(generate);
  }
  const ObjectManifest manifest = ReadManifest(objects + "/manifest.json");
  const GripperModel gripper = LoadGripper(ResolveGripperPath("franka_panda"));
  CandidateOptions candidate_options;  // the defaults: 2000 antipodal, 500 random, 50 far
  const GraspSimOptions defaults;
  GraspSimOptions reference = defaults;
  reference.time_step = defaults.time_step / 4;
  reference.solver_iterations = defaults.solver_iterations * 4;
  GraspSimOptions fast = options.measured;
  fast.time_step = options.measured.time_step / options.dt_divisor;
  if (options.iterations > 0) fast.solver_iterations = options.iterations;
  const std::string cache_key = ReferenceKey(options, reference, objects);
  std::map<std::string, ReferenceTrials> cache;
  if (!options.reference_cache.empty()) {
    cache = ReadReferenceCache(options.reference_cache, cache_key);
  }
  const bool cache_hit = !cache.empty();
  ConvexDecompositionOptions decomposition;
  VoteOptions reference_votes;
  reference_votes.votes = options.reference_votes;
  reference_votes.jitter_m = options.jitter;
  reference_votes.jitter_deg = options.jitter_deg;
  reference_votes.Check();
  std::vector<VoteTally> tallies;
  for (const std::string& k : options.votes) {
    VoteTally tally;
    tally.options = reference_votes;
    tally.options.votes = std::stoi(k);
    tally.options.Check();
    tallies.push_back(tally);
  }
  // Against the vote reference: decided grasps, and on them the default's and the fine setting's
  // single (unmoved) trial in agreement with the reference's majority.
  int64_t decided = 0, vote_agree_default = 0, vote_agree_fine = 0;
  // On decided grasps: how the default's single trial disagrees (held where the reference lost,
  // lost where it held), i.e. whether the gap is noise or a bias of the coarser step.
  int64_t default_only_held = 0, reference_only_held = 0;

  int64_t prefiltered = 0, survivors = 0, trials = 0, agree = 0, compared = 0, positives = 0;
  int64_t reference_repeats = 0, default_repeats = 0;
  const Eigen::Matrix4d T_grasp_shifted = MakeTransform(
      Eigen::Matrix3d::Identity(), Eigen::Vector3d::Constant(options.jitter / std::sqrt(3.0)));
  int64_t steps = 0;
  double prefilter_seconds = 0, sim_seconds = 0, decompose_seconds = 0;
  const int per_object_fidelity =
      (options.fidelity_trials + static_cast<int>(manifest.objects.size()) - 1) /
      static_cast<int>(manifest.objects.size());
  for (const ObjectRecord& record : manifest.objects) {
    const TriangleMesh mesh = ReadObjectPly(objects + "/" + record.mesh);
    const MeshQuery query(mesh);
    const CandidateSampler sampler(query, gripper, candidate_options, options.seed, record.id);
    double t = Now();
    const std::vector<HullPoints> hulls = DecomposeConvex(mesh, decomposition);
    decompose_seconds += Now() - t;
    GraspSimulator sim(gripper, fast);
    sim.SetObject(hulls, query.properties(), record.mass, record.friction);
    GraspSimulator ref(gripper, reference);
    ref.SetObject(hulls, query.properties(), record.mass, record.friction);
    int object_compared = 0;
    for (int64_t i = 0; i < sampler.size(); ++i) {
      const GraspCandidate c = sampler.Get(i);
      t = Now();
      const GeometricLabel label = LabelGeometry(query, gripper, c.T_obj_grasp);
      prefilter_seconds += Now() - t;
      ++prefiltered;
      if (label != GeometricLabel::kCandidate) continue;
      ++survivors;
      t = Now();
      const GraspTrialResult result = sim.Run(c.T_obj_grasp);
      sim_seconds += Now() - t;
      ++trials;
      steps += result.steps;
      positives += result.held;
      if (object_compared < per_object_fidelity) {
        const std::string grasp_key = record.id + "/" + std::to_string(i);
        const Eigen::Matrix4d T_obj_shifted = c.T_obj_grasp * T_grasp_shifted;
        ReferenceTrials fine;
        if (cache_hit) {
          const auto found = cache.find(grasp_key);
          if (found == cache.end()) {
            throw InputError(options.reference_cache + ": no row for " + grasp_key +
                             " (the object set changed?)");
          }
          fine = found->second;
        } else {
          fine.held = ref.Run(c.T_obj_grasp).held;
          fine.shifted_held = ref.Run(T_obj_shifted).held;
          fine.held_votes =
              RunVotes(&ref, c.T_obj_grasp, reference_votes, options.reference_seed, record.id)
                  .held_votes;
          cache[grasp_key] = fine;
        }
        const bool reference_held = fine.held;
        const bool vote_held = 2 * fine.held_votes > options.reference_votes;
        agree += reference_held == result.held;
        reference_repeats += fine.shifted_held == reference_held;
        default_repeats += sim.Run(T_obj_shifted).held == result.held;
        const bool is_decided =
            std::max(fine.held_votes, options.reference_votes - fine.held_votes) >= options.decided;
        decided += is_decided;
        vote_agree_default += is_decided && result.held == vote_held;
        vote_agree_fine += is_decided && reference_held == vote_held;
        default_only_held += is_decided && result.held && !vote_held;
        reference_only_held += is_decided && !result.held && vote_held;
        for (VoteTally& tally : tallies) {
          t = Now();
          const VotedTrial mine =
              RunVotes(&sim, c.T_obj_grasp, tally.options, options.seed, record.id);
          tally.seconds += Now() - t;
          tally.trials += mine.votes;
          ++tally.grasps;
          tally.agree += is_decided && mine.held() == vote_held;
          tally.repeats +=
              RunVotes(&sim, c.T_obj_grasp, tally.options, options.seed + 1, record.id).held() ==
              mine.held();
        }
        ++compared;
        ++object_compared;
      }
    }
  }
  if (!options.reference_cache.empty() && !cache_hit) {
    WriteReferenceCache(options.reference_cache, cache_key, cache);
  }
  std::printf("objects: %zu from %s\n", manifest.objects.size(), objects.c_str());
  if (!options.reference_cache.empty()) {
    std::printf("reference trials: %s %s\n",
                cache_hit ? "read from" : "written to",
                options.reference_cache.c_str());
  }
  std::printf(
      "measured setting: dt %.6f s, %d solver iterations, solver tolerance %g m/s (reference: dt "
      "%.6f s, %d)\n",
      fast.time_step,
      fast.solver_iterations,
      fast.solver_tolerance,
      reference.time_step,
      reference.solver_iterations);
  std::printf("convex decomposition: %.1f ms/object\n",
              1000 * decompose_seconds / manifest.objects.size());
  std::printf("prefilter: %lld candidates, %.0f candidates/s/core, %.1f %% reach physics\n",
              static_cast<long long>(prefiltered),
              prefiltered / prefilter_seconds,
              100.0 * survivors / prefiltered);
  std::printf(
      "simulation: %lld trials, %.0f trials/s/core, %.0f steps/trial, %.1f us/step, %.1f %% held\n",
      static_cast<long long>(trials),
      trials / sim_seconds,
      double(steps) / trials,
      1e6 * sim_seconds / steps,
      100.0 * positives / trials);
  std::printf("fidelity vs dt/4, 4x iterations: %.1f %% agreement on %lld trials\n",
              100.0 * agree / compared,
              static_cast<long long>(compared));
  std::printf(
      "reproducibility under a %.2f mm pose shift: reference %.1f %%, default %.1f %% (the ceiling "
      "of the fidelity)\n",
      1000 * options.jitter,
      100.0 * reference_repeats / compared,
      100.0 * default_repeats / compared);
  std::printf(
      "vote reference: %d fine trials per grasp at %.2f mm / %.2f deg (seed %llu); decided (>= %d "
      "agree): %lld of %lld, %.1f %% undecided\n",
      options.reference_votes,
      1000 * options.jitter,
      options.jitter_deg,
      static_cast<unsigned long long>(options.reference_seed),
      options.decided,
      static_cast<long long>(decided),
      static_cast<long long>(compared),
      100.0 * (compared - decided) / compared);
  std::printf("vote fidelity on decided grasps: default single trial %s; fine single trial %s\n",
              Share(vote_agree_default, decided).c_str(),
              Share(vote_agree_fine, decided).c_str());
  std::printf(
      "  disagreements of the default single trial: held where the reference lost %.1f %%, lost "
      "where it held %.1f %% (of decided grasps)\n",
      100.0 * default_only_held / decided,
      100.0 * reference_only_held / decided);
  for (const VoteTally& tally : tallies) {
    std::printf(
        "vote fidelity on decided grasps: default --votes %d %s at %.0f trials/s/core, %.0f "
        "labelled grasps/s/core; two independent draws of its jitters agree on %.1f %%\n",
        tally.options.votes,
        Share(tally.agree, decided).c_str(),
        tally.trials / tally.seconds,
        tally.grasps / tally.seconds,
        100.0 * tally.repeats / tally.grasps);
  }

  if (!options.full_run) {
    std::printf("peak RSS: %.0f MiB\n", PeakRssMiB());
    return 0;
  }
  DatagenOptions run;
  run.objects_dir = objects;
  run.output_dir = scratch + "/grasps";
  std::filesystem::remove_all(run.output_dir);
  run.threads = options.threads;
  run.progress = false;
  run.seed = options.seed;
  const double t = Now();
  const DatagenSummary summary = RunDatagen(run);
  const double seconds = Now() - t;
  std::printf(
      "full run (%d threads): %lld candidates, %lld simulated, %lld positive in %.1f s: %.0f "
      "positives/s, "
      "%.0f candidates/s\n",
      options.threads,
      static_cast<long long>(summary.candidates),
      static_cast<long long>(summary.simulated),
      static_cast<long long>(summary.positives()),
      seconds,
      summary.positives() / seconds,
      summary.candidates / seconds);
  std::printf("peak RSS: %.0f MiB\n", PeakRssMiB());
  return 0;
}

}  // namespace
}  // namespace gf

int main(int argc, char** argv) {
  gf::BenchOptions options;
  return gf::RunCommandLine(
      "gf-bench-datagen",
      "Datagen throughput, fidelity and memory.",
      argc,
      argv,
      1,
      [&](gf::OptionRegistry* r) { options.Register(r); },
      [&] { return gf::Run(options); });
}
