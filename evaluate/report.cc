#include "evaluate/report.h"

#include "core/file_utils.h"
#include "core/png_plot.h"
#include "evaluate/report_stats.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

namespace gf {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Percent(double fraction) {
  if (!std::isfinite(fraction)) return "–";
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.1f %%", 100.0 * fraction);
  return buffer;
}

std::string Number(double value, int decimals = 2) {
  if (!std::isfinite(value)) return "–";
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
  return buffer;
}

// "46.4 % [42.1–50.8] (186/400)": the rate, its 95 % interval and the counts behind it.
std::string RateText(const Rate& r) {
  if (r.n == 0) return "–";
  char buffer[96];
  std::snprintf(buffer,
                sizeof(buffer),
                "%.1f %% [%.1f–%.1f] (%d/%d)",
                100.0 * r.value(),
                100.0 * r.low(),
                100.0 * r.high(),
                r.k,
                r.n);
  return buffer;
}

const MethodStats* Find(const std::vector<MethodStats>& stats, const std::string& method) {
  for (const MethodStats& s : stats) {
    if (s.method == method) return &s;
  }
  return nullptr;
}

// The paper's real-robot numbers (Fig. 4, Table I; 60 trials on 20 household objects).
struct PaperRobot {
  const char* success;
  const char* execution_errors;
};
PaperRobot PaperRobotNumbers(const std::string& method) {
  if (method == "Base") return {"42.8 %", "–"};
  if (method == "S") return {"68.2 %", "7.35 %"};
  if (method == "S+E") return {"82 %", "1.3 %"};
  return {"–", "–"};
}

std::string FileSafe(std::string name) {
  std::replace(name.begin(), name.end(), '+', '_');
  return name;
}

// Reads a train metrics.csv (header line, then numbers) into columns by header name.
std::map<std::string, std::vector<double>> ReadCsvColumns(const std::string& path) {
  std::map<std::string, std::vector<double>> columns;
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return columns;
  std::vector<std::string> names;
  std::stringstream header(line);
  for (std::string name; std::getline(header, name, ',');) names.push_back(name);
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string cell;
    for (size_t i = 0; i < names.size() && std::getline(row, cell, ',');) {
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      columns[names[i++]].push_back(end != cell.c_str() ? v : kNaN);
    }
  }
  return columns;
}

std::string JudgeSection(const ReportInputs& inputs, const JudgeStats& j) {
  std::ostringstream md;
  md << "## The judge\n\n"
     << "- **Stable** is held with the hand clear of the table. **Held** is a vote of "
     << inputs.votes
     << " Bullet trials at small jitters of the grasp (0.5 mm, 0.5° about the TCP by default); "
        "held when at least half hold. ";
  if (inputs.self_agreement) {
    md << "Two independent votes of the same grasps agree on **" << RateText(j.votes_agree)
       << "**.";
  } else {
    md << "(No second vote was taken: --self_agreement false.)";
  }
  md << " The trials of a vote were unanimous for " << RateText(j.unanimous) << ".\n"
     << "- **Executable** is the execution judge's (KDL IK from several seeds within the joint "
        "limits, FCL collisions of every link and the open hand with the table and the object's "
        "mesh at the grasp, along the straight approach and at the pre-grasp 10 cm back; no code "
        "shared with E): "
     << RateText(j.judge_executable) << " of all judged grasps. Verdicts:";
  for (const auto& [verdict, count] : j.verdicts) md << " " << verdict << " " << count << ";";
  md << " median manipulability of the executable grasps " << Number(j.median_manipulability, 3)
     << " (reported, not a criterion).\n"
     << "- **Hand in the table**: the open hand's boxes, with no arm, reach into the table at "
        "the grasp or on the straight approach from the pre-grasp for "
     << RateText(j.hand_in_table)
     << " of all judged grasps. The trial has no table, so such a grasp can hold there, but no "
        "hand takes it on this table: it is not stable (the paper's simulated evaluation fails "
        "it as a table collision). The tables give the held rate beside the stable rate.\n"
     << "- **E against the judge** (" << j.grasps << " grasps): both executable "
     << j.both_executable << ", neither " << j.neither << ", E yes but the judge no **" << j.only_e
     << "**, the judge yes but E no **" << j.only_judge << "**.\n\n";
  return md.str();
}

