#include "evaluate/flow_trace.h"

#include "core/file_utils.h"
#include "core/png_plot.h"
#include "evaluate/evaluate.h"
#include "evaluate/report_stats.h"

#include <spdlog/fmt/fmt.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

namespace gf {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const std::vector<std::string> kClassifiers = {"S", "E", "H"};

int ClassifierIndex(const TracedGrasp& t, const std::string& name) {
  const auto it = std::find(t.classifiers.begin(), t.classifiers.end(), name);
  return it == t.classifiers.end() ? -1 : static_cast<int>(it - t.classifiers.begin());
}

std::string OutcomeKey(const std::string& protocol,
                       const std::string& sampler,
                       int placement,
                       const std::string& object_id,
                       const std::string& method,
                       int initial_index) {
  return fmt::format(
      "{}|{}|{}|{}|{}|{}", protocol, sampler, placement, object_id, method, initial_index);
}

// Translation (m) and rotation (rad) between two grasp coordinates.
std::pair<double, double> Move(const Vector6d& a, const Vector6d& b) {
  const Eigen::Matrix3d Ra = GraspPose(a).topLeftCorner<3, 3>();
  const Eigen::Matrix3d Rb = GraspPose(b).topLeftCorner<3, 3>();
  const double c = std::clamp(((Ra.transpose() * Rb).trace() - 1.0) / 2.0, -1.0, 1.0);
  return {(a.head<3>() - b.head<3>()).norm(), std::acos(c)};
}

std::string Number(double value, int decimals = 2) {
  return std::isfinite(value) ? fmt::format("{:.{}f}", value, decimals) : "–";
}

std::string Share(int k, int n) {
  return n == 0 ? "–" : fmt::format("{:.1f} % ({}/{})", 100.0 * k / n, k, n);
}

// The per-step medians of one protocol and method.
struct StepStats {
  int grasps = 0;
  double logit[3] = {kNaN, kNaN, kNaN};
  double pull_t[3] = {kNaN, kNaN, kNaN};
  double pull_r[3] = {kNaN, kNaN, kNaN};
  double s_down_e_up = kNaN;    // share of grasps
  double s_below_start = kNaN;  // share of grasps
};

std::vector<StepStats> Steps(const std::vector<const TracedGrasp*>& group) {
  size_t entries = 0;
  for (const TracedGrasp* t : group) entries = std::max(entries, t->poses.size());
  std::vector<StepStats> out(entries);
  for (size_t j = 0; j < entries; ++j) {
    std::vector<double> logit[3], pull_t[3], pull_r[3];
    int n = 0, down_up = 0, below = 0, with_e = 0;
    for (const TracedGrasp* t : group) {
      if (j >= t->poses.size()) continue;
      ++n;
      for (int k = 0; k < 3; ++k) {
        const int c = ClassifierIndex(*t, kClassifiers[k]);
        if (c < 0) continue;
        logit[k].push_back(t->logits[j][c]);
        if (std::isfinite(t->pull_t[j][c])) pull_t[k].push_back(t->pull_t[j][c]);
        if (std::isfinite(t->pull_r[j][c])) pull_r[k].push_back(t->pull_r[j][c]);
      }
      const int s = ClassifierIndex(*t, "S"), e = ClassifierIndex(*t, "E");
      if (s >= 0 && j >= 1) below += t->logits[j][s] < t->logits[1][s];
      if (s >= 0 && e >= 0 && j >= 1) {
        ++with_e;
        down_up += t->logits[j][s] < t->logits[j - 1][s] && t->logits[j][e] > t->logits[j - 1][e];
      }
    }
    StepStats& st = out[j];
    st.grasps = n;
    for (int k = 0; k < 3; ++k) {
      st.logit[k] = Median(logit[k]);
      st.pull_t[k] = Median(pull_t[k]);
      st.pull_r[k] = Median(pull_r[k]);
    }
    if (with_e > 0) st.s_down_e_up = double(down_up) / with_e;
    if (n > 0 && j >= 1) st.s_below_start = double(below) / n;
  }
  return out;
}

// Per method: the Base-stable grasps the method lost, and what happened to them.
std::string LossTable(
    const std::vector<std::pair<std::string, std::vector<const TracedGrasp*>>>& groups,
    const std::map<std::string, bool>& stable) {
  std::ostringstream md;
  md << "| protocol | method | grasps | Base stable | lost (Base stable, method not) | lost: E "
        "rejected the Base grasp | lost: turned by E's projection | lost: median Δ S logit in "
        "projection / in the flow | lost: median move, cm / ° | kept: median move, cm / ° |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [name, group] : groups) {
    int base_stable = 0, lost = 0, lost_rejected = 0, lost_turned = 0;
    std::vector<double> d_projection, d_flow, lost_t, lost_r, kept_t, kept_r;
    for (const TracedGrasp* t : group) {
      const auto base = stable.find(OutcomeKey(
          t->protocol, t->sampler, t->placement, t->object_id, "Base", t->initial_index));
      const auto self = stable.find(OutcomeKey(
          t->protocol, t->sampler, t->placement, t->object_id, t->method, t->initial_index));
      if (base == stable.end() || self == stable.end() || !base->second) continue;
      ++base_stable;
      const auto [moved_t, moved_r] = Move(t->poses.front(), t->poses.back());
      if (self->second) {
        kept_t.push_back(100.0 * moved_t);
        kept_r.push_back(moved_r * 180.0 / M_PI);
        continue;
      }
      ++lost;
      lost_t.push_back(100.0 * moved_t);
      lost_r.push_back(moved_r * 180.0 / M_PI);
      const int s = ClassifierIndex(*t, "S"), e = ClassifierIndex(*t, "E");
      if (e >= 0 && t->logits[0][e] < 0.0) ++lost_rejected;
      if (t->poses.size() > 1 && t->poses[0] != t->poses[1]) ++lost_turned;
      if (s >= 0 && t->poses.size() > 1) {
        d_projection.push_back(t->logits[1][s] - t->logits[0][s]);
        d_flow.push_back(t->logits.back()[s] - t->logits[1][s]);
      }
    }
    const bool has_e = !group.empty() && ClassifierIndex(*group.front(), "E") >= 0;
    md << "| " << group.front()->protocol << " | " << name << " | " << group.size() << " | "
       << base_stable << " | " << Share(lost, base_stable) << " | "
       << (has_e ? Share(lost_rejected, lost) : "–") << " | "
       << (has_e ? Share(lost_turned, lost) : "–") << " | " << Number(Median(d_projection)) << " / "
       << Number(Median(d_flow)) << " | " << Number(Median(lost_t), 1) << " / "
       << Number(Median(lost_r), 1) << " | " << Number(Median(kept_t), 1) << " / "
       << Number(Median(kept_r), 1) << " |\n";
  }
  return md.str();
}

}  // namespace

