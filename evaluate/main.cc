// gf-evaluate: the paper's comparisons on held-out objects (evaluate/evaluate.h), written as a
// report with tables and figures (evaluate/report.h).
#include "core/cli.h"
#include "evaluate/evaluate.h"
#include "evaluate/flow_trace.h"
#include "evaluate/report.h"

#include <spdlog/spdlog.h>

int main(int argc, char** argv) {
  gf::EvaluateOptions options;
  bool report_only = false;
  return gf::RunCommandLine(
      "gf-evaluate",
      "Runs the paper's two protocols on the held-out objects: sim (every method refines the same\n"
      "base grasps of each sampler; Fig. 3) and robot (objects at random table poses in resting\n"
      "poses, the top grasps by S refined; Fig. 4, Table I). Every grasp is judged by a vote of\n"
      "Bullet trials, a KDL/FCL execution judge and the mesh's part labels; writes\n"
      "<output>/outcomes.csv and <output>/report.md with tables, 95 % intervals and figures.",
      argc,
      argv,
      1,
      [&](gf::OptionRegistry* r) {
        options.Register(r);
        r->Add("report_only",
               &report_only,
               "only rewrite <output>/report.md and its tables and figures from outcomes.csv");
      },
      [&] {
        gf::ReportInputs inputs;
        inputs.votes = options.judge.votes;
        inputs.self_agreement = options.judge.self_agreement;
        inputs.robot_selection = options.robot_selection;
        inputs.output_dir = options.output_dir;
        inputs.learning_curves = {options.model + "/metrics.csv",
                                  options.standard_model.empty()
                                      ? std::string()
                                      : options.standard_model + "/metrics.csv"};
        if (report_only) {
          gf::WriteReportFromOutcomes(inputs, gf::SummaryFromOutcomes(options.output_dir));
          spdlog::info("evaluate: report in {}/report.md, from its outcomes.csv",
                       options.output_dir);
          return 0;
        }
        const gf::EvaluateSummary summary = gf::RunEvaluate(options);
        gf::WriteReport(inputs, summary);
        if (options.flow.trace) {
          gf::WriteFlowTrace(options.output_dir, summary.traces, summary.rows);
          spdlog::info("evaluate: flow trace in {}/trace.md", options.output_dir);
        }
        spdlog::info("evaluate: report in {}/report.md ({} objects failed)",
                     options.output_dir,
                     summary.objects.failed.size());
        return summary.objects.failed.empty() ? 0 : 1;
      });
}