// One line on how S orders the Base grasps of a protocol and sampler.
std::string RankingLine(const std::vector<OutcomeRow>& rows,
                        const std::string& protocol,
                        const std::string& sampler) {
  const RankingStats r = ComputeBaseRanking(rows, protocol, sampler);
  std::ostringstream md;
  md << "S's order of the Base grasps against the judge, within a setting: AUC **"
     << Number(r.auc, 3) << "** over " << r.pairs << " (stable, unstable) pairs of " << r.settings
     << " settings (0.5 is chance"
     << (protocol == "robot" ? "; among the top grasps S chose, so a narrower range" : "")
     << ").\n\n";
  return md.str();
}

std::string PValue(double p) { return p < 0.001 ? "< 0.001" : Number(p, p < 0.01 ? 3 : 2); }

// "+g / −l (p 0.03)": the grasps a method gained and lost against Base's (ComparePaired).
std::string PairedText(const MethodStats& s) {
  if (s.method == "Base" || s.against_base.pairs == 0) return "–";
  std::ostringstream text;
  text << '+' << s.against_base.gained << " / −" << s.against_base.lost << " (p "
       << PValue(s.against_base.p) << ")";
  return text.str();
}

// S's reliability on the Base grasps: per bin of p, the grasps, their mean p and the share the
// judge found stable.
std::string CalibrationLine(const std::vector<OutcomeRow>& rows,
                            const std::string& protocol,
                            const std::string& sampler) {
  const CalibrationStats c = ComputeBaseCalibration(rows, protocol, sampler);
  if (c.grasps == 0) return "";
  std::ostringstream md;
  md << "S's calibration on the Base grasps (p bin: grasps, mean p → stable share):";
  const int count = static_cast<int>(c.bins.size());
  for (int b = 0; b < count; ++b) {
    const CalibrationBin& bin = c.bins[b];
    md << (b ? ";" : "") << ' ' << Number(double(b) / count, 1) << "–"
       << Number(double(b + 1) / count, 1) << ": " << bin.n;
    if (bin.n > 0) md << ", " << Number(bin.mean_p) << " → " << Percent(double(bin.stable) / bin.n);
  }
  md << ". Expected calibration error **" << Number(c.ece, 3) << "** over " << c.grasps
     << " grasps (0 is calibrated; the flow multiplies the classifiers' probabilities).\n\n";
  return md.str();
}

// What adding H costs or buys, grasp by grasp (issue 21: composing classifiers must keep what
// each one gives). S+E+H runs S+E on objects without a part to avoid, so the pairs differ only
// on objects with one.
std::string CompositionLine(const std::vector<OutcomeRow>& rows,
                            const std::string& protocol,
                            const std::string& sampler,
                            const std::vector<std::string>& methods) {
  const auto has = [&](const char* m) {
    return std::find(methods.begin(), methods.end(), m) != methods.end();
  };
  if (!has("S+E") || !has("S+E+H")) return "";
  const PairedChange c = ComparePaired(rows, protocol, sampler, "S+E+H", "S+E");
  std::ostringstream md;
  md << "Adding H, grasp by grasp (S+E+H against S+E on the same base grasps; they differ only on "
        "objects with a part to avoid): "
     << (protocol == "robot" ? "success" : "stable") << " gained " << c.gained << ", lost "
     << c.lost << " of " << c.pairs << " (McNemar p " << PValue(c.p) << ").\n\n";
  return md.str();
}

