// Binary classification metrics of the held-out evaluation (torch-free).
#pragma once

#include <cstdint>
#include <vector>

namespace gf {

struct BinaryMetrics {
  int64_t count = 0;
  int64_t positives = 0;
  double accuracy = 0.0;
  double tpr = 0.0;                // true-positive rate (recall of successes); 0 without positives
  double tnr = 0.0;                // true-negative rate; 0 without negatives
  double balanced_accuracy = 0.0;  // (TPR + TNR) / 2
  double roc_auc = 0.5;  // probability a random positive scores above a random negative (ties ½)
};

// `scores` are probabilities (or logits: only the order and the threshold matter), labels 0/1;
// predicted positive iff score ≥ threshold.
BinaryMetrics ComputeBinaryMetrics(const std::vector<double>& scores,
                                   const std::vector<int>& labels,
                                   double threshold = 0.5);

}  // namespace gf
