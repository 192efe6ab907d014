// The evaluation's report: <output>/report.md with the tables of both protocols beside the paper's
// numbers, tables.csv, and the figures — relative_improvement_<sampler>.png (box plots per method,
// Fig. 3), success.png (robot protocol success with 95 % intervals, Fig. 4), first_success.png
// (grasps until the first success, Fig. 4E) and learning_curve.png.
//
// Every number is computed from <output>/outcomes.csv, read back after it is written
// (evaluate/report_stats.h), so the report and the file cannot disagree.
#pragma once

#include "evaluate/evaluate.h"

#include <string>
#include <vector>

namespace gf {

struct ReportInputs {
  std::string output_dir;
  std::vector<std::string> learning_curves;  // train metrics.csv files to plot ("" entries skipped)
  int votes = 5;                             // the judge's trials per vote, for the text
  bool self_agreement = true;
  std::string robot_selection = "shared";  // EvaluateOptions::robot_selection, for the text
};

// Writes outcomes.csv from the summary's rows, then the report from that file.
void WriteReport(const ReportInputs& inputs, const EvaluateSummary& summary);

// The report of <output>/outcomes.csv alone: `methods` and `robot_methods` in the summary give the
// row order; failed objects are listed from the summary.
void WriteReportFromOutcomes(const ReportInputs& inputs, const EvaluateSummary& summary);

// gf-evaluate --report_only: the summary an existing <output>/outcomes.csv implies (its methods in
// first-seen order per protocol, Base first; no failed objects, no renders), for
// WriteReportFromOutcomes. Throws InputError for a missing or malformed file.
EvaluateSummary SummaryFromOutcomes(const std::string& output_dir);

}  // namespace gf
