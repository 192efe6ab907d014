#include "train/metrics.h"

#include <gtest/gtest.h>

namespace gf {
namespace {

TEST(ComputeBinaryMetrics, RatesAndAuc) {
  // 4 positives, 4 negatives; threshold 0.5.
  const std::vector<double> scores = {0.9, 0.8, 0.6, 0.3, 0.7, 0.4, 0.2, 0.1};
  const std::vector<int> labels = {1, 1, 1, 1, 0, 0, 0, 0};
  const BinaryMetrics m = ComputeBinaryMetrics(scores, labels);
  EXPECT_EQ(m.count, 8);
  EXPECT_EQ(m.positives, 4);
  EXPECT_DOUBLE_EQ(m.tpr, 0.75);
  EXPECT_DOUBLE_EQ(m.tnr, 0.75);
  EXPECT_DOUBLE_EQ(m.balanced_accuracy, 0.75);
  // Pairs (pos > neg): 0.9,0.8: 4 each; 0.6: 3 (above 0.4,0.2,0.1); 0.3: 2 → 13/16.
  EXPECT_DOUBLE_EQ(m.roc_auc, 13.0 / 16.0);
}

TEST(ComputeBinaryMetrics, TiesCountHalf) {
  const BinaryMetrics m = ComputeBinaryMetrics({0.5, 0.5, 0.5, 0.5}, {1, 0, 1, 0});
  EXPECT_DOUBLE_EQ(m.roc_auc, 0.5);
  EXPECT_DOUBLE_EQ(m.tpr, 1.0);
  EXPECT_DOUBLE_EQ(m.tnr, 0.0);
}

TEST(ComputeBinaryMetrics, RejectsMismatchedSizes) {
  EXPECT_THROW(ComputeBinaryMetrics({0.1}, {1, 0}), std::invalid_argument);
}

TEST(TnrAtTpr, ThresholdFromThePositives) {
  // 5 positives: TPR 0.8 accepts the top 4, threshold 0.6; negatives below it are rejected.
  const std::vector<double> positives = {0.9, 0.8, 0.7, 0.6, 0.1};
  EXPECT_DOUBLE_EQ(TnrAtTpr(positives, {0.65, 0.5, 0.59, 0.95}, 0.8), 0.5);
  EXPECT_DOUBLE_EQ(TnrAtTpr(positives, {0.05}, 1.0), 1.0);  // threshold 0.1
  EXPECT_DOUBLE_EQ(TnrAtTpr(positives, {}, 0.8), 0.0);
}

TEST(MeanGroupAuc, AveragesGroupsWithBothLabels) {
  // Group 0 ordered right (AUC 1), group 1 wrong (AUC 0), group 2 only positives (skipped).
  const std::vector<double> scores = {0.9, 0.1, 0.2, 0.8, 0.5};
  const std::vector<int> labels = {1, 0, 1, 0, 1};
  const std::vector<int> set = {0, 0, 1, 1, 2};
  EXPECT_DOUBLE_EQ(MeanGroupAuc(scores, labels, set, 3), 0.5);
  EXPECT_DOUBLE_EQ(MeanGroupAuc({0.9, 0.1}, {1, 0}, {0, 0}, 1), 1.0);
  EXPECT_DOUBLE_EQ(MeanGroupAuc({0.9}, {1}, {0}, 1), 0.5);
  EXPECT_THROW(MeanGroupAuc({0.9}, {1}, {3}, 1), std::invalid_argument);
}

}  // namespace
}  // namespace gf
