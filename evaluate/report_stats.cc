#include "evaluate/report_stats.h"

#include "core/errors.h"
#include "core/file_utils.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <tuple>

namespace gf {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kZ95 = 1.959963984540054;

// Wilson score interval: centre and half width.
std::pair<double, double> Wilson(int k, int n) {
  if (n == 0) return {kNaN, kNaN};
  const double p = static_cast<double>(k) / n;
  const double z2 = kZ95 * kZ95;
  const double denominator = 1.0 + z2 / n;
  const double centre = (p + z2 / (2.0 * n)) / denominator;
  const double half = kZ95 / denominator * std::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n));
  return {centre, half};
}

const char* kHeader =
    "protocol,sampler,placement,object,category,method,rank,initial_index,p,stable,held,"
    "hold_fraction,held_second,executable,verdict,contact,manipulability,e_executable,"
    "away_from_part,has_part,hand_in_table";

// A free-text cell: its commas would split it.
std::string CsvCell(std::string text) {
  std::replace(text.begin(), text.end(), ',', ';');
  return text;
}

}  // namespace

double Rate::value() const { return n > 0 ? static_cast<double>(k) / n : kNaN; }
double Rate::low() const {
  const auto [c, h] = Wilson(k, n);
  return std::max(0.0, c - h);
}
double Rate::high() const {
  const auto [c, h] = Wilson(k, n);
  return std::min(1.0, c + h);
}

