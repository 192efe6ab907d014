// Label votes: a grasp's label from K Bullet trials at slightly moved poses, by majority.
//
// One trial's label is not reproducible near the stick–slip boundary: moving a grasp by 0.1 mm
// flips 5–7 % of labels whatever the step size (docs/datagen.md, "How reproducible is a label?").
// A vote over K trials, each at the grasp moved by a fixed small distance in a random direction and
// turned by a fixed small angle about a random axis through the TCP, labels what a grasp does
// under a pose error far below anything a sampler or a robot resolves, and the share of the K that
// held says how marginal the grasp is.
//
// Determinism: vote j of a grasp draws its jitter from Rng(seed, object id, the grasp's pose bits,
// j) and nothing else, so votes are the same for any thread count, shard layout or restart, and a
// grasp gets the same votes wherever it appears in a list. votes = 1 is today's single trial at the
// grasp itself (no jitter).
#pragma once

#include "core/options.h"
#include "datagen/grasp_sim.h"

#include <Eigen/Core>

#include <cstdint>
#include <string>

namespace gf {

struct VoteOptions {
  // Trials per grasp; odd, so that a majority always exists. 1: one trial at the grasp itself.
  int votes = 1;
  double jitter_m = 1e-4;   // each vote's grasp moved by exactly this, in a random direction, m
  double jitter_deg = 0.1;  // and turned by exactly this about a random axis through the TCP, deg
  void Check() const;
  // --votes, --vote_jitter_m, --vote_jitter_deg.
  void Register(OptionRegistry* registry);
};

// The pose of vote `vote` (0-based) of the grasp T_obj_grasp on object `object_id`: moved by
// jitter_m along a uniform random direction and turned by jitter_deg about a uniform random axis
// through the TCP (tcp_depth along the grasp's z), both in the object frame.
Eigen::Matrix4d VotePose(const Eigen::Matrix4d& T_obj_grasp,
                         const VoteOptions& options,
                         uint64_t seed,
                         const std::string& object_id,
                         int vote,
                         double tcp_depth);

// The one majority rule of every vote (datagen's labels, the evaluation judge's stable): more than
// half of an odd count of trials held.
inline bool MajorityHeld(int held, int trials) { return 2 * held > trials; }

struct VotedTrial {
  int held_votes = 0;
  int votes = 1;
  // The first trial (in vote order) whose outcome is the majority's: the label's reason, motions,
  // final width and contact count, so the stored fields describe a trial that gave the label.
  GraspTrialResult result;
  int steps = 0;  // Bullet steps of all votes

  bool held() const { return MajorityHeld(held_votes, votes); }
  double hold_fraction() const { return static_cast<double>(held_votes) / votes; }
};

// Runs options.votes trials of T_obj_grasp on `sim` (its object set) and takes the majority.
// votes = 1: exactly sim->Run(T_obj_grasp).
VotedTrial RunVotes(GraspSimulator* sim,
                    const Eigen::Matrix4d& T_obj_grasp,
                    const VoteOptions& options,
                    uint64_t seed,
                    const std::string& object_id);

}  // namespace gf