std::string SimTable(const std::vector<MethodStats>& stats) {
  std::ostringstream md;
  md << "| method | objects | grasps | stable [95 % CI] (k/n) | median relative improvement "
        "(settings) | held by the trial, hand in the table or not [95 % CI] | "
        "stable + executable [95 % CI] | execution failures | against Base, grasp by grasp: "
        "stable gained / lost (McNemar p) |\n"
        "|---|---|---|---|---|---|---|---|---|\n";
  for (const MethodStats& s : stats) {
    md << "| " << s.method << " | " << s.objects << " | " << s.stable.n << " | "
       << RateText(s.stable) << " | " << Number(s.median_relative_improvement) << " ("
       << s.relative_improvement.size() << "; " << s.settings_base_zero << " with no stable Base; "
       << "lower on " << SettingsLowered(s) << ") | " << RateText(s.held) << " | "
       << RateText(s.success) << " | " << Percent(s.execution_failure.value()) << " | "
       << PairedText(s) << " |\n";
  }
  return md.str();
}

std::string RobotTable(const std::vector<MethodStats>& stats) {
  std::ostringstream md;
  md << "| method | placements | grasps | success: stable + executable [95 % CI] (k/n) | paper | "
        "execution failures [95 % CI] | paper | stable | held | top-ranked grasp succeeds | mean "
        "grasps to first success (never) | handover success (hammers, spatulas) | against "
        "Base, grasp by grasp: success gained / lost (McNemar p) |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const MethodStats& s : stats) {
    const PaperRobot paper = PaperRobotNumbers(s.method);
    int never = 0;
    for (int f : s.first_success) never += f == 0;
    md << "| " << s.method << " | " << s.settings << " | " << s.success.n << " | "
       << RateText(s.success) << " | " << paper.success << " | " << RateText(s.execution_failure)
       << " | " << paper.execution_errors << " | " << Percent(s.stable.value()) << " | "
       << Percent(s.held.value()) << " | " << RateText(s.top1) << " | "
       << Number(s.mean_first_success, 1) << " (" << never << ") | " << RateText(s.handover)
       << " | " << PairedText(s) << " |\n";
  }
  return md.str();
}

// The paper's comparisons as checks: what, measured, the paper's number or direction, met.
std::string Comparisons(const std::vector<MethodStats>& sim,
                        const std::vector<MethodStats>& robot) {
  std::ostringstream md;
  md << "| comparison | measured | paper | met |\n|---|---|---|---|\n";
  const auto row = [&](const std::string& what,
                       const std::string& measured,
                       const std::string& paper,
                       bool known,
                       bool met) {
    md << "| " << what << " | " << measured << " | " << paper << " | "
       << (known ? (met ? "yes" : "**no**") : "–") << " |\n";
  };
  const MethodStats* s = Find(sim, "S");
  const MethodStats* mh = Find(sim, "MH");
  const MethodStats* standard = Find(sim, "S-standard");
  if (s) {
    row("sim, " + s->sampler + ": GraspFlow S, median relative improvement",
        Number(s->median_relative_improvement),
        ">= 1.5 (Fig. 3, as read by this project)",
        std::isfinite(s->median_relative_improvement),
        s->median_relative_improvement >= 1.5);
  }
  if (s && standard) {
    row("sim: robust beats standard (stable rate, S)",
        Percent(s->stable.value()) + " vs " + Percent(standard->stable.value()),
        "robust > standard",
        true,
        s->stable.value() > standard->stable.value());
  }
  if (s && mh) {
    row("sim: GraspFlow beats MH at equal compute (stable rate)",
        Percent(s->stable.value()) + " vs " + Percent(mh->stable.value()),
        "S > MH",
        true,
        s->stable.value() > mh->stable.value());
  }
  const MethodStats* base = Find(robot, "Base");
  const MethodStats* rs = Find(robot, "S");
  const MethodStats* rse = Find(robot, "S+E");
  const MethodStats* rseh = Find(robot, "S+E+H");
  if (base && rs && rse) {
    // Met when S+E's success is above Base's beyond both 95 % intervals (the paper's gain is 39
    // points; ours must at least be more than noise).
    row("robot: success Base → S → S+E (met: S+E above Base beyond both 95 % intervals)",
        Percent(base->success.value()) + " → " + Percent(rs->success.value()) + " → " +
            Percent(rse->success.value()),
        "42.8 % → 68.2 % → 82 %",
        base->success.n > 0 && rse->success.n > 0,
        rse->success.low() > base->success.high());
  }
  if (rs && rse) {
    row("robot: execution failures S → S+E",
        Percent(rs->execution_failure.value()) + " → " + Percent(rse->execution_failure.value()),
        "7.35 % → 1.3 %",
        rs->execution_failure.n > 0,
        rse->execution_failure.value() * 3.0 <= rs->execution_failure.value());
  }
  if (rse && rseh) {
    const double gain = rseh->handover.value() - rse->handover.value();
    row("robot: S+E+H adds handover success (hammers, spatulas)",
        Percent(rseh->handover.value()) + " vs " + Percent(rse->handover.value()),
        "up to +33 %",
        std::isfinite(gain),
        gain >= 0.2);
  }
  const MethodStats* best = rseh ? rseh : (rse ? rse : rs);
  if (best) {
    row("robot: the first grasp succeeds (" + best->method + ")",
        RateText(best->top1),
        "94 %",
        best->top1.n > 0,
        best->top1.value() >= 0.9);
  }
  return md.str();
}

