#include "evaluate/report_stats.h"

#include "core/errors.h"
#include "core/file_utils.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

namespace gf {
namespace {

// rows for one (method, object): `outcomes` is a string of per-rank codes: 's' stable only,
// 'x' stable and executable, 'h' stable, executable and on the avoided part, 't' held by the
// trial with the hand in the table (so neither stable nor executable), '-' none of these.
void Add(std::vector<OutcomeRow>* rows,
         const std::string& method,
         const std::string& object,
         const std::string& outcomes,
         bool has_part = false,
         const std::string& protocol = "sim",
         int placement = 0) {
  for (size_t k = 0; k < outcomes.size(); ++k) {
    OutcomeRow row;
    row.protocol = protocol;
    row.sampler = "gpd+uniform";
    row.placement = placement;
    row.method = method;
    row.object_id = object;
    row.category = "hammer";
    row.rank = static_cast<int>(k);
    row.initial_index = static_cast<int>(k);  // a method's rank k refines Base's grasp k
    const char c = outcomes[k];
    row.held = c != '-';
    row.held_second = row.held;
    row.hold_fraction = row.held ? 1.0 : 0.0;
    row.executable = c == 'x' || c == 'h';
    row.e_executable = row.executable;
    row.verdict = row.executable ? "executable" : "no_ik";
    row.away_from_part = c != 'h';
    row.has_part = has_part;
    row.hand_in_table = c == 't';
    rows->push_back(row);
  }
}

TEST(Rate, WilsonIntervalMatchesTheClosedForm) {
  const Rate half{5, 10};
  EXPECT_DOUBLE_EQ(half.value(), 0.5);
  EXPECT_NEAR(half.low(), 0.2366, 1e-4);
  EXPECT_NEAR(half.high(), 0.7634, 1e-4);
  const Rate none{0, 20};
  EXPECT_DOUBLE_EQ(none.low(), 0.0);
  EXPECT_NEAR(none.high(), 0.1611, 1e-4);  // 0 of 20 still allows up to 16 %
  EXPECT_TRUE(std::isnan(Rate{}.value()));
}

TEST(ComputeMethodStats, RatiosFirstSuccessAndHandover) {
  std::vector<OutcomeRow> rows;
  Add(&rows, "Base", "a", "x---");  // 1/4 stable
  Add(&rows, "Base", "b", "--s-");  // 1/4 stable, never executable
  Add(&rows, "Base", "c", "----");  // none: left out of the ratios
  Add(&rows, "S", "a", "-xxx");     // 3/4 → ratio 3, first success at rank 2
  Add(&rows, "S", "b", "ss--");     // 2/4 → ratio 2, never succeeds
  Add(&rows, "S", "c", "xhh-", true);
  Add(&rows, "S", "a", "xxxx", false, "robot");  // another protocol: not counted
  const std::vector<MethodStats> stats =
      ComputeMethodStats(rows, "sim", "gpd+uniform", {"Base", "S"});
  ASSERT_EQ(stats.size(), 2u);
  const MethodStats& s = stats[1];
  EXPECT_EQ(s.method, "S");
  EXPECT_EQ(s.objects, 3);
  EXPECT_EQ(s.settings, 3);
  EXPECT_EQ(s.stable.n, 12);
  EXPECT_EQ(s.stable.k, 8);
  EXPECT_EQ(s.success.k, 6);
  EXPECT_EQ(s.execution_failure.k, 6);
  EXPECT_EQ(s.relative_improvement, (std::vector<double>{3.0, 2.0}));
  EXPECT_EQ(s.settings_base_zero, 1);
  EXPECT_DOUBLE_EQ(s.median_relative_improvement, 2.5);
  EXPECT_EQ(SettingsLowered(s), 0);
  EXPECT_EQ(s.first_success, (std::vector<int>{2, 0, 1}));
  EXPECT_EQ(s.top1.k, 1);
  EXPECT_EQ(s.top1.n, 3);
  EXPECT_DOUBLE_EQ(s.mean_first_success, 1.5);
  EXPECT_EQ(s.handover.n, 4);
  EXPECT_EQ(s.handover.k, 1);  // only rank 0 of c is off the part
  EXPECT_TRUE(std::isnan(stats[0].handover.value()));
  EXPECT_DOUBLE_EQ(stats[0].median_relative_improvement, 1.0);
}

// A grasp the trial holds with the hand in the table is held, not stable, and its ratio to
// Base's counts it as the failure it is.
TEST(McNemarExactP, TwoSidedBinomialTail) {
  EXPECT_DOUBLE_EQ(McNemarExactP(0, 0), 1.0);
  EXPECT_DOUBLE_EQ(McNemarExactP(7, 7), 1.0);
  EXPECT_NEAR(McNemarExactP(0, 10), 2.0 / 1024.0, 1e-12);
  EXPECT_NEAR(McNemarExactP(9, 1), 22.0 / 1024.0, 1e-12);
  EXPECT_NEAR(McNemarExactP(3, 14), 0.012725830078125, 1e-12);
  EXPECT_DOUBLE_EQ(McNemarExactP(3, 14), McNemarExactP(14, 3));
  // Large counts stay finite (log space): 1,000 against 1,100 is a real difference.
  const double p = McNemarExactP(1000, 1100);
  EXPECT_GT(p, 0.0);
  EXPECT_LT(p, 0.05);
}

// Pairs follow the sampler's index of the base grasp, not the rank: a method reorders its grasps.
TEST(ComparePaired, PairsByTheBaseGraspAndCountsBothDirections) {
  std::vector<OutcomeRow> rows;
  Add(&rows, "Base", "a", "xx--s");
  Add(&rows, "S", "a", "-xxx-");
  Add(&rows, "Base", "b", "x");
  Add(&rows, "Other", "b", "-");  // no S row for b: not a pair
  std::vector<OutcomeRow> reordered = rows;
  for (OutcomeRow& r : reordered) {
    if (r.method == "S") r.rank = 4 - r.rank;
  }
  for (const auto* list : {&rows, &reordered}) {
    const PairedChange sim = ComparePaired(*list, "sim", "gpd+uniform", "S", "Base");
    EXPECT_EQ(sim.pairs, 5);
    EXPECT_EQ(sim.gained, 2);  // grasps 2 and 3
    EXPECT_EQ(sim.lost, 2);    // grasps 0 and 4
    EXPECT_DOUBLE_EQ(sim.p, 1.0);
  }
  // S ranked its refinement of Base's grasp 4 first: paired by rank it would match Base's grasp 0.
  std::vector<OutcomeRow> moved;
  Add(&moved, "Base", "c", "x----");
  Add(&moved, "S", "c", "----x");
  for (OutcomeRow& r : moved) {
    if (r.method == "S") r.rank = 4 - r.rank;
  }
  const PairedChange c = ComparePaired(moved, "sim", "gpd+uniform", "S", "Base");
  EXPECT_EQ(c.gained, 1);
  EXPECT_EQ(c.lost, 1);
  const MethodStats s = ComputeMethodStats(rows, "sim", "gpd+uniform", {"Base", "S"})[1];
  EXPECT_EQ(s.against_base.gained, 2);
  EXPECT_EQ(s.against_base.lost, 2);
  // In the robot protocol the criterion is success: Base's stable but unexecutable grasp 4 was
  // no success, so S losing it loses nothing.
  std::vector<OutcomeRow> robot;
  Add(&robot, "Base", "a", "xx--s", false, "robot");
  Add(&robot, "S", "a", "-xxx-", false, "robot");
  const PairedChange r = ComparePaired(robot, "robot", "gpd+uniform", "S", "Base");
  EXPECT_EQ(r.gained, 2);
  EXPECT_EQ(r.lost, 1);
}

TEST(ComputeMethodStats, AHandInTheTableIsHeldButNotStable) {
  std::vector<OutcomeRow> rows;
  Add(&rows, "Base", "a", "xs---");
  Add(&rows, "S", "a", "xtts-");
  const MethodStats s = ComputeMethodStats(rows, "sim", "gpd+uniform", {"Base", "S"})[1];
  EXPECT_EQ(s.held.k, 4);
  EXPECT_EQ(s.stable.k, 2);
  EXPECT_EQ(s.stable.n, 5);
  EXPECT_EQ(s.success.k, 1);
  EXPECT_DOUBLE_EQ(s.median_relative_improvement, 1.0);
  EXPECT_EQ(SettingsLowered(s), 0);
}

// A setting is lowered when the method's stable rate is below Base's; one where Base has none
// cannot be.
TEST(ComputeMethodStats, SettingsLoweredCountsTheRatiosBelowOne) {
  std::vector<OutcomeRow> rows;
  Add(&rows, "Base", "a", "xx--");
  Add(&rows, "Base", "b", "x---");
  Add(&rows, "Base", "c", "----");
  Add(&rows, "S", "a", "x---");  // 1/2: lowered
  Add(&rows, "S", "b", "x---");  // 1: not
  Add(&rows, "S", "c", "----");  // Base has none
  const MethodStats s = ComputeMethodStats(rows, "sim", "gpd+uniform", {"Base", "S"})[1];
  EXPECT_EQ(SettingsLowered(s), 1);
}

TEST(ComputeMethodStats, APlacementIsASetting) {
  std::vector<OutcomeRow> rows;
  Add(&rows, "Base", "a", "-x", false, "robot", 0);
  Add(&rows, "Base", "a", "--", false, "robot", 1);
  const MethodStats s = ComputeMethodStats(rows, "robot", "gpd+uniform", {"Base"})[0];
  EXPECT_EQ(s.objects, 1);
  EXPECT_EQ(s.settings, 2);
  EXPECT_EQ(s.first_success, (std::vector<int>{2, 0}));
}

// The AUC counts pairs within a setting only, ties as a half, and skips one-sided settings.
TEST(ComputeBaseRanking, PairsWithinASettingOnly) {
  std::vector<OutcomeRow> rows;
  Add(&rows, "Base", "a", "x-s-");  // stable at ranks 0 and 2
  Add(&rows, "Base", "b", "----");  // no stable grasp: no pair
  Add(&rows, "Base", "c", "-x");    // one pair
  Add(&rows, "S", "a", "-x");       // another method: ignored
  const std::vector<double> p = {0.9, 0.8, 0.7, 0.7, 0.1, 0.1, 0.1, 0.1, 0.2, 0.6, 0.9, 0.1};
  for (size_t i = 0; i < rows.size(); ++i) rows[i].p = p[i];
  // b's grasps score above a's: a pooled AUC over all grasps would be lower.
  for (int i = 4; i < 8; ++i) rows[i].p = 0.95;
  const RankingStats r = ComputeBaseRanking(rows, "sim", "gpd+uniform");
  EXPECT_EQ(r.settings, 2);
  EXPECT_EQ(r.pairs, 5);
  // a: 0.9 beats 0.8 and 0.7; 0.7 loses to 0.8 and ties 0.7 → 2.5 of 4; c: 0.6 > 0.2 → 1 of 1.
  EXPECT_DOUBLE_EQ(r.auc, 3.5 / 5.0);
  EXPECT_TRUE(std::isnan(ComputeBaseRanking(rows, "robot", "gpd+uniform").auc));
}

// Bins of S's p against the judge, over Base's grasps only; the error weights each bin by its
// grasps.
TEST(ComputeBaseCalibration, BinsTheBaseGraspsAndWeightsTheError) {
  std::vector<OutcomeRow> rows;
  Add(&rows, "Base", "a", "s-s-");
  Add(&rows, "S", "a", "ssss");  // not Base: not counted
  const double p[] = {0.9, 0.95, 0.1, 1.0};
  for (int k = 0; k < 4; ++k) rows[k].p = p[k];
  const CalibrationStats c = ComputeBaseCalibration(rows, "sim", "gpd+uniform", 5);
  ASSERT_EQ(c.bins.size(), 5u);
  EXPECT_EQ(c.grasps, 4);
  EXPECT_EQ(c.bins[0].n, 1);  // p 0.1, stable
  EXPECT_EQ(c.bins[0].stable, 1);
  EXPECT_EQ(c.bins[4].n, 3);  // 0.9, 0.95 and p = 1 in the last bin; one of them stable
  EXPECT_EQ(c.bins[4].stable, 1);
  EXPECT_NEAR(c.bins[4].mean_p, 0.95, 1e-12);
  EXPECT_TRUE(std::isnan(c.bins[2].mean_p));
  // |0.1 − 1| · 1 + |0.95 − 1/3| · 3, over 4 grasps.
  EXPECT_NEAR(c.ece, (0.9 + 3.0 * (0.95 - 1.0 / 3.0)) / 4.0, 1e-12);
  EXPECT_EQ(ComputeBaseCalibration(rows, "robot", "gpd+uniform").grasps, 0);
  EXPECT_TRUE(std::isnan(ComputeBaseCalibration(rows, "robot", "gpd+uniform").ece));
}

TEST(ComputeJudgeStats, CountsAgreementAndDisagreementWithE) {
  std::vector<OutcomeRow> rows;
  Add(&rows, "Base", "a", "xx-t");
  rows[1].held_second = false;  // the votes disagree once
  rows[2].e_executable = true;  // E says yes, the judge no
  rows[3].hold_fraction = 0.6;
  const JudgeStats j = ComputeJudgeStats(rows);
  EXPECT_EQ(j.grasps, 4);
  EXPECT_EQ(j.votes_agree.k, 3);
  EXPECT_EQ(j.unanimous.k, 3);
  EXPECT_EQ(j.both_executable, 2);
  EXPECT_EQ(j.only_e, 1);
  EXPECT_EQ(j.only_judge, 0);
  EXPECT_EQ(j.neither, 1);
  EXPECT_EQ(j.verdicts.at("no_ik"), 2);
  EXPECT_EQ(j.hand_in_table.k, 1);
  EXPECT_EQ(j.hand_in_table.n, 4);
}

TEST(OutcomesCsv, RoundTripsAndNamesTheBadCell) {
  std::vector<OutcomeRow> rows;
  Add(&rows, "S+E", "a", "xht-", true, "robot", 2);
  rows[0].p = 0.123456789;
  rows[0].manipulability = 0.0712;
  const std::string dir = ::testing::TempDir() + "/outcomes_csv_test";
  std::filesystem::remove_all(dir);
  WriteOutcomesCsv(dir + "/outcomes.csv", rows);
  const std::vector<OutcomeRow> back = ReadOutcomesCsv(dir + "/outcomes.csv");
  ASSERT_EQ(back.size(), 4u);
  EXPECT_EQ(back[0].protocol, "robot");
  EXPECT_EQ(back[0].placement, 2);
  EXPECT_EQ(back[0].method, "S+E");
  EXPECT_EQ(back[0].p, 0.123456789);
  EXPECT_EQ(back[0].manipulability, 0.0712);
  EXPECT_TRUE(back[1].executable);
  EXPECT_FALSE(back[1].away_from_part);
  EXPECT_FALSE(back[1].hand_in_table);
  EXPECT_TRUE(back[2].hand_in_table);
  EXPECT_TRUE(back[2].held);
  EXPECT_FALSE(back[2].Stable());
  EXPECT_FALSE(back[3].held);

  std::string text = ReadFileToString(dir + "/outcomes.csv");
  text.replace(text.find(",S+E,0,"), 7, ",S+E,zero,");
  WriteFileAtomically(dir + "/bad.csv", text);
  try {
    ReadOutcomesCsv(dir + "/bad.csv");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv: line 2: column 7"), std::string::npos)
        << e.what();
  }
  // The stable column is made of held and hand_in_table: a file where it says otherwise is refused.
  text = ReadFileToString(dir + "/outcomes.csv");
  const size_t line4 = text.find(",S+E,2,");  // the hand-in-table row: stable 0, held 1
  ASSERT_NE(line4, std::string::npos);
  text.replace(text.find(",0,1,", line4), 5, ",1,1,");
  WriteFileAtomically(dir + "/bad.csv", text);
  try {
    ReadOutcomesCsv(dir + "/bad.csv");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv: line 4: column 10 (stable)"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace gf
