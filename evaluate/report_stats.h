// The evaluation's numbers, computed from judged grasps only (the rows of outcomes.csv).
//
// A setting is one object in one placement. Per protocol, base sampler and method:
// - counts and rates with Wilson 95 % intervals: stable, success (stable and executable),
//   execution failures (the judge's robot errors, Fig. 4C), handover success on objects with a
//   part to avoid (stable, executable and off the part; Table I);
// - relative improvement per setting: its stable rate over Base's in the same setting (Fig. 3);
//   settings where Base has no stable grasp are left out of the ratio and counted apart;
// - grasps until the first success, trying the method's grasps in rank order (Fig. 4E), and the
//   share of settings whose top-ranked grasp succeeds.
// And of the judge: how often its two votes agree, and how often E and the execution judge differ.
#pragma once

#include "evaluate/evaluate.h"

#include <map>
#include <string>
#include <vector>

namespace gf {

// k of n, with the Wilson score interval at 95 %.
struct Rate {
  int k = 0;
  int n = 0;
  double value() const;  // NaN when n == 0
  double low() const;
  double high() const;
};

// One method against another on the same base grasps, grasp by grasp: every method refines the
// same base grasps, so its outcome on each can be paired with the reference's (Base's grasp itself,
// or another method's refinement of it; pairs by object, placement and the sampler's index). The
// criterion is the protocol's headline: stable in the sim protocol, success (stable and
// executable) in the robot protocol. gained: the reference fails and the method succeeds; lost:
// the reverse. p: McNemar's exact two-sided test on those discordant pairs (the binomial with
// probability ½), which sees a change that two overlapping intervals of the rates hide.
struct PairedChange {
  int pairs = 0;  // grasps judged for both
  int gained = 0;
  int lost = 0;
  double p = 1.0;  // 1 when there is no discordant pair
};

PairedChange ComparePaired(const std::vector<OutcomeRow>& rows,
                           const std::string& protocol,
                           const std::string& sampler,
                           const std::string& method,
                           const std::string& reference);

// Two-sided exact p of `gained` against `lost` under the null of equal chances (McNemar's exact
// test): min(1, 2 · P[Binomial(n, ½) ≤ min(gained, lost)]), n = gained + lost.
double McNemarExactP(int gained, int lost);

struct MethodStats {
  std::string protocol;
  std::string sampler;
  std::string method;
  int objects = 0;
  int settings = 0;
  // stable: held with the hand clear of the table (OutcomeRow::Stable); held: by the Bullet trial,
  // which has no table, so it also counts grasps with the fingers through the table.
  Rate stable, held, success, execution_failure, handover, top1;
  std::vector<double> relative_improvement;  // per setting where Base has a stable grasp
  int settings_base_zero = 0;                // settings where Base has none
  double median_relative_improvement = 0.0;  // NaN when no setting qualifies
  std::vector<int> first_success;   // per setting: 1-based rank of the first success, 0: none
  double mean_first_success = 0.0;  // over settings with a success (NaN: none)
  PairedChange against_base;        // ComparePaired with Base (Base's own: no pair)
};

// The settings (objects, in the sim protocol) where the method's stable rate is below Base's.
int SettingsLowered(const MethodStats& stats);

// Stats of `methods` (Base first) over the rows of one protocol and sampler.
std::vector<MethodStats> ComputeMethodStats(const std::vector<OutcomeRow>& rows,
                                            const std::string& protocol,
                                            const std::string& sampler,
                                            const std::vector<std::string>& methods);

// How well the order of the Base grasps (their score p, S's probability) separates what the judge
// found stable from what it did not, within each setting: the AUC over every (stable, unstable)
// pair of grasps of one setting, pooled over the settings (ties count ½). 0.5 is chance. Only
// settings with both kinds count; in the robot protocol they are the top grasps S already chose.
struct RankingStats {
  int settings = 0;  // settings with a stable and an unstable Base grasp
  long pairs = 0;
  double auc = 0.0;  // NaN when there is no pair
};
RankingStats ComputeBaseRanking(const std::vector<OutcomeRow>& rows,
                                const std::string& protocol,
                                const std::string& sampler);

// How close S's probability is to the judge's frequency, over the Base grasps (their p is S's):
// `bins` equal bins of p over [0, 1], each with its grasps, their mean p and how many the judge
// found stable, and the expected calibration error (|mean p − stable share| of each bin, weighted
// by its grasps). The flow multiplies the classifiers' probabilities, so an S that says 0.5 where
// nothing holds lets another classifier's preference decide (README, *Eleventh session*).
struct CalibrationBin {
  int n = 0;
  int stable = 0;
  double mean_p = 0.0;  // NaN for an empty bin
};
struct CalibrationStats {
  std::vector<CalibrationBin> bins;
  int grasps = 0;
  double ece = 0.0;  // NaN when there is no grasp
};
CalibrationStats ComputeBaseCalibration(const std::vector<OutcomeRow>& rows,
                                        const std::string& protocol,
                                        const std::string& sampler,
                                        int bins = 5);

struct JudgeStats {
  int grasps = 0;
  Rate votes_agree;  // the two votes agree (when self_agreement was on)
  Rate unanimous;    // the first vote's trials all agree
  Rate judge_executable;
  Rate hand_in_table;  // the open hand reaches into the table at the grasp
  int both_executable = 0, only_e = 0, only_judge = 0, neither = 0;
  std::map<std::string, int> verdicts;  // the execution judge's verdict counts
  double median_manipulability = 0.0;   // of judge-executable grasps (NaN: none)
};

JudgeStats ComputeJudgeStats(const std::vector<OutcomeRow>& rows);

double Median(std::vector<double> values);  // NaN for an empty list

// The (protocol, sampler) pairs of the rows, in first-seen order.
std::vector<std::pair<std::string, std::string>> ProtocolSamplers(
    const std::vector<OutcomeRow>& rows);

// <output>/outcomes.csv: one line per judged grasp; ReadOutcomesCsv reads it back (throws
// InputError naming the file, line and column for a malformed file).
void WriteOutcomesCsv(const std::string& path, const std::vector<OutcomeRow>& rows);
std::vector<OutcomeRow> ReadOutcomesCsv(const std::string& path);

}  // namespace gf
