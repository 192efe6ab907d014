// ObjectLabeler: labels given grasp poses on one object exactly as gf-datagen does — geometric
// labels first (collision, empty; datagen/geometric_labels.h), then a Bullet trial for the
// survivors (datagen/grasp_sim.h).
//
// datagen labels its own candidates with it, augment labels perturbations of grasps, and evaluate
// re-simulates refined grasps, so all three give the same label to the same pose.
#pragma once

#include "core/grasp_file.h"
#include "core/gripper.h"
#include "core/manifest.h"
#include "core/mesh_query.h"
#include "datagen/convex_decomposition.h"
#include "datagen/grasp_sim.h"
#include "datagen/label_votes.h"

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace gf {

class ProgressBar;

struct ObjectLabelerOptions {
  GraspSimOptions sim;
  ConvexDecompositionOptions decomposition;
  double max_object_extent = 0.6;  // m; larger objects are refused
  std::string hull_cache_dir;      // convex hulls cached here as <id>.hulls ("" : not cached)
  int threads = 0;                 // 0: all cores
  // Trials per simulated grasp and their jitter (datagen/label_votes.h); 1: one trial, no jitter.
  VoteOptions votes;
  uint64_t vote_seed = 0;  // keys the jitters with the object id, the grasp's pose and the vote
};

class ObjectLabeler {
 public:
  // Loads <objects_dir>/<record.mesh>, checks that it is watertight and small enough, builds its
  // AABB tree and its convex decomposition, and takes its centre of mass and inertia from the
  // record's part densities when it has them. Throws InputError naming the mesh file.
  ObjectLabeler(const ObjectRecord& record,
                const std::string& objects_dir,
                const GripperModel& gripper,
                const ObjectLabelerOptions& options);
  ~ObjectLabeler();
  ObjectLabeler(const ObjectLabeler&) = delete;
  ObjectLabeler& operator=(const ObjectLabeler&) = delete;

  const MeshQuery& query() const { return *query_; }
  const ObjectRecord& record() const { return record_; }
  int threads() const;

  // The object/ and gripper/ fields of this object's grasp files; no grasps, no run metadata.
  GraspSet Header() const;

  // Labels every pose, in parallel; entry i of the result belongs to T_obj_grasp[i]. Fills the
  // transforms, labels, motions, reasons, final widths and contact counts (source and
  // candidate_index are left for the caller), and with votes > 1 the hold fractions: k / votes for
  // a simulated pose, 0 for one rejected by its geometric label. The label is the majority; the
  // other fields come from the first trial that agrees with it (RunVotes). The result for a pose
  // never depends on the other poses or on the thread count. Advances `progress` (may be null) once
  // per pose.
  GraspSet Label(const std::vector<Eigen::Matrix4d>& T_obj_grasp, ProgressBar* progress);

  // Thread-seconds spent so far on geometric labels and on Bullet trials.
  double prefilter_seconds() const;
  double sim_seconds() const;

 private:
  struct Worker;
  ObjectRecord record_;
  GripperModel gripper_;
  ObjectLabelerOptions options_;
  std::unique_ptr<MeshQuery> query_;
  // The simulated body's: the mesh's, or with the record's part densities (core/part_mass.h).
  MassProperties body_;
  std::vector<HullPoints> hulls_;
  std::vector<Worker> workers_;
};

}  // namespace gf
