#include "evaluate/flow_trace.h"

#include "core/file_utils.h"
#include "evaluate/evaluate.h"

#include "common/temp_dir.h"
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace gf {
namespace {

// A RefineSummary trace of two grasps under S and E over two flow steps: grasp 0 keeps its S logit
// (2) while E rises from -5; grasp 1 is turned by E's projection and loses S (2 -> 1 -> 0) while E
// rises. Initial indices 0 and 1 stand for the sampler's 7 and 3.
RefineSummary TwoGrasps() {
  RefineSummary s;
  s.classifiers = {"S", "E"};
  RefineTrace& t = s.trace;
  t.initial_index = {0, 1};
  const Vector6d g0 = Vector6d::Zero();
  Vector6d g1 = Vector6d::Zero();
  g1[0] = 0.1;
  t.before_projection = {g0, g1};
  t.before_projection_scores.logits = {{2.0, 2.0}, {-5.0, -5.0}};
  Vector6d turned = g1;
  turned[3] = 0.5;  // E's projection turned grasp 1
  const auto batch = [](double s0, double s1, double e0, double e1, bool gradients) {
    ScoreBatch b;
    b.logits = {{s0, s1}, {e0, e1}};
    if (gradients) {
      Vector6d grad = Vector6d::Zero();
      grad[0] = 10.0;
      b.gradients = {{grad, grad}, {grad, grad}};
    }
    return b;
  };
  t.steps = {batch(2.0, 2.0, -5.0, 1.0, true),
             batch(2.0, 1.0, -1.0, 2.0, true),
             batch(2.0, 0.0, 1.0, 3.0, false)};
  Vector6d moved = turned;
  moved[0] += 0.02;  // 2 cm in the flow
  t.grasps = {{g0, turned}, {g0, turned}, {g0, moved}};
  return s;
}

OutcomeRow Row(const std::string& method, int initial_index, bool stable) {
  OutcomeRow r;
  r.protocol = "robot";
  r.sampler = "vae";
  r.object_id = "mug_000";
  r.method = method;
  r.initial_index = initial_index;
  r.held = stable;
  return r;
}

std::string Read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(FlowTrace, JoinsPathsWithVerdictsAndCountsWhatWasLost) {
  std::vector<TracedGrasp> traces = TracedGrasps(TwoGrasps(), {7, 3});
  ASSERT_EQ(traces.size(), 2u);
  EXPECT_EQ(traces[0].initial_index, 7);
  EXPECT_EQ(traces[1].initial_index, 3);
  ASSERT_EQ(traces[1].poses.size(), 4u);  // before the projection, steps 0, 1, 2
  EXPECT_DOUBLE_EQ(traces[1].logits[3][0], 0.0);
  EXPECT_TRUE(std::isnan(traces[1].pull_t[3][0]));  // no gradient at the last step
  EXPECT_GT(traces[1].pull_t[1][1], 0.0);
  for (TracedGrasp& t : traces) {
    t.protocol = "robot";
    t.sampler = "vae";
    t.object_id = "mug_000";
    t.method = "S+E";
  }
  const std::vector<OutcomeRow> rows = {
      Row("Base", 7, true), Row("Base", 3, true), Row("S+E", 7, true), Row("S+E", 3, false)};
  const std::string dir = FreshTempDir("flow_trace");
  WriteFlowTrace(dir, traces, rows);
  const std::string md = Read(dir + "/trace.md");
  // Both Base grasps stable; the method lost grasp 3, which E rejected and its projection turned.
  EXPECT_NE(md.find("| robot | S+E | 2 | 2 | 50.0 % (1/2) | 100.0 % (1/1) | 100.0 % (1/1) |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| 0.00 / -2.00 | 2.0 / 28.6 | 0.0 / 0.0 |"), std::string::npos) << md;
  const std::string csv = Read(dir + "/trace.csv");
  EXPECT_NE(csv.find("robot,S+E,-1,2,2,-5,"), std::string::npos) << csv;
  // Step 1: grasp 1's S fell (2 -> 1) while its E rose (1 -> 2): half of the grasps.
  EXPECT_NE(csv.find("0.5000,"), std::string::npos) << csv;
  EXPECT_TRUE(FileExists(dir + "/trace_logit.png"));
  EXPECT_TRUE(FileExists(dir + "/trace_pull.png"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace gf