std::vector<TracedGrasp> TracedGrasps(const RefineSummary& refined,
                                      const std::vector<int>& to_sampler_index) {
  const RefineTrace& trace = refined.trace;
  std::vector<TracedGrasp> out;
  const size_t skipped = trace.grasps.size() - std::min(trace.grasps.size(), trace.steps.size());
  if (skipped > 0) return out;  // MH: no per-step scores
  for (size_t k = 0; k < trace.initial_index.size(); ++k) {
    TracedGrasp t;
    t.initial_index = to_sampler_index.at(trace.initial_index[k]);
    t.classifiers = refined.classifiers;
    const auto add = [&](const Vector6d& g, const ScoreBatch& scores) {
      t.poses.push_back(g);
      const Combined combined = Combine(scores, k);
      std::vector<double> logit, pt, pr;
      for (size_t c = 0; c < scores.logits.size(); ++c) {
        logit.push_back(scores.logits[c][k]);
        const bool grad = !scores.gradients.empty();
        pt.push_back(grad ? combined.weights[c] * scores.gradients[c][k].head<3>().norm() : kNaN);
        pr.push_back(grad ? combined.weights[c] * scores.gradients[c][k].tail<3>().norm() : kNaN);
      }
      t.logits.push_back(logit);
      t.pull_t.push_back(pt);
      t.pull_r.push_back(pr);
    };
    add(trace.before_projection[k], trace.before_projection_scores);
    for (size_t step = 0; step < trace.grasps.size(); ++step) {
      add(trace.grasps[step][k], trace.steps[step]);
    }
    out.push_back(std::move(t));
  }
  return out;
}

