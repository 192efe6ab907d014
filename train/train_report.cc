// The trainers' torch-free outputs: metrics.csv, curve.png, the history inside checkpoints, and
// the checkpoint and micro-batch helpers both trainers use.
#include "core/errors.h"
#include "core/file_utils.h"
#include "core/png_plot.h"
#include "train/trainer.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>

namespace gf {

std::string CheckpointPath(const std::string& output_dir, int epoch) {
  char name[64];
  std::snprintf(name, sizeof(name), "/checkpoints/epoch_%03d.pt", epoch);
  return output_dir + name;
}

int LastCheckpoint(const std::string& output_dir) {
  int last = 0;
  const std::filesystem::path folder = output_dir + "/checkpoints";
  if (!std::filesystem::is_directory(folder)) return 0;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    const std::string name = entry.path().filename().string();
    int epoch = 0;
    char tail = 0;
    if (std::sscanf(name.c_str(), "epoch_%d.p%c", &epoch, &tail) == 2 && tail == 't')
      last = std::max(last, epoch);
  }
  return last;
}

std::vector<size_t> MicroBatchCuts(size_t batch_count, int micro_batch) {
  std::vector<size_t> cuts;
  for (size_t c = 0; c < batch_count; c += micro_batch) cuts.push_back(c);
  if (batch_count - cuts.back() == 1) cuts.pop_back();
  cuts.push_back(batch_count);
  return cuts;
}

void WriteMetricsCsv(const std::string& path, const std::vector<EpochMetrics>& history) {
  std::string text =
      "epoch,lr,samples,loss,bce,rotation,translation,train_accuracy,heldout_count,"
      "heldout_positives,balanced_accuracy,tpr,tnr,hard_tnr,roc_auc,accuracy,train_seconds,samples_"
      "per_s,hard_tnr_at_tpr80,hard_negatives,local_auc,local_sets,rank,pairs\n";
  char line[512];
  for (const EpochMetrics& m : history) {
    std::snprintf(line,
                  sizeof(line),
                  "%d,%.6g,%lld,%.6f,%.6f,%.6f,%.8f,%.4f,%lld,%lld,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%."
                  "2f,%.1f,%.4f,%lld,"
                  "%.4f,%d,%.6f,%lld\n",
                  m.epoch,
                  m.lr,
                  static_cast<long long>(m.samples),
                  m.loss,
                  m.bce,
                  m.rotation,
                  m.translation,
                  m.train_accuracy,
                  static_cast<long long>(m.heldout.count),
                  static_cast<long long>(m.heldout.positives),
                  m.heldout.balanced_accuracy,
                  m.heldout.tpr,
                  m.heldout.tnr,
                  m.heldout_hard_tnr,
                  m.heldout.roc_auc,
                  m.heldout.accuracy,
                  m.seconds,
                  m.samples_per_second,
                  m.heldout_hard_tnr_at_tpr,
                  static_cast<long long>(m.heldout_hard_negatives),
                  m.heldout_local_auc,
                  m.heldout_local_sets,
                  m.rank,
                  static_cast<long long>(m.pairs));
    text += line;
  }
  WriteFileAtomically(path, text);
}

void WriteLearningCurve(const std::string& path, const std::vector<EpochMetrics>& history) {
  LinePlot plot;
  plot.title = "gf-train learning curve";
  plot.x_label = "epoch";
  plot.y_label = "metric";
  plot.y_min = 0.0;
  plot.y_max = 1.0;
  plot.x_min = 0.0;
  plot.x_max = std::max<double>(1.0, history.empty() ? 1.0 : history.back().epoch);
  PlotSeries ba{"held-out balanced acc", {}, {}, 0x1f77b4};
  PlotSeries auc{"held-out roc auc", {}, {}, 0xff7f0e};
  PlotSeries train{"train accuracy", {}, {}, 0x2ca02c};
  PlotSeries bce{"train bce", {}, {}, 0xd62728};
  PlotSeries hard{"hard-neg TNR at TPR 0.8", {}, {}, 0x9467bd};
  PlotSeries local{"local-set AUC", {}, {}, 0x8c564b};
  for (const EpochMetrics& m : history) {
    for (PlotSeries* s : {&ba, &auc, &train, &bce, &hard, &local}) s->x.push_back(m.epoch);
    hard.y.push_back(m.heldout_hard_tnr_at_tpr);
    local.y.push_back(m.heldout_local_auc);
    ba.y.push_back(m.heldout.balanced_accuracy);
    auc.y.push_back(m.heldout.roc_auc);
    train.y.push_back(m.train_accuracy);
    bce.y.push_back(m.bce);
  }
  plot.series = {ba, auc, train, bce, hard, local};
  WriteLinePlotPng(path, plot);
}

