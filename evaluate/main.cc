// gf-evaluate: the paper's comparisons on held-out objects (evaluate/evaluate.h), written as a
// report with tables and figures (evaluate/report.h).
#include "core/cli.h"
#include "evaluate/evaluate.h"
#include "evaluate/report.h"

#include <spdlog/spdlog.h>

int main(int argc, char** argv) {
  gf::EvaluateOptions options;
  return gf::RunCommandLine(
      "gf-evaluate",
      "Refines the same base grasps of every held-out object with each method, judges every grasp\n"
      "by the simulator, the exact IK and the mesh's part labels, and writes <output>/report.md\n"
      "with tables and figures.",
      argc,
      argv,
      1,
      [&](gf::OptionRegistry* r) { options.Register(r); },
      [&] {
        const gf::EvaluateSummary summary = gf::RunEvaluate(options);
        const std::vector<gf::MethodStats> stats = gf::ComputeMethodStats(summary);
        gf::ReportInputs inputs;
        inputs.output_dir = options.output_dir;
        inputs.learning_curves = {options.model + "/metrics.csv",
                                  options.standard_model.empty()
                                      ? std::string()
                                      : options.standard_model + "/metrics.csv"};
        gf::WriteReport(inputs, summary, stats);
        spdlog::info("evaluate: report in {}/report.md ({} objects failed)",
                     options.output_dir,
                     summary.objects.failed.size());
        return summary.objects.failed.empty() ? 0 : 1;
      });
}