// The palette of the line plots, one colour per method (Base grey first).
constexpr uint32_t kSeriesColors[] = {
    0x7f7f7f, 0x1f77b4, 0xff7f0e, 0x2ca02c, 0xd62728, 0x9467bd, 0x8c564b, 0xe377c2};

void WriteTablesCsv(const std::string& path, const std::vector<MethodStats>& all) {
  std::ostringstream csv;
  csv << "protocol,sampler,method,objects,settings,grasps,stable,stable_low,stable_high,success_k,"
         "success_rate,success_low,success_high,execution_failure_rate,"
         "median_relative_improvement,settings_with_ratio,settings_base_zero,handover_k,"
         "handover_n,handover_rate,top1_k,top1_n,mean_first_success,held_k,held_rate,"
         "paired_with_base,gained_vs_base,lost_vs_base,paired_p\n";
  for (const MethodStats& s : all) {
    csv << s.protocol << ',' << s.sampler << ',' << s.method << ',' << s.objects << ','
        << s.settings << ',' << s.stable.n << ',' << s.stable.value() << ',' << s.stable.low()
        << ',' << s.stable.high() << ',' << s.success.k << ',' << s.success.value() << ','
        << s.success.low() << ',' << s.success.high() << ',' << s.execution_failure.value() << ','
        << s.median_relative_improvement << ',' << s.relative_improvement.size() << ','
        << s.settings_base_zero << ',' << s.handover.k << ',' << s.handover.n << ','
        << s.handover.value() << ',' << s.top1.k << ',' << s.top1.n << ',' << s.mean_first_success
        << ',' << s.held.k << ',' << s.held.value() << ',' << s.against_base.pairs << ','
        << s.against_base.gained << ',' << s.against_base.lost << ',' << s.against_base.p << '\n';
  }
  WriteFileAtomically(path, csv.str());
}

std::string RelativeImprovementFigure(const std::string& dir,
                                      const std::vector<MethodStats>& stats) {
  BoxPlot box;
  box.title = "Relative improvement per object, " + stats.front().sampler;
  box.y_label = "stable rate / base stable rate";
  for (const MethodStats& s : stats) {
    if (s.method != "Base") box.groups.push_back({s.method, s.relative_improvement});
  }
  box.reference_line = 1.0;
  const std::string name = "relative_improvement_" + FileSafe(stats.front().sampler) + ".png";
  WritePng(dir + "/" + name, RenderBoxPlot(box));
  return name;
}

