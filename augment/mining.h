// RunMining (gf-augment): more, and harder, training grasps from the labelled ones.
//
// - Positive mining: small perturbations of every positive grasp (default ±1 cm per axis and
//   ±0.125 rad per Euler angle, in the grasp's frame), labelled in the same simulation. Near a
//   stable grasp most perturbations are stable too, which raised the paper's positive share from
//   9.1 % to 26 %.
// - Hard-negative mining: larger perturbations of positives (6-DoF GraspNet's ±3 cm and Euler
//   ±0.6/±0.2/±0.6 rad, 10 per grasp): poses close to stable ones that collide or fail are the
//   negatives a classifier confuses most.
//
// Every perturbation is labelled exactly as gf-datagen labels candidates (datagen/grasp_labeler.h),
// with the simulation and decomposition options stored in the parent grasp file, and written to
// <output>/<id>.h5 in the ACRONYM layout with its provenance (grasps/graspflow/parent_index,
// mining, perturbation; source = perturbed). Sharding, Slurm arrays and kill -9 restarts work as
// in gf-datagen.
#pragma once

#include "core/batch_report.h"
#include "datagen/datagen.h"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace gf {

class Rng;

// Uniform perturbations in a grasp's own frame.
struct PerturbationRange {
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  // ± m per axis
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();          // ± rad per Euler angle
};

// (dx, dy, dz, roll, pitch, yaw) drawn uniformly within `range`.
std::array<double, 6> DrawPerturbation(const PerturbationRange& range, Rng& rng);
// T_obj_parent · T(perturbation): the perturbation applied in the parent grasp's frame.
Eigen::Matrix4d ApplyPerturbation(const Eigen::Matrix4d& T_obj_parent,
                                  const std::array<double, 6>& perturbation);

struct MiningOptions {
  std::string objects_dir = "objects";  // the object set the grasps were labelled on
  std::string grasps_dir = "grasps";    // labelled grasp files <id>.h5 (gf-datagen or ACRONYM)
  std::string output_dir = "mined";
  std::string gripper = "franka_panda";
  uint64_t seed = 0;  // keys every perturbation: (seed, object id, parent, k)
  std::string shard;  // "K/N"; empty: Slurm array variables or the whole set
  std::vector<std::string> object_ids;
  std::string split;  // only "train" or "test" objects (empty: both)
  int threads = 0;
  int chunk_size = 2000;
  bool progress = true;
  // Parents: the positives of each object, at most max_parents of them (0: all), chosen at random
  // when there are more.
  int max_parents = 0;
  int positive_per_grasp = 10;
  double positive_translation = 0.01;  // ± m per axis
  double positive_rotation = 0.125;    // ± rad per Euler angle
  int negative_per_grasp = 10;
  double negative_translation = 0.03;              // ± m per axis
  Eigen::Vector3d negative_rpy = {0.6, 0.2, 0.6};  // ± rad roll, pitch, yaw
  PerturbationRange PositiveRange() const;
  PerturbationRange NegativeRange() const;
  void Check() const;
  void Register(OptionRegistry* registry);
};

struct MiningSummary {
  ObjectBatchReport objects;
  int64_t parent_grasps = 0;     // grasps in the parent files of the objects written
  int64_t parent_positives = 0;  // of which positive
  int64_t mined = 0;             // perturbations labelled
  int64_t mined_positives = 0;
  int64_t hard_negatives = 0;  // hard-negative perturbations that ended negative
  double seconds = 0.0;
  // Positive share of the parents, and of parents plus mined grasps.
  double positive_fraction_before() const;
  double positive_fraction_after() const;
};

MiningSummary RunMining(const MiningOptions& options);

}  // namespace gf
