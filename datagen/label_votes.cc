#include "datagen/label_votes.h"

#include "core/rng.h"
#include "core/transform.h"

#include <Eigen/Geometry>

#include <cmath>

namespace gf {

void VoteOptions::Check() const {
  CheckOption(votes >= 1 && votes % 2 == 1,
              "votes",
              "an odd count of trials per grasp (1, 3, 5, ...): the label is their majority");
  CheckOption(std::isfinite(jitter_m) && jitter_m >= 0.0, "vote_jitter_m", "a distance >= 0, m");
  CheckOption(
      std::isfinite(jitter_deg) && jitter_deg >= 0.0, "vote_jitter_deg", "an angle >= 0, deg");
}

void VoteOptions::Register(OptionRegistry* r) {
  r->Add("votes",
         &votes,
         "Bullet trials per simulated grasp (odd), each at the grasp slightly moved; the label is "
         "their majority (1: one trial at the grasp itself)");
  r->Add("vote_jitter_m", &jitter_m, "with --votes > 1: each trial's grasp moved this far, m");
  r->Add("vote_jitter_deg",
         &jitter_deg,
         "with --votes > 1: and turned this much about a random axis through the TCP, deg");
}

Eigen::Matrix4d VotePose(const Eigen::Matrix4d& T_obj_grasp,
                         const VoteOptions& options,
                         uint64_t seed,
                         const std::string& object_id,
                         int vote,
                         double tcp_depth) {
  // The grasp's own pose bits key its draws (as the judge's votes), the "/votes" suffix keeps them
  // apart from the candidate draws of the same (seed, object).
  Rng rng(seed, HashString(object_id + "/votes") ^ HashPose(T_obj_grasp), vote);
  const Eigen::Vector3d shift = options.jitter_m * rng.UnitVector();
  const double angle = options.jitter_deg * 3.14159265358979323846 / 180.0;
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(angle, rng.UnitVector()).toRotationMatrix();
  const Eigen::Matrix3d R = T_obj_grasp.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = T_obj_grasp.topRightCorner<3, 1>();
  const Eigen::Vector3d tcp = t + tcp_depth * R.col(2);
  return MakeTransform(turn * R, turn * (t - tcp) + tcp + shift);
}

VotedTrial RunVotes(GraspSimulator* sim,
                    const Eigen::Matrix4d& T_obj_grasp,
                    const VoteOptions& options,
                    uint64_t seed,
                    const std::string& object_id) {
  VotedTrial voted;
  voted.votes = options.votes;
  if (options.votes == 1) {
    voted.result = sim->Run(T_obj_grasp);
    voted.held_votes = voted.result.held ? 1 : 0;
    voted.steps = voted.result.steps;
    return voted;
  }
  std::vector<GraspTrialResult> trials(options.votes);
  for (int j = 0; j < options.votes; ++j) {
    trials[j] =
        sim->Run(VotePose(T_obj_grasp, options, seed, object_id, j, sim->gripper().tcp_depth));
    voted.held_votes += trials[j].held ? 1 : 0;
    voted.steps += trials[j].steps;
  }
  for (const GraspTrialResult& trial : trials) {
    if (trial.held == voted.held()) {
      voted.result = trial;
      break;
    }
  }
  return voted;
}

}  // namespace gf
