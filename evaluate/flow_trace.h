// gf-evaluate --trace: where the flow gains or loses stability. Every refined grasp's path through
// the flow (refine/refine.h RefineTrace: its pose and each classifier's logit, weight and gradient
// at every step) is joined with the judge's verdicts on it and on its Base grasp, and summarised as
// - trace.csv: per protocol, method and step, the median logit of each classifier, the median pull
//   wᵢ‖∂lᵢ/∂t‖ (logit/m) and wᵢ‖∂lᵢ/∂rpy‖ (logit/rad) each exerts in ∇d = Σ wᵢ∇lᵢ, the share of
//   grasps whose S logit fell at that step while E's rose, and the share below their start S logit;
// - trace.md: per method, the grasps whose Base was stable and which the method lost, split by
//   what E said at the start, by E's projection, and by how far the flow moved them;
// - trace_logit.png (median S logit per step and method) and trace_pull.png (S's and E's pull).
// The step index -1 is the grasp before E's projection (refine/refine.cc), 0 the flow's start.
#pragma once

#include "refine/refine.h"

#include <string>
#include <vector>

namespace gf {

struct OutcomeRow;  // evaluate/evaluate.h

// One refined grasp's path.
struct TracedGrasp {
  std::string protocol;
  std::string sampler;
  int placement = 0;
  std::string object_id;
  std::string method;
  int initial_index = 0;  // the sampler's index of its base grasp (as OutcomeRow::initial_index)
  std::vector<std::string> classifiers;
  // Entry j is step j − 1: before E's projection, then steps 0 … T.
  std::vector<Vector6d> poses;
  std::vector<std::vector<double>> logits;  // [entry][classifier]
  std::vector<std::vector<double>> pull_t;  // wᵢ‖∂lᵢ/∂t‖; NaN where no gradient was taken
  std::vector<std::vector<double>> pull_r;  // wᵢ‖∂lᵢ/∂rpy‖
};

// The paths of one RunRefine's grasps; `to_sampler_index` maps its initial indices (into the file
// it refined) to the sampler's.
std::vector<TracedGrasp> TracedGrasps(const RefineSummary& refined,
                                      const std::vector<int>& to_sampler_index);

// Writes trace.csv, trace.md, trace_logit.png and trace_pull.png into `output_dir`; `rows` are the
// judged outcomes (Base's among them). Methods without a trace (Base, MH) are left out.
void WriteFlowTrace(const std::string& output_dir,
                    const std::vector<TracedGrasp>& traces,
                    const std::vector<OutcomeRow>& rows);

}  // namespace gf
