#include "evaluate/report.h"

#include "core/file_utils.h"
#include "evaluate/report_stats.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace gf {
namespace {

// rows for one (protocol, method, object): per rank 'x' stable and executable, 's' stable only,
// '-' neither.
void Add(EvaluateSummary* summary,
         const std::string& protocol,
         const std::string& method,
         const std::string& outcomes) {
  for (size_t k = 0; k < outcomes.size(); ++k) {
    OutcomeRow row;
    row.protocol = protocol;
    row.sampler = "gpd+uniform";
    row.method = method;
    row.object_id = "a";
    row.category = "box";
    row.rank = static_cast<int>(k);
    row.initial_index = static_cast<int>(k);  // every method refines Base's grasp k
    row.held = row.held_second = outcomes[k] != '-';
    row.hold_fraction = row.held ? 1.0 : 0.0;
    row.executable = row.e_executable = outcomes[k] == 'x';
    row.verdict = row.executable ? "executable" : "no_ik";
    summary->rows.push_back(row);
  }
}

// Writes the report of `summary` into a fresh folder `name` under the test's temp dir; returns it.
std::string WriteReportIn(const std::string& name,
                          const EvaluateSummary& summary,
                          const std::string& robot_selection = "shared") {
  const std::string dir = ::testing::TempDir() + "/" + name;
  std::filesystem::remove_all(dir);
  ReportInputs inputs;
  inputs.output_dir = dir;
  inputs.robot_selection = robot_selection;
  WriteReport(inputs, summary);
  return dir;
}

TEST(WriteReport, BothProtocolsWithIntervalsAndThePapersNumbers) {
  EvaluateSummary summary;
  summary.methods = {"Base", "S", "S+E"};
  summary.robot_methods = {"Base", "S", "S+E"};
  Add(&summary, "sim", "Base", "x---");
  Add(&summary, "sim", "S", "xxs-");
  Add(&summary, "sim", "S+E", "xxx-");
  Add(&summary, "robot", "Base", "-s-x");
  Add(&summary, "robot", "S", "-xx-");
  Add(&summary, "robot", "S+E", "xxxx");
  // The method order of a summary read back from the file: Base first, then as first seen.
  const std::string order_dir = ::testing::TempDir() + "/report_order_test";
  std::filesystem::remove_all(order_dir);
  EvaluateSummary reversed;
  reversed.rows = {summary.rows.back(), summary.rows.front()};
  reversed.rows.insert(reversed.rows.begin(), summary.rows[12]);  // robot Base, after S+E
  std::swap(reversed.rows[0], reversed.rows[1]);
  WriteOutcomesCsv(order_dir + "/outcomes.csv", reversed.rows);
  EXPECT_EQ(SummaryFromOutcomes(order_dir).robot_methods,
            (std::vector<std::string>{"Base", "S+E"}));
  summary.objects.failed = {{"bowl_003", "observations/bowl_003.h5: no observation file"}};
  const std::string dir = WriteReportIn("report_test", summary);
  for (const char* file : {"report.md",
                           "tables.csv",
                           "outcomes.csv",
                           "relative_improvement_gpd_uniform.png",
                           "success.png",
                           "first_success.png"}) {
    EXPECT_TRUE(FileExists(dir + "/" + file)) << file;
  }
  const std::string report = ReadFileToString(dir + "/report.md");
  // sim: S holds 3 of 4 (Wilson 30.1–95.4 %), ratio 3 over Base.
  EXPECT_NE(report.find("| S | 1 | 4 | 75.0 % [30.1–95.4] (3/4) | 3.00"), std::string::npos)
      << report;
  // robot: the paper's success beside ours; S+E's first grasp succeeds.
  EXPECT_NE(report.find("| S+E | 1 | 4 | 100.0 % [51.0–100.0] (4/4) | 82 % |"), std::string::npos)
      << report;
  EXPECT_NE(report.find("42.8 % → 68.2 % → 82 %"), std::string::npos) << report;
  // Grasp by grasp against Base: sim S gains two stable grasps and loses none; robot S+E gains
  // three successes (Base's one success, grasp 3, it keeps).
  EXPECT_NE(report.find("| +2 / −0 (p 0.50) |\n"), std::string::npos) << report;
  EXPECT_NE(report.find("| +3 / −0 (p 0.25) |\n"), std::string::npos) << report;
  // S's calibration: the sim Base grasps all have p = 0 here, so one bin, its stable share 25 %.
  EXPECT_NE(report.find("0.0–0.2: 4, 0.00 → 25.0 %; 0.2–0.4: 0;"), std::string::npos) << report;
  EXPECT_NE(report.find("Expected calibration error **0.250** over 4 grasps"), std::string::npos)
      << report;
  // The robot protocol's text says how the methods' grasps were chosen.
  EXPECT_NE(report.find("each method refines them."), std::string::npos) << report;
  const std::string own =
      ReadFileToString(WriteReportIn("report_own_test", summary, "own") + "/report.md");
  EXPECT_NE(own.find("by the product of its classifiers (`--robot_selection own`"),
            std::string::npos)
      << own;
  // No S+E+H here, so no line for what adding H does.
  EXPECT_EQ(report.find("Adding H, grasp by grasp"), std::string::npos) << report;
  EXPECT_NE(report.find("Two independent votes of the same grasps agree on **100.0 %"),
            std::string::npos)
      << report;
  EXPECT_NE(report.find("bowl_003: observations/bowl_003.h5"), std::string::npos) << report;
  // S's order of the Base grasps: sim Base "x---" has 3 pairs in one setting.
  EXPECT_NE(report.find("within a setting: AUC **"), std::string::npos) << report;
  EXPECT_NE(report.find("over 3 (stable, unstable) pairs of 1 settings"), std::string::npos)
      << report;
  EXPECT_EQ(ReadFileToString(dir + "/success.png").substr(1, 3), "PNG");
}

// What adding H changes, grasp by grasp against S+E on the same base grasps.
TEST(WriteReport, AddingHIsComparedWithSEGraspByGrasp) {
  EvaluateSummary summary;
  summary.methods = {"Base", "S+E", "S+E+H"};
  summary.robot_methods = {"Base", "S+E", "S+E+H"};
  Add(&summary, "sim", "Base", "----");
  Add(&summary, "sim", "S+E", "xxs-");
  Add(&summary, "sim", "S+E+H", "x-sx");
  Add(&summary, "robot", "Base", "--");
  Add(&summary, "robot", "S+E", "xs");
  Add(&summary, "robot", "S+E+H", "sx");
  const std::string report =
      ReadFileToString(WriteReportIn("report_composition_test", summary) + "/report.md");
  // sim (stable): grasp 1 lost, grasp 3 gained; robot (success): grasp 0 lost, grasp 1 gained.
  EXPECT_NE(report.find("stable gained 1, lost 1 of 4 (McNemar p 1.00)"), std::string::npos)
      << report;
  EXPECT_NE(report.find("success gained 1, lost 1 of 2 (McNemar p 1.00)"), std::string::npos)
      << report;
}

TEST(WriteReport, NumbersComeFromTheOutcomesFile) {
  EvaluateSummary summary;
  summary.methods = {"Base"};
  Add(&summary, "sim", "Base", "xx");
  const std::string dir = WriteReportIn("report_from_file_test", summary);
  // Edit the file by hand and rebuild the report from it alone: the tables follow the file.
  std::string csv = ReadFileToString(dir + "/outcomes.csv");
  const size_t last = csv.rfind("\nsim,");
  csv = csv.substr(0, last + 1);  // drop the second grasp
  WriteFileAtomically(dir + "/outcomes.csv", csv);
  const EvaluateSummary from_file = SummaryFromOutcomes(dir);  // gf-evaluate --report_only
  EXPECT_EQ(from_file.methods, std::vector<std::string>{"Base"});
  EXPECT_TRUE(from_file.robot_methods.empty());
  ReportInputs inputs;
  inputs.output_dir = dir;
  WriteReportFromOutcomes(inputs, from_file);
  const std::string report = ReadFileToString(dir + "/report.md");
  EXPECT_NE(report.find("| Base | 1 | 1 | 100.0 %"), std::string::npos) << report;
}

}  // namespace
}  // namespace gf
