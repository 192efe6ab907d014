#include "train/metrics.h"

#include <algorithm>
#include <cmath>
#include <functional>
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

double TnrAtTpr(const std::vector<double>& positive_scores,
                const std::vector<double>& negative_scores,
                double tpr) {
  if (positive_scores.empty() || negative_scores.empty()) return 0.0;
  std::vector<double> sorted = positive_scores;
  std::sort(sorted.begin(), sorted.end(), std::greater<double>());
  const double wanted = std::clamp(tpr, 0.0, 1.0) * static_cast<double>(sorted.size());
  const size_t accepted = std::max<size_t>(1, static_cast<size_t>(std::ceil(wanted - 1e-9)));
  const double threshold = sorted[std::min(accepted, sorted.size()) - 1];
  const auto rejected = std::count_if(
      negative_scores.begin(), negative_scores.end(), [&](double s) { return s < threshold; });
  return static_cast<double>(rejected) / static_cast<double>(negative_scores.size());
}

double MeanGroupAuc(const std::vector<double>& scores,
                    const std::vector<int>& labels,
                    const std::vector<int>& set,
                    int set_count) {
  if (scores.size() != labels.size() || scores.size() != set.size()) {
    throw std::invalid_argument("MeanGroupAuc: scores, labels and sets differ in size");
  }
  std::vector<std::vector<double>> group_scores(static_cast<size_t>(set_count));
  std::vector<std::vector<int>> group_labels(static_cast<size_t>(set_count));
  for (size_t i = 0; i < scores.size(); ++i) {
    if (set[i] < 0 || set[i] >= set_count) {
      throw std::invalid_argument("MeanGroupAuc: a set index outside 0..set_count-1");
    }
    group_scores[static_cast<size_t>(set[i])].push_back(scores[i]);
    group_labels[static_cast<size_t>(set[i])].push_back(labels[i]);
  }
  double sum = 0.0;
  int groups = 0;
  for (int k = 0; k < set_count; ++k) {
    const BinaryMetrics m = ComputeBinaryMetrics(group_scores[k], group_labels[k]);
    if (m.positives == 0 || m.positives == m.count) continue;
    sum += m.roc_auc;
    ++groups;
  }
  return groups ? sum / groups : 0.5;
}

}  // namespace gf