void WriteFlowTrace(const std::string& output_dir,
                    const std::vector<TracedGrasp>& traces,
                    const std::vector<OutcomeRow>& rows) {
  std::map<std::string, bool> stable;
  for (const OutcomeRow& r : rows) {
    stable[OutcomeKey(r.protocol, r.sampler, r.placement, r.object_id, r.method, r.initial_index)] =
        r.Stable();
  }
  // Groups by protocol and method, in first-seen order.
  std::vector<std::pair<std::string, std::vector<const TracedGrasp*>>> groups;
  for (const TracedGrasp& t : traces) {
    const std::string key = t.protocol + " " + t.method;
    auto it = std::find_if(groups.begin(), groups.end(), [&](const auto& g) {
      return g.second.front()->protocol + " " + g.second.front()->method == key;
    });
    if (it == groups.end()) {
      groups.push_back({t.method, {}});
      it = groups.end() - 1;
    }
    it->second.push_back(&t);
  }

  std::ostringstream flow_md;
  flow_md
      << "| protocol | method | median S logit: step -1 / 0 / end | median E logit: -1 / 0 / end "
         "| median pull on t, S / E (logit/m, over the steps) | median pull on rpy, S / E "
         "(logit/rad) | steps where S fell while E rose (mean share of grasps) |\n"
         "|---|---|---|---|---|---|---|\n";
  std::ostringstream csv;
  csv << "protocol,method,step,grasps";
  for (const char* what : {"logit", "pull_t", "pull_r"}) {
    for (const std::string& c : kClassifiers) csv << ",median_" << what << "_" << c;
  }
  csv << ",share_S_down_E_up,share_S_below_start\n";
  LinePlot logit_plot, pull_plot;
  logit_plot.title = "Median S logit along the flow";
  logit_plot.x_label = "step (-1: before E's projection)";
  logit_plot.y_label = "S logit";
  pull_plot.title = "Median pull on the translation, w |dl/dt|";
  pull_plot.x_label = "step";
  pull_plot.y_label = "logit per m";
  const uint32_t colours[] = {0x1f77b4, 0xd62728, 0x2ca02c, 0xff7f0e, 0x9467bd, 0x8c564b};
  int series = 0;
  for (const auto& [method, group] : groups) {
    const std::string& protocol = group.front()->protocol;
    const std::vector<StepStats> steps = Steps(group);
    PlotSeries s_logit{protocol + " " + method, {}, {}, colours[series % 6]};
    PlotSeries s_pull{protocol + " " + method + " S", {}, {}, colours[series % 6]};
    PlotSeries e_pull{protocol + " " + method + " E", {}, {}, colours[(series + 3) % 6]};
    for (size_t j = 0; j < steps.size(); ++j) {
      const StepStats& st = steps[j];
      const int step = static_cast<int>(j) - 1;
      csv << protocol << ',' << method << ',' << step << ',' << st.grasps;
      for (const double* v : {st.logit, st.pull_t, st.pull_r}) {
        for (int k = 0; k < 3; ++k)
          csv << ',' << (std::isfinite(v[k]) ? fmt::format("{:.6g}", v[k]) : "");
      }
      csv << ',' << (std::isfinite(st.s_down_e_up) ? fmt::format("{:.4f}", st.s_down_e_up) : "")
          << ',' << (std::isfinite(st.s_below_start) ? fmt::format("{:.4f}", st.s_below_start) : "")
          << '\n';
      s_logit.x.push_back(step);
      s_logit.y.push_back(st.logit[0]);
      if (step >= 0) {
        s_pull.x.push_back(step);
        s_pull.y.push_back(st.pull_t[0]);
        e_pull.x.push_back(step);
        e_pull.y.push_back(st.pull_t[1]);
      }
    }
    std::vector<double> pulls[4], down_up;
    for (size_t j = 1; j + 1 < steps.size(); ++j) {
      pulls[0].push_back(steps[j].pull_t[0]);
      pulls[1].push_back(steps[j].pull_t[1]);
      pulls[2].push_back(steps[j].pull_r[0]);
      pulls[3].push_back(steps[j].pull_r[1]);
      if (j >= 2 && std::isfinite(steps[j].s_down_e_up)) down_up.push_back(steps[j].s_down_e_up);
    }
    const auto three = [&](int k) {
      return Number(steps.front().logit[k]) + " / " +
             Number(steps[std::min<size_t>(1, steps.size() - 1)].logit[k]) + " / " +
             Number(steps.back().logit[k]);
    };
    double mean_down_up = 0.0;
    for (double v : down_up) mean_down_up += v / down_up.size();
    flow_md << "| " << protocol << " | " << method << " | " << three(0) << " | " << three(1)
            << " | " << Number(Median(pulls[0]), 1) << " / " << Number(Median(pulls[1]), 1) << " | "
            << Number(Median(pulls[2]), 2) << " / " << Number(Median(pulls[3]), 2) << " | "
            << (down_up.empty() ? "–" : fmt::format("{:.1f} %", 100.0 * mean_down_up)) << " |\n";
    logit_plot.series.push_back(s_logit);
    pull_plot.series.push_back(s_pull);
    if (ClassifierIndex(*group.front(), "E") >= 0) pull_plot.series.push_back(e_pull);
    ++series;
  }
  WriteFileAtomically(output_dir + "/trace.csv", csv.str());
  WritePng(output_dir + "/trace_logit.png", RenderLinePlot(logit_plot));
  WritePng(output_dir + "/trace_pull.png", RenderLinePlot(pull_plot));

  std::ostringstream md;
  md << "# Where the flow gains and loses stability (gf-evaluate --trace)\n\n"
        "Each refined grasp's path through the flow, joined with the judge's verdicts on it and on "
        "its Base grasp (`outcomes.csv`). Step -1 is the grasp before E's projection (the turn "
        "about "
        "its closing axis to the closest executable grasp), 0 the flow's start. Per-step medians "
        "are in `trace.csv`; the pull of classifier i is wᵢ‖∂lᵢ/∂t‖ in ∇d = Σ wᵢ∇lᵢ.\n\n"
     << LossTable(groups, stable) << "\n"
     << flow_md.str() << "\n![S logit](trace_logit.png)\n\n![pull](trace_pull.png)\n";
  WriteFileAtomically(output_dir + "/trace.md", md.str());
}

}  // namespace gf
