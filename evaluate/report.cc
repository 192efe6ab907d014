#include "evaluate/report.h"

#include "core/file_utils.h"
#include "core/png_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <set>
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

const MethodStats* Find(const std::vector<MethodStats>& stats, const std::string& method) {
  for (const MethodStats& s : stats) {
    if (s.method == method) return &s;
  }
  return nullptr;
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
    for (size_t i = 0; i < names.size() && std::getline(row, cell, ','); ++i) {
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      columns[names[i]].push_back(end != cell.c_str() ? v : kNaN);
    }
  }
  return columns;
}

}  // namespace

double Median(std::vector<double> values) {
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

std::vector<MethodStats> ComputeMethodStats(const EvaluateSummary& summary) {
  // rows by (method, object), in rank order.
  std::map<std::string, std::map<std::string, std::vector<const OutcomeRow*>>> by_method;
  for (const OutcomeRow& row : summary.rows) by_method[row.method][row.object_id].push_back(&row);
  for (auto& [method, objects] : by_method) {
    for (auto& [id, rows] : objects) {
      std::sort(rows.begin(), rows.end(), [](const OutcomeRow* a, const OutcomeRow* b) {
        return a->rank < b->rank;
      });
    }
  }
  const auto stable_rate = [](const std::vector<const OutcomeRow*>& rows) {
    int stable = 0;
    for (const OutcomeRow* r : rows) stable += r->stable;
    return rows.empty() ? 0.0 : static_cast<double>(stable) / rows.size();
  };
  std::vector<MethodStats> stats;
  for (const std::string& method : summary.methods) {
    MethodStats s;
    s.method = method;
    int stable = 0, success = 0, failures = 0, handover_ok = 0, top1 = 0;
    for (const auto& [id, rows] : by_method[method]) {
      ++s.objects;
      int first = 0;
      for (const OutcomeRow* r : rows) {
        ++s.grasps;
        stable += r->stable;
        success += r->stable && r->executable;
        failures += !r->executable;
        if (r->has_part) {
          ++s.handover_grasps;
          handover_ok += r->stable && r->executable && r->away_from_part;
        }
        if (first == 0 && r->stable && r->executable) first = r->rank + 1;
      }
      s.first_success.push_back(first);
      top1 += first == 1;
      const auto base = by_method["Base"].find(id);
      if (base != by_method["Base"].end()) {
        const double base_rate = stable_rate(base->second);
        if (base_rate > 0) {
          s.relative_improvement.push_back(stable_rate(rows) / base_rate);
        } else {
          ++s.objects_base_zero;
        }
      }
    }
    if (s.grasps > 0) {
      s.stable_rate = static_cast<double>(stable) / s.grasps;
      s.success_rate = static_cast<double>(success) / s.grasps;
      s.execution_failure_rate = static_cast<double>(failures) / s.grasps;
    }
    s.handover_success_rate =
        s.handover_grasps > 0 ? static_cast<double>(handover_ok) / s.handover_grasps : kNaN;
    s.top1_success_rate = s.objects > 0 ? static_cast<double>(top1) / s.objects : kNaN;
    s.median_relative_improvement = Median(s.relative_improvement);
    stats.push_back(s);
  }
  return stats;
}

void WriteOutcomesCsv(const std::string& path, const std::vector<OutcomeRow>& rows) {
  std::ostringstream out;
  out << "object,category,method,rank,initial_index,p,stable,executable,away_from_part,"
         "has_part\n";
  for (const OutcomeRow& r : rows) {
    out << r.object_id << ',' << r.category << ',' << r.method << ',' << r.rank << ','
        << r.initial_index << ',' << r.p << ',' << r.stable << ',' << r.executable << ','
        << r.away_from_part << ',' << r.has_part << '\n';
  }
  WriteFileAtomically(path, out.str());
}

namespace {

std::string Tables(const EvaluateSummary& summary, const std::vector<MethodStats>& stats) {
  std::ostringstream md;
  md << "| method | objects | grasps | stable | median relative improvement (objects) | "
        "execution failures | stable + executable | handover success | top-1 success | "
        "mean grasps to first success |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const MethodStats& s : stats) {
    double first_sum = 0;
    int first_count = 0;
    for (int f : s.first_success) {
      if (f > 0) first_sum += f, ++first_count;
    }
    md << "| " << s.method << " | " << s.objects << " | " << s.grasps << " | "
       << Percent(s.stable_rate) << " | " << Number(s.median_relative_improvement) << " ("
       << s.relative_improvement.size() << ") | " << Percent(s.execution_failure_rate) << " | "
       << Percent(s.success_rate) << " | " << Percent(s.handover_success_rate) << " | "
       << Percent(s.top1_success_rate) << " | "
       << (first_count ? Number(first_sum / first_count, 1) : std::string("–")) << " ("
       << s.objects - first_count << " never) |\n";
  }
  if (!summary.objects.failed.empty()) {
    md << "\nObjects that failed:\n";
    for (const auto& [id, reason] : summary.objects.failed)
      md << "- " << id << ": " << reason << "\n";
  }
  return md.str();
}

// The paper's comparisons as target checks: what, measured, target, met.
std::string Targets(const std::vector<MethodStats>& stats) {
  std::ostringstream md;
  md << "| comparison | measured | target | met |\n|---|---|---|---|\n";
  const auto row = [&](const std::string& what,
                       const std::string& measured,
                       const std::string& target,
                       bool known,
                       bool met) {
    md << "| " << what << " | " << measured << " | " << target << " | "
       << (known ? (met ? "yes" : "**no**") : "–") << " |\n";
  };
  const MethodStats* s = Find(stats, "S");
  const MethodStats* se = Find(stats, "S+E");
  const MethodStats* seh = Find(stats, "S+E+H");
  const MethodStats* mh = Find(stats, "MH");
  const MethodStats* standard = Find(stats, "S-standard");
  if (s) {
    row("GraspFlow S: median relative improvement",
        Number(s->median_relative_improvement),
        ">= 1.5",
        std::isfinite(s->median_relative_improvement),
        s->median_relative_improvement >= 1.5);
  }
  if (s && standard) {
    row("robust beats standard (stable rate, S)",
        Percent(s->stable_rate) + " vs " + Percent(standard->stable_rate),
        "robust > standard",
        true,
        s->stable_rate > standard->stable_rate);
  }
  if (s && mh) {
    row("GraspFlow beats MH at equal compute (stable rate)",
        Percent(s->stable_rate) + " vs " + Percent(mh->stable_rate),
        "S > MH",
        true,
        s->stable_rate > mh->stable_rate);
  }
  if (s && se) {
    const double ratio = se->execution_failure_rate > 0
                             ? s->execution_failure_rate / se->execution_failure_rate
                             : std::numeric_limits<double>::infinity();
    row("S+E cuts execution failures (S / S+E)",
        Percent(s->execution_failure_rate) + " / " + Percent(se->execution_failure_rate),
        ">= 3x fewer",
        s->grasps > 0,
        ratio >= 3.0);
  }
  if (se && seh) {
    const double gain = seh->handover_success_rate - se->handover_success_rate;
    row("S+E+H adds handover success (hammers, spatulas)",
        Percent(seh->handover_success_rate) + " vs " + Percent(se->handover_success_rate),
        ">= +20 points",
        std::isfinite(gain),
        gain >= 0.20);
  }
  const MethodStats* best = seh ? seh : (se ? se : s);
  if (best) {
    row("top-ranked grasp succeeds (" + best->method + ")",
        Percent(best->top1_success_rate),
        ">= 90 %",
        std::isfinite(best->top1_success_rate),
        best->top1_success_rate >= 0.9);
  }
  return md.str();
}

// The palette of the line plots, one colour per method (Base grey first).
constexpr uint32_t kSeriesColors[] = {
    0x7f7f7f, 0x1f77b4, 0xff7f0e, 0x2ca02c, 0xd62728, 0x9467bd, 0x8c564b, 0xe377c2};

// tables.csv: one line per method, the numbers of the report's tables.
void WriteTablesCsv(const std::string& path, const std::vector<MethodStats>& stats) {
  std::ostringstream csv;
  csv << "method,objects,grasps,stable_rate,success_rate,execution_failure_rate,"
         "median_relative_improvement,objects_with_ratio,objects_base_zero,handover_grasps,"
         "handover_success_rate,top1_success_rate\n";
  for (const MethodStats& s : stats) {
    csv << s.method << ',' << s.objects << ',' << s.grasps << ',' << s.stable_rate << ','
        << s.success_rate << ',' << s.execution_failure_rate << ',' << s.median_relative_improvement
        << ',' << s.relative_improvement.size() << ',' << s.objects_base_zero << ','
        << s.handover_grasps << ',' << s.handover_success_rate << ',' << s.top1_success_rate
        << '\n';
  }
  WriteFileAtomically(path, csv.str());
}

// The paper's figures: relative improvement per object (box plot), success rate (bars) and the
// share of objects succeeded within the first k grasps (lines).
void WriteFigures(const std::string& dir, const std::vector<MethodStats>& stats) {
  BoxPlot box;
  box.title = "Relative improvement per object";
  box.y_label = "stable rate / base stable rate";
  for (const MethodStats& s : stats) {
    if (s.method != "Base") box.groups.push_back({s.method, s.relative_improvement});
  }
  box.reference_line = 1.0;
  WritePng(dir + "/relative_improvement.png", RenderBoxPlot(box));

  BarChart bars;
  bars.title = "Success rate (stable and executable)";
  bars.y_label = "share of grasps";
  for (const char* m : {"Base", "S", "S+E", "S+E+H"}) {
    if (const MethodStats* s = Find(stats, m)) {
      bars.categories.push_back(m);
      bars.values.push_back(s->success_rate);
    }
  }
  WritePng(dir + "/success.png", RenderBarChart(bars));

  int max_rank = 1;
  for (const MethodStats& s : stats) {
    for (int f : s.first_success) max_rank = std::max(max_rank, f);
  }
  LinePlot first;
  first.title = "Grasps until the first success";
  first.x_label = "grasps tried in rank order";
  first.y_label = "share of objects succeeded";
  first.y_min = 0.0, first.y_max = 1.0;
  for (size_t m = 0; m < stats.size(); ++m) {
    PlotSeries series;
    series.name = stats[m].method;
    series.rgb = kSeriesColors[m % 8];
    for (int k = 1; k <= max_rank; ++k) {
      int done = 0;
      for (int f : stats[m].first_success) done += f > 0 && f <= k;
      series.x.push_back(k);
      series.y.push_back(stats[m].objects ? static_cast<double>(done) / stats[m].objects : 0.0);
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

// report.md: what was judged and how, the tables, the paper's targets, the figures and renders.
std::string ReportMarkdown(const EvaluateSummary& summary,
                           const std::vector<MethodStats>& stats,
                           bool with_curves) {
  std::ostringstream md;
  md << "# GraspFlow evaluation\n\n"
     << "Every grasp below was judged by the ground truth, not by a classifier: the datagen Bullet "
        "trial (stable), the exact Panda IK search with the table and the manipulability threshold "
        "(executable) and the mesh's part labels (handover: the closing volume off the handle). "
        "All methods refine the same base grasps per object. `outcomes.csv` has every judged "
        "grasp, `tables.csv` the numbers below.\n\n"
     << "## Methods\n\n"
     << Tables(summary, stats) << "\n"
     << "## The paper's comparisons\n\n"
     << Targets(stats) << "\n"
     << "## Figures\n\n"
     << "![relative improvement](relative_improvement.png)\n\n![success](success.png)\n\n"
     << "![first success](first_success.png)\n\n";
  if (with_curves) md << "![learning curve](learning_curve.png)\n\n";
  if (!summary.renders.empty()) {
    md << "## Grasps on the observed clouds\n\nLeft: Base's top grasps (red); right: the same "
          "object's top grasps after GraspFlow (green), seen along the first camera.\n\n";
    for (const std::string& render : summary.renders)
      md << "![" << render << "](" << render << ")\n\n";
  }
  md << "Wall time: " << Number(summary.seconds, 1) << " s.\n";
  return md.str();
}

}  // namespace

void WriteReport(const ReportInputs& inputs,
                 const EvaluateSummary& summary,
                 const std::vector<MethodStats>& stats) {
  const std::string& dir = inputs.output_dir;
  CreateDirectories(dir);
  WriteOutcomesCsv(dir + "/outcomes.csv", summary.rows);
  WriteTablesCsv(dir + "/tables.csv", stats);
  WriteFigures(dir, stats);
  const bool with_curves = WriteLearningCurves(dir + "/learning_curve.png", inputs.learning_curves);
  WriteFileAtomically(dir + "/report.md", ReportMarkdown(summary, stats, with_curves));
}

}  // namespace gf