std::string HistoryToJson(const std::vector<EpochMetrics>& history) {
  nlohmann::json rows = nlohmann::json::array();
  for (const EpochMetrics& m : history) {
    rows.push_back({{"epoch", m.epoch},
                    {"lr", m.lr},
                    {"samples", m.samples},
                    {"loss", m.loss},
                    {"bce", m.bce},
                    {"rotation", m.rotation},
                    {"translation", m.translation},
                    {"train_accuracy", m.train_accuracy},
                    {"heldout_count", m.heldout.count},
                    {"heldout_positives", m.heldout.positives},
                    {"balanced_accuracy", m.heldout.balanced_accuracy},
                    {"tpr", m.heldout.tpr},
                    {"tnr", m.heldout.tnr},
                    {"hard_tnr", m.heldout_hard_tnr},
                    {"hard_tnr_at_tpr80", m.heldout_hard_tnr_at_tpr},
                    {"hard_negatives", m.heldout_hard_negatives},
                    {"local_auc", m.heldout_local_auc},
                    {"local_sets", m.heldout_local_sets},
                    {"rank", m.rank},
                    {"pairs", m.pairs},
                    {"roc_auc", m.heldout.roc_auc},
                    {"accuracy", m.heldout.accuracy},
                    {"seconds", m.seconds},
                    {"samples_per_second", m.samples_per_second}});
  }
  return rows.dump(1);
}

std::vector<EpochMetrics> HistoryFromJson(const std::string& json, const std::string& where) {
  std::vector<EpochMetrics> history;
  try {
    for (const nlohmann::json& r : nlohmann::json::parse(json)) {
      EpochMetrics m;
      m.epoch = r.at("epoch").get<int>();
      m.lr = r.at("lr").get<double>();
      m.samples = r.at("samples").get<int64_t>();
      m.loss = r.at("loss").get<double>();
      m.bce = r.at("bce").get<double>();
      m.rotation = r.at("rotation").get<double>();
      m.translation = r.at("translation").get<double>();
      m.train_accuracy = r.at("train_accuracy").get<double>();
      m.heldout.count = r.at("heldout_count").get<int64_t>();
      m.heldout.positives = r.at("heldout_positives").get<int64_t>();
      m.heldout.balanced_accuracy = r.at("balanced_accuracy").get<double>();
      m.heldout.tpr = r.at("tpr").get<double>();
      m.heldout.tnr = r.at("tnr").get<double>();
      m.heldout_hard_tnr = r.at("hard_tnr").get<double>();
      // Added later: absent from older checkpoints.
      m.heldout_hard_tnr_at_tpr = r.value("hard_tnr_at_tpr80", 0.0);
      m.heldout_hard_negatives = r.value("hard_negatives", int64_t{0});
      m.heldout_local_auc = r.value("local_auc", 0.5);
      m.heldout_local_sets = r.value("local_sets", 0);
      m.rank = r.value("rank", 0.0);
      m.pairs = r.value("pairs", int64_t{0});
      m.heldout.roc_auc = r.at("roc_auc").get<double>();
      m.heldout.accuracy = r.at("accuracy").get<double>();
      m.seconds = r.at("seconds").get<double>();
      m.samples_per_second = r.at("samples_per_second").get<double>();
      history.push_back(m);
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where + ": field 'history': expected the epoch metrics (" + e.what() + ")");
  }
  return history;
}

void WriteTrainSummary(const std::string& path,
                       const TrainSummary& summary,
                       const std::string& eval_split) {
  nlohmann::json j = {{"model", summary.model_path},
                      {"eval_split", eval_split},
                      {"train_objects", summary.train_objects},
                      {"heldout_objects", summary.heldout_objects},
                      {"train_positives", summary.train_positives},
                      {"train_negatives", summary.train_negatives},
                      {"heldout_grasps", summary.heldout_grasps},
                      {"resumed_from_epoch", summary.resumed_from_epoch},
                      {"skipped_objects", summary.skipped_objects},
                      {"seconds", summary.seconds},
                      {"history", nlohmann::json::parse(HistoryToJson(summary.history))}};
  WriteFileAtomically(path, j.dump(2) + "\n");
}

std::string ModelOptionsJson(const TrainOptions& options) {
  TrainOptions model = options;
  model.resume = false;
  model.progress = true;
  model.distributed = DistributedOptions();
  return OptionsToJson(model);
}

std::string ResumeKey(const TrainOptions& options) {
  TrainOptions key = options;
  key.data.objects_dir = key.data.grasps_dir = key.data.observations_dir = "";
  key.data.mined_dir = key.data.mined_dir.empty() ? "" : "mined";
  key.data.heldout_mined_dir = key.data.heldout_mined_dir.empty() ? "" : "mined";
  key.data.onpolicy_dir = key.data.onpolicy_dir.empty() ? "" : "onpolicy";
  key.output_dir = "";
  key.threads = 0;
  key.device = "cpu";
  key.epochs = 0;
  key.resume = false;
  key.progress = true;
  key.distributed = DistributedOptions();  // N ranks compute what one process does
  return OptionsToJson(key);
}

}  // namespace gf
