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

// The TNR of `negative_scores` at the threshold that accepts a share `tpr` of `positive_scores`
// (the highest threshold with at least that share scoring ≥ it). 0 without scores of either kind.
double TnrAtTpr(const std::vector<double>& positive_scores,
                const std::vector<double>& negative_scores,
                double tpr);

// The ROC-AUC within each group (set[i] in 0..set_count−1) that has both labels, averaged over
// those groups: how well a classifier orders a grasp's own perturbations, the neighbourhood that
// refinement moves in. 0.5 when no group has both labels.
double MeanGroupAuc(const std::vector<double>& scores,
                    const std::vector<int>& labels,
                    const std::vector<int>& set,
                    int set_count);

}  // namespace gf
