#include "datagen/grasp_labeler.h"

#include "core/errors.h"
#include "core/mesh_io.h"
#include "core/parallel.h"
#include "core/part_mass.h"
#include "core/progress.h"
#include "datagen/geometric_labels.h"

#include <chrono>

namespace gf {
namespace {}  // namespace

// One Bullet world per thread (Debian's Bullet has no BT_THREADSAFE), built on first use.
struct ObjectLabeler::Worker {
  std::unique_ptr<GraspSimulator> sim;
  double prefilter_seconds = 0.0;
  double sim_seconds = 0.0;
};

ObjectLabeler::ObjectLabeler(const ObjectRecord& record,
                             const std::string& objects_dir,
                             const GripperModel& gripper,
                             const ObjectLabelerOptions& options)
    : record_(record), gripper_(gripper), options_(options) {
  options.votes.Check();
  const std::string mesh_path = objects_dir + "/" + record.mesh;
  const TriangleMesh mesh = ReadObjectPly(mesh_path);
  if (!ComputeTopology(mesh).IsWatertight()) {
    throw InputError(mesh_path + ": mesh: not watertight; physics needs a closed object");
  }
  query_ = std::make_unique<MeshQuery>(mesh);
  const double extent = query_->properties().Extent().maxCoeff();
  if (extent > options.max_object_extent) {
    throw InputError(mesh_path + ": extent: " + std::to_string(extent) +
                     " m is larger than max_object_extent");
  }
  body_ = query_->properties();
  if (!record.part_densities.empty()) {
    if (!mesh.HasParts() || mesh.part_names != record.parts) {
      throw InputError(mesh_path + ": part_densities: the manifest gives densities for the parts " +
                       "of its 'parts' list, but the mesh's part labels differ");
    }
    body_ = PartMassProperties(
        *query_, record.part_densities, 0.002, ResolveThreadCount(options.threads));
  }
  hulls_ = DecomposeConvexCached(
      mesh,
      options.decomposition,
      options.hull_cache_dir.empty() ? "" : options.hull_cache_dir + "/" + record.id + ".hulls");
  workers_.resize(ResolveThreadCount(options.threads));
}

ObjectLabeler::~ObjectLabeler() = default;

int ObjectLabeler::threads() const { return static_cast<int>(workers_.size()); }

GraspSet ObjectLabeler::Header() const {
  GraspSet h;
  h.object = ObjectInfoFor(record_, body_);
  h.gripper_type = gripper_.name;
  h.gripper_configuration = {gripper_.max_opening};
  return h;
}

GraspSet ObjectLabeler::Label(const std::vector<Eigen::Matrix4d>& T_obj_grasp,
                              ProgressBar* progress) {
  const size_t n = T_obj_grasp.size();
  GraspSet out = Header();
  out.T_obj_grasp = T_obj_grasp;
  out.object_in_gripper.assign(n, 0);
  out.closing_linear.assign(n, 0.0);
  out.closing_angular.assign(n, 0.0);
  out.shaking_linear.assign(n, 0.0);
  out.shaking_angular.assign(n, 0.0);
  out.reason.assign(n, 0);
  out.final_width.assign(n, 0.0);
  out.contact_count.assign(n, 0);
  // A single trial's fraction is its label: recorded only for votes, so that single-trial files
  // stay as they were.
  const bool record_fractions = options_.votes.votes > 1;
  if (record_fractions) out.hold_fraction.assign(n, 0.0);
  ParallelFor(n, threads(), [&](size_t k, int thread) {
    Worker& worker = workers_[thread];
    const auto t0 = std::chrono::steady_clock::now();
    const GeometricLabel label = LabelGeometry(*query_, gripper_, T_obj_grasp[k]);
    worker.prefilter_seconds += SecondsSince(t0);
    if (label == GeometricLabel::kCollision) {
      out.reason[k] = static_cast<uint8_t>(GraspReason::kCollision);
      out.final_width[k] = gripper_.max_opening;
    } else if (label == GeometricLabel::kEmpty) {
      out.reason[k] = static_cast<uint8_t>(GraspReason::kEmpty);
      out.final_width[k] = gripper_.min_opening;
    } else {
      const auto t1 = std::chrono::steady_clock::now();
      if (!worker.sim) {
        worker.sim = std::make_unique<GraspSimulator>(gripper_, options_.sim);
        worker.sim->SetObject(hulls_, body_, record_.mass, record_.friction);
      }
      const VotedTrial voted = RunVotes(
          worker.sim.get(), T_obj_grasp[k], options_.votes, options_.vote_seed, record_.id);
      const GraspTrialResult& result = voted.result;
      if (record_fractions) out.hold_fraction[k] = voted.hold_fraction();
      out.object_in_gripper[k] = voted.held() ? 1 : 0;
      out.reason[k] = result.reason;
      out.closing_linear[k] = result.closing_linear;
      out.closing_angular[k] = result.closing_angular;
      out.shaking_linear[k] = result.shaking_linear;
      out.shaking_angular[k] = result.shaking_angular;
      out.final_width[k] = result.final_width;
      out.contact_count[k] = result.contact_count;
      worker.sim_seconds += SecondsSince(t1);
    }
    if (progress != nullptr) progress->Advance();
  });
  return out;
}

double ObjectLabeler::prefilter_seconds() const {
  double s = 0.0;
  for (const Worker& w : workers_) s += w.prefilter_seconds;
  return s;
}

double ObjectLabeler::sim_seconds() const {
  double s = 0.0;
  for (const Worker& w : workers_) s += w.sim_seconds;
  return s;
}

}  // namespace gf