double Median(std::vector<double> values) {
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

std::vector<std::pair<std::string, std::string>> ProtocolSamplers(
    const std::vector<OutcomeRow>& rows) {
  std::vector<std::pair<std::string, std::string>> pairs;
  for (const OutcomeRow& r : rows) {
    const std::pair<std::string, std::string> key(r.protocol, r.sampler);
    if (std::find(pairs.begin(), pairs.end(), key) == pairs.end()) pairs.push_back(key);
  }
  return pairs;
}

RankingStats ComputeBaseRanking(const std::vector<OutcomeRow>& rows,
                                const std::string& protocol,
                                const std::string& sampler) {
  std::map<std::pair<std::string, int>, std::vector<const OutcomeRow*>> settings;
  for (const OutcomeRow& row : rows) {
    if (row.protocol == protocol && row.sampler == sampler && row.method == "Base")
      settings[{row.object_id, row.placement}].push_back(&row);
  }
  RankingStats stats;
  double concordant = 0.0;
  for (const auto& [key, list] : settings) {
    long pairs = 0;
    for (const OutcomeRow* a : list) {
      if (!a->Stable()) continue;
      for (const OutcomeRow* b : list) {
        if (b->Stable()) continue;
        ++pairs;
        concordant += a->p > b->p ? 1.0 : (a->p == b->p ? 0.5 : 0.0);
      }
    }
    if (pairs == 0) continue;
    ++stats.settings;
    stats.pairs += pairs;
  }
  stats.auc = stats.pairs > 0 ? concordant / static_cast<double>(stats.pairs) : kNaN;
  return stats;
}

CalibrationStats ComputeBaseCalibration(const std::vector<OutcomeRow>& rows,
                                        const std::string& protocol,
                                        const std::string& sampler,
                                        int bins) {
  CalibrationStats stats;
  stats.bins.resize(std::max(1, bins));
  const int count = static_cast<int>(stats.bins.size());
  std::vector<double> p_sum(count, 0.0);
  for (const OutcomeRow& r : rows) {
    if (r.protocol != protocol || r.sampler != sampler || r.method != "Base") continue;
    const double p = std::clamp(r.p, 0.0, 1.0);
    const int bin = std::min(count - 1, static_cast<int>(p * count));  // p = 1 in the last bin
    ++stats.bins[bin].n;
    stats.bins[bin].stable += r.Stable();
    p_sum[bin] += p;
    ++stats.grasps;
  }
  double error = 0.0;
  for (int b = 0; b < count; ++b) {
    CalibrationBin& bin = stats.bins[b];
    if (bin.n == 0) {
      bin.mean_p = kNaN;
      continue;
    }
    bin.mean_p = p_sum[b] / bin.n;
    error += bin.n * std::abs(bin.mean_p - static_cast<double>(bin.stable) / bin.n);
  }
  stats.ece = stats.grasps > 0 ? error / stats.grasps : kNaN;
  return stats;
}

std::vector<MethodStats> ComputeMethodStats(const std::vector<OutcomeRow>& rows,
                                            const std::string& protocol,
                                            const std::string& sampler,
                                            const std::vector<std::string>& methods) {
  // rows by method and setting (object, placement), in rank order.
  using SettingKey = std::pair<std::string, int>;
  std::map<std::string, std::map<SettingKey, std::vector<const OutcomeRow*>>> by_method;
  for (const OutcomeRow& row : rows) {
    if (row.protocol != protocol || row.sampler != sampler) continue;
    by_method[row.method][{row.object_id, row.placement}].push_back(&row);
  }
  for (auto& [method, settings] : by_method) {
    for (auto& [key, list] : settings) {
      std::sort(list.begin(), list.end(), [](const OutcomeRow* a, const OutcomeRow* b) {
        return a->rank < b->rank;
      });
    }
  }
  const auto stable_rate = [](const std::vector<const OutcomeRow*>& list) {
    int stable = 0;
    for (const OutcomeRow* r : list) stable += r->Stable();
    return list.empty() ? 0.0 : static_cast<double>(stable) / list.size();
  };
  std::vector<MethodStats> stats;
  for (const std::string& method : methods) {
    MethodStats s;
    s.protocol = protocol;
    s.sampler = sampler;
    s.method = method;
    std::set<std::string> objects;
    double first_sum = 0.0;
    int first_count = 0;
    for (const auto& [key, list] : by_method[method]) {
      objects.insert(key.first);
      ++s.settings;
      int first = 0;
      for (const OutcomeRow* r : list) {
        const bool success = r->Success();
        ++s.stable.n, s.stable.k += r->Stable();
        ++s.held.n, s.held.k += r->held;
        ++s.success.n, s.success.k += success;
        ++s.execution_failure.n, s.execution_failure.k += !r->executable;
        if (r->has_part) ++s.handover.n, s.handover.k += success && r->away_from_part;
        if (first == 0 && success) first = r->rank + 1;
      }
      s.first_success.push_back(first);
      ++s.top1.n, s.top1.k += first == 1;
      if (first > 0) first_sum += first, ++first_count;
      const auto base = by_method["Base"].find(key);
      if (base != by_method["Base"].end()) {
        const double base_rate = stable_rate(base->second);
        if (base_rate > 0) {
          s.relative_improvement.push_back(stable_rate(list) / base_rate);
        } else {
          ++s.settings_base_zero;
        }
      }
    }
    s.objects = static_cast<int>(objects.size());
    s.median_relative_improvement = Median(s.relative_improvement);
    s.mean_first_success = first_count > 0 ? first_sum / first_count : kNaN;
    if (method != "Base") s.against_base = ComparePaired(rows, protocol, sampler, method, "Base");
    stats.push_back(s);
  }
  return stats;
}

double McNemarExactP(int gained, int lost) {
  const int n = gained + lost;
  const int k = std::min(gained, lost);
  if (n == 0) return 1.0;
  // Σ_{i ≤ k} C(n, i) / 2^n in log space: n reaches the thousands in a large evaluation.
  double tail = 0.0;
  for (int i = 0; i <= k; ++i) {
    tail += std::exp(std::lgamma(n + 1.0) - std::lgamma(i + 1.0) - std::lgamma(n - i + 1.0) -
                     n * std::log(2.0));
  }
  return std::min(1.0, 2.0 * tail);
}

PairedChange ComparePaired(const std::vector<OutcomeRow>& rows,
                           const std::string& protocol,
                           const std::string& sampler,
                           const std::string& method,
                           const std::string& reference) {
  const auto succeeds = [](const OutcomeRow& r) {
    return r.protocol == "robot" ? r.Success() : r.Stable();
  };
  using GraspKey = std::tuple<std::string, int, int>;  // object, placement, sampler index
  std::map<GraspKey, bool> reference_outcome;
  for (const OutcomeRow& r : rows) {
    if (r.protocol == protocol && r.sampler == sampler && r.method == reference)
      reference_outcome[{r.object_id, r.placement, r.initial_index}] = succeeds(r);
  }
  PairedChange change;
  for (const OutcomeRow& r : rows) {
    if (r.protocol != protocol || r.sampler != sampler || r.method != method) continue;
    const auto it = reference_outcome.find({r.object_id, r.placement, r.initial_index});
    if (it == reference_outcome.end()) continue;
    ++change.pairs;
    const bool now = succeeds(r);
    change.gained += now && !it->second;
    change.lost += !now && it->second;
  }
  change.p = McNemarExactP(change.gained, change.lost);
  return change;
}

int SettingsLowered(const MethodStats& stats) {
  return static_cast<int>(std::count_if(stats.relative_improvement.begin(),
                                        stats.relative_improvement.end(),
                                        [](double ratio) { return ratio < 1.0; }));
}

JudgeStats ComputeJudgeStats(const std::vector<OutcomeRow>& rows) {
  JudgeStats j;
  std::vector<double> manipulability;
  for (const OutcomeRow& r : rows) {
    ++j.grasps;
    ++j.votes_agree.n, j.votes_agree.k += r.held == r.held_second;
    ++j.unanimous.n, j.unanimous.k += r.hold_fraction == 0.0 || r.hold_fraction == 1.0;
    ++j.judge_executable.n, j.judge_executable.k += r.executable;
    ++j.hand_in_table.n, j.hand_in_table.k += r.hand_in_table;
    if (r.executable && r.e_executable) ++j.both_executable;
    if (!r.executable && r.e_executable) ++j.only_e;
    if (r.executable && !r.e_executable) ++j.only_judge;
    if (!r.executable && !r.e_executable) ++j.neither;
    ++j.verdicts[r.verdict];
    if (r.executable) manipulability.push_back(r.manipulability);
  }
  j.median_manipulability = Median(manipulability);
  return j;
}

void WriteOutcomesCsv(const std::string& path, const std::vector<OutcomeRow>& rows) {
  std::ostringstream out;
  out.precision(17);
  out << kHeader << '\n';
  for (const OutcomeRow& r : rows) {
    out << r.protocol << ',' << r.sampler << ',' << r.placement << ',' << r.object_id << ','
        << r.category << ',' << r.method << ',' << r.rank << ',' << r.initial_index << ',' << r.p
        << ',' << r.Stable() << ',' << r.held << ',' << r.hold_fraction << ',' << r.held_second
        << ',' << r.executable << ',' << r.verdict << ',' << CsvCell(r.contact) << ','
        << r.manipulability << ',' << r.e_executable << ',' << r.away_from_part << ',' << r.has_part
        << ',' << r.hand_in_table << '\n';
  }
  WriteFileAtomically(path, out.str());
}

std::vector<OutcomeRow> ReadOutcomesCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot read the outcomes file");
  std::string line;
  if (!std::getline(in, line) || line != kHeader) {
    throw InputError(path + ": line 1: expected the header '" + std::string(kHeader) + "'");
  }
  std::vector<OutcomeRow> rows;
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream stream(line);
    for (std::string cell; std::getline(stream, cell, ',');) cells.push_back(cell);
    const std::string where = path + ": line " + std::to_string(number);
    if (cells.size() != 21)
      throw InputError(where + ": expected 21 columns, got " + std::to_string(cells.size()));
    // Column c parsed whole by `parse` (std::stoi or std::stod), else an error naming the cell.
    const auto number_at = [&](int c, auto parse, const char* expected) {
      try {
        size_t used = 0;
        const auto v = parse(cells[c], &used);
        if (used == cells[c].size()) return v;
      } catch (const std::exception&) {
      }
      throw InputError(where + ": column " + std::to_string(c + 1) + ": " + expected + " expected");
    };
    const auto integer = [&](int c) {
      return number_at(
          c, [](const std::string& t, size_t* used) { return std::stoi(t, used); }, "an integer");
    };
    const auto real = [&](int c) {
      return number_at(
          c, [](const std::string& t, size_t* used) { return std::stod(t, used); }, "a number");
    };
    const auto flag = [&](int c) {
      if (cells[c] != "0" && cells[c] != "1") {
        throw InputError(where + ": column " + std::to_string(c + 1) + ": 0 or 1 expected");
      }
      return cells[c] == "1";
    };
    OutcomeRow r;
    r.protocol = cells[0];
    r.sampler = cells[1];
    r.placement = integer(2);
    r.object_id = cells[3];
    r.category = cells[4];
    r.method = cells[5];
    r.rank = integer(6);
    r.initial_index = integer(7);
    r.p = real(8);
    r.held = flag(10);
    r.hold_fraction = real(11);
    r.held_second = flag(12);
    r.executable = flag(13);
    r.verdict = cells[14];
    r.contact = cells[15];
    r.manipulability = real(16);
    r.e_executable = flag(17);
    r.away_from_part = flag(18);
    r.has_part = flag(19);
    r.hand_in_table = flag(20);
    // `stable` is written for readers of the file; the rows hold what it is made of.
    if (flag(9) != r.Stable()) {
      throw InputError(where + ": column 10 (stable): expected held and not hand_in_table (" +
                       std::to_string(r.Stable()) + ")");
    }
    rows.push_back(r);
  }
  return rows;
}

}  // namespace gf
