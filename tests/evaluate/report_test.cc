#include "evaluate/report.h"

#include "core/file_utils.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

namespace gf {
namespace {

// rows for one (method, object): `outcomes` is a string of per-rank codes: 's' stable only,
// 'x' stable and executable, 'h' stable, executable and on the avoided part, '-' neither.
void Add(EvaluateSummary* summary,
         const std::string& method,
         const std::string& object,
         const std::string& outcomes,
         bool has_part = false) {
  for (size_t k = 0; k < outcomes.size(); ++k) {
    OutcomeRow row;
    row.method = method;
    row.object_id = object;
    row.rank = static_cast<int>(k);
    const char c = outcomes[k];
    row.stable = c != '-';
    row.executable = c == 'x' || c == 'h';
    row.away_from_part = c != 'h';
    row.has_part = has_part;
    summary->rows.push_back(row);
  }
}

TEST(ComputeMethodStats, RatiosFirstSuccessAndHandover) {
  EvaluateSummary summary;
  summary.methods = {"Base", "S"};
  Add(&summary, "Base", "a", "x---");  // 1/4 stable
  Add(&summary, "Base", "b", "--s-");  // 1/4 stable, never executable
  Add(&summary, "Base", "c", "----");  // none: left out of the ratios
  Add(&summary, "S", "a", "-xxx");     // 3/4 → ratio 3, first success at rank 2
  Add(&summary, "S", "b", "ss--");     // 2/4 → ratio 2, never succeeds
  Add(&summary, "S", "c", "xhh-", true);
  const std::vector<MethodStats> stats = ComputeMethodStats(summary);
  ASSERT_EQ(stats.size(), 2u);
  const MethodStats& s = stats[1];
  EXPECT_EQ(s.method, "S");
  EXPECT_EQ(s.objects, 3);
  EXPECT_EQ(s.grasps, 12);
  EXPECT_DOUBLE_EQ(s.stable_rate, 8.0 / 12);
  EXPECT_DOUBLE_EQ(s.success_rate, 6.0 / 12);
  EXPECT_DOUBLE_EQ(s.execution_failure_rate, 6.0 / 12);
  EXPECT_EQ(s.relative_improvement, (std::vector<double>{3.0, 2.0}));
  EXPECT_EQ(s.objects_base_zero, 1);
  EXPECT_DOUBLE_EQ(s.median_relative_improvement, 2.5);
  EXPECT_EQ(s.first_success, (std::vector<int>{2, 0, 1}));
  EXPECT_DOUBLE_EQ(s.top1_success_rate, 1.0 / 3);
  EXPECT_EQ(s.handover_grasps, 4);
  EXPECT_DOUBLE_EQ(s.handover_success_rate, 0.25);  // only rank 0 of c is off the part
  EXPECT_TRUE(std::isnan(stats[0].handover_success_rate));
  EXPECT_DOUBLE_EQ(stats[0].median_relative_improvement, 1.0);
}

TEST(WriteReport, WritesTablesFiguresAndTargets) {
  EvaluateSummary summary;
  summary.methods = {"Base", "S", "S+E"};
  Add(&summary, "Base", "a", "x---");
  Add(&summary, "S", "a", "xxs-");
  Add(&summary, "S+E", "a", "xxx-");
  const std::string dir = ::testing::TempDir() + "/report_test";
  std::filesystem::remove_all(dir);
  ReportInputs inputs;
  inputs.output_dir = dir;
  WriteReport(inputs, summary, ComputeMethodStats(summary));
  for (const char* file : {"report.md",
                           "tables.csv",
                           "outcomes.csv",
                           "relative_improvement.png",
                           "success.png",
                           "first_success.png"}) {
    EXPECT_TRUE(FileExists(dir + "/" + file)) << file;
  }
  const std::string report = ReadFileToString(dir + "/report.md");
  EXPECT_NE(report.find("| S | 1 | 4 | 75.0 %"), std::string::npos) << report;
  EXPECT_NE(report.find("median relative improvement | 3.00 | >= 1.5 | yes"), std::string::npos)
      << report;
  EXPECT_EQ(ReadFileToString(dir + "/success.png").substr(1, 3), "PNG");
}

}  // namespace
}  // namespace gf