void RobotFigures(const std::string& dir, const std::vector<MethodStats>& stats) {
  BarChart bars;
  bars.title = "Robot protocol: success (stable and executable)";
  bars.y_label = "share of grasps";
  for (const MethodStats& s : stats) {
    bars.categories.push_back(s.method);
    bars.values.push_back(s.success.n ? s.success.value() : 0.0);
  }
  WritePng(dir + "/success.png", RenderBarChart(bars));

  int max_rank = 1;
  for (const MethodStats& s : stats) {
    for (int f : s.first_success) max_rank = std::max(max_rank, f);
  }
  LinePlot first;
  first.title = "Grasps until the first success";
  first.x_label = "grasps tried in rank order";
  first.y_label = "share of placements succeeded";
  first.y_min = 0.0, first.y_max = 1.0;
  for (size_t m = 0; m < stats.size(); ++m) {
    PlotSeries series;
    series.name = stats[m].method;
    series.rgb = kSeriesColors[m % 8];
    for (int k = 1; k <= max_rank; ++k) {
      int done = 0;
      for (int f : stats[m].first_success) done += f > 0 && f <= k;
      series.x.push_back(k);
      series.y.push_back(stats[m].settings ? static_cast<double>(done) / stats[m].settings : 0.0);
    }
    first.series.push_back(series);
  }
  WriteLinePlotPng(dir + "/first_success.png", first);
}

// The classifiers' held-out balanced accuracy per epoch (robust, then standard) from their
// metrics CSVs; false when there was none to draw (no file is written then).
bool WriteLearningCurves(const std::string& path, const std::vector<std::string>& metrics_csvs) {
  LinePlot curves;
  curves.title = "Held-out balanced accuracy";
  curves.x_label = "epoch";
  curves.y_label = "balanced accuracy";
  for (size_t i = 0; i < metrics_csvs.size(); ++i) {
    if (metrics_csvs[i].empty()) continue;
    auto columns = ReadCsvColumns(metrics_csvs[i]);
    if (columns["epoch"].empty() || columns["balanced_accuracy"].empty()) continue;
    PlotSeries series;
    series.name = i == 0 ? "robust" : "standard";
    series.rgb = kSeriesColors[1 + i];
    series.x = columns["epoch"];
    series.y = columns["balanced_accuracy"];
    curves.series.push_back(series);
  }
  if (curves.series.empty()) return false;
  WriteLinePlotPng(path, curves);
  return true;
}

}  // namespace

