#include "train/metrics.h"

#include <algorithm>
#include <numeric>
#include <stdexcept>

namespace gf {

BinaryMetrics ComputeBinaryMetrics(const std::vector<double>& scores,
                                   const std::vector<int>& labels,
                                   double threshold) {
  if (scores.size() != labels.size()) {
    throw std::invalid_argument("ComputeBinaryMetrics: scores and labels differ in size");
  }
  BinaryMetrics m;
  m.count = static_cast<int64_t>(scores.size());
  int64_t tp = 0, tn = 0, negatives = 0;
  for (size_t i = 0; i < scores.size(); ++i) {
    const bool predicted = scores[i] >= threshold;
    if (labels[i]) {
      ++m.positives;
      tp += predicted;
    } else {
      ++negatives;
      tn += !predicted;
    }
  }
  if (m.count == 0) return m;
  m.accuracy = double(tp + tn) / m.count;
  m.tpr = m.positives ? double(tp) / m.positives : 0.0;
  m.tnr = negatives ? double(tn) / negatives : 0.0;
  m.balanced_accuracy = 0.5 * (m.tpr + m.tnr);
  if (m.positives == 0 || negatives == 0) return m;
  // Mann–Whitney U from average ranks (ties share their mean rank).
  std::vector<size_t> order(scores.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return scores[a] < scores[b]; });
  double positive_rank_sum = 0.0;
  for (size_t i = 0; i < order.size();) {
    size_t j = i;
    while (j + 1 < order.size() && scores[order[j + 1]] == scores[order[i]]) ++j;
    const double rank = 0.5 * (double(i) + double(j)) + 1.0;
    for (size_t k = i; k <= j; ++k)
      if (labels[order[k]]) positive_rank_sum += rank;
    i = j + 1;
  }
  const double p = double(m.positives), n = double(negatives);
  m.roc_auc = (positive_rank_sum - p * (p + 1) / 2) / (p * n);
  return m;
}

}  // namespace gf
