// The evaluation's numbers, tables and figures, from the judged grasps of RunEvaluate.
//
// Per method (over the evaluated objects):
// - stable rate and success rate (stable and executable) over all its grasps;
// - relative improvement per object: its stable rate over Base's on the same object (the paper's
//   Fig. 3); objects where Base has no stable grasp are left out of the ratio and counted apart;
// - execution failures: grasps the robot cannot execute (no IK, manipulability under threshold at
//   grasp or pre-grasp, or the table in the way; Fig. 4C);
// - handover success on objects with a part to avoid: stable, executable and off the part (Table
// I);
// - grasps until the first success, trying the method's grasps in rank order (Fig. 4E), and the
//   share of objects whose top-ranked grasp succeeds.
#pragma once

#include "evaluate/evaluate.h"

#include <string>
#include <vector>

namespace gf {

struct MethodStats {
  std::string method;
  int objects = 0;
  int grasps = 0;
  double stable_rate = 0.0;
  double success_rate = 0.0;
  double execution_failure_rate = 0.0;
  std::vector<double> relative_improvement;  // per object where Base has a stable grasp
  int objects_base_zero = 0;                 // objects where Base has none
  double median_relative_improvement = 0.0;  // NaN when no object qualifies
  int handover_grasps = 0;
  double handover_success_rate = 0.0;  // NaN without handover objects
  std::vector<int> first_success;      // per object: 1-based rank of the first success, 0: none
  double top1_success_rate = 0.0;
};

std::vector<MethodStats> ComputeMethodStats(const EvaluateSummary& summary);

double Median(std::vector<double> values);  // NaN for an empty list

// <output>/outcomes.csv: one line per judged grasp.
void WriteOutcomesCsv(const std::string& path, const std::vector<OutcomeRow>& rows);

struct ReportInputs {
  std::string output_dir;
  std::vector<std::string> learning_curves;  // train metrics.csv files to plot ("" entries skipped)
};

// Writes <output>/report.md (the tables and the paper's targets), tables.csv and the figures:
// relative_improvement.png (box plot per method), success.png (Base / S / S+E bars),
// first_success.png (histogram), learning_curve.png.
void WriteReport(const ReportInputs& inputs,
                 const EvaluateSummary& summary,
                 const std::vector<MethodStats>& stats);

}  // namespace gf