void WriteReportFromOutcomes(const ReportInputs& inputs, const EvaluateSummary& summary) {
  const std::string& dir = inputs.output_dir;
  const std::vector<OutcomeRow> rows = ReadOutcomesCsv(dir + "/outcomes.csv");
  std::vector<MethodStats> all, first_sim, robot;
  std::ostringstream sim_md, robot_md;
  for (const auto& [protocol, sampler] : ProtocolSamplers(rows)) {
    const bool is_sim = protocol == "sim";
    const std::vector<MethodStats> stats = ComputeMethodStats(
        rows, protocol, sampler, is_sim ? summary.methods : summary.robot_methods);
    all.insert(all.end(), stats.begin(), stats.end());
    if (is_sim) {
      if (first_sim.empty()) first_sim = stats;
      const std::string figure = RelativeImprovementFigure(dir, stats);
      sim_md << "### Base sampler " << sampler << "\n\n"
             << SimTable(stats) << "\n"
             << RankingLine(rows, protocol, sampler) << CalibrationLine(rows, protocol, sampler)
             << CompositionLine(rows, protocol, sampler, summary.methods)
             << "![relative improvement, " << sampler << "](" << figure << ")\n\n";
    } else {
      robot = stats;
      RobotFigures(dir, stats);
      robot_md << "Base sampler " << sampler << ".\n\n"
               << RobotTable(stats) << "\n"
               << RankingLine(rows, protocol, sampler) << CalibrationLine(rows, protocol, sampler)
               << CompositionLine(rows, protocol, sampler, summary.robot_methods)
               << "The paper's numbers are its real Panda's (60 trials on 20 household "
                  "objects); ours are this simulator's, judged as above.\n\n"
               << "![success](success.png)\n\n![first success](first_success.png)\n\n";
    }
  }
  WriteTablesCsv(dir + "/tables.csv", all);
  const bool with_curves = WriteLearningCurves(dir + "/learning_curve.png", inputs.learning_curves);

  std::ostringstream md;
  md << "# GraspFlow evaluation\n\n"
     << "Every grasp below was judged by the ground truth, never by a classifier; every number is "
        "computed from `outcomes.csv` (one line per judged grasp); `tables.csv` has the tables' "
        "numbers. Rates carry their 95 % Wilson interval and the counts behind them.\n\n"
     << JudgeSection(inputs, ComputeJudgeStats(rows));
  if (!sim_md.str().empty()) {
    md << "## Protocol sim (the paper's Fig. 3)\n\nEach object on the table in its own frame; "
          "every method refines the same base grasps; the relative improvement is a method's "
          "stable rate over Base's on the same object.\n\n"
       << sim_md.str();
  }
  if (!robot_md.str().empty()) {
    md << "## Protocol robot (the paper's Fig. 4 and Table I)\n\nEach object placed at random "
          "table poses in its stable resting poses, seen by the cameras in that pose; per "
       << (inputs.robot_selection == "own"
               ? "placement the best grasps by S of the sampler's are Base, and each method "
                 "refines its own best grasps of the same samples by the product of its "
                 "classifiers (`--robot_selection own`, as gf-refine --top picks them); the "
                 "grasp-by-grasp counts pair only the samples both methods picked. "
               : "placement the best grasps by S of the sampler's are Base, and each method "
                 "refines them. ")
       << "Success = stable and executable; grasps are tried in rank order.\n\n"
       << robot_md.str();
  }
  md << "## The paper's comparisons\n\n" << Comparisons(first_sim, robot) << "\n";
  if (with_curves) md << "![learning curve](learning_curve.png)\n\n";
  if (!summary.objects.failed.empty()) {
    md << "## Objects that failed\n\n";
    for (const auto& [id, reason] : summary.objects.failed)
      md << "- " << id << ": " << reason << "\n";
    md << "\n";
  }
  if (!summary.renders.empty()) {
    md << "## Grasps on the observed clouds\n\nLeft: Base's top grasps (red); right: the same "
          "object's top grasps after GraspFlow (green), seen along the first camera.\n\n";
    for (const std::string& render : summary.renders)
      md << "![" << render << "](" << render << ")\n\n";
  }
  md << "Wall time: " << Number(summary.seconds, 1) << " s.\n";
  WriteFileAtomically(dir + "/report.md", md.str());
}

EvaluateSummary SummaryFromOutcomes(const std::string& output_dir) {
  EvaluateSummary summary;
  summary.rows = ReadOutcomesCsv(output_dir + "/outcomes.csv");
  for (const OutcomeRow& r : summary.rows) {
    std::vector<std::string>& methods =
        r.protocol == "sim" ? summary.methods : summary.robot_methods;
    if (std::find(methods.begin(), methods.end(), r.method) == methods.end()) {
      methods.push_back(r.method);
    }
  }
  for (std::vector<std::string>* methods : {&summary.methods, &summary.robot_methods}) {
    const auto base = std::find(methods->begin(), methods->end(), "Base");
    if (base != methods->end()) std::rotate(methods->begin(), base, base + 1);
  }
  return summary;
}

void WriteReport(const ReportInputs& inputs, const EvaluateSummary& summary) {
  CreateDirectories(inputs.output_dir);
  WriteOutcomesCsv(inputs.output_dir + "/outcomes.csv", summary.rows);
  WriteReportFromOutcomes(inputs, summary);
}

}  // namespace gf
