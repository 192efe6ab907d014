// The VAE trainer's torch-free outputs: metrics.csv, curve.png, the history inside checkpoints.
#include "core/errors.h"
#include "core/file_utils.h"
#include "core/png_plot.h"
#include "train/vae_trainer.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>

namespace gf {

void WriteVaeMetricsCsv(const std::string& path, const std::vector<VaeEpochMetrics>& history) {
  std::string text =
      "epoch,lr,beta,samples,loss,reconstruction_m,kl,heldout_reconstruction_m,heldout_kl,"
      "precision,coverage,heldout_grasps,train_seconds,samples_per_s\n";
  char line[512];
  for (const VaeEpochMetrics& m : history) {
    std::snprintf(line,
                  sizeof(line),
                  "%d,%.6g,%.6g,%lld,%.6f,%.6f,%.5f,%.6f,%.5f,%.4f,%.4f,%lld,%.2f,%.1f\n",
                  m.epoch,
                  m.lr,
                  m.beta,
                  static_cast<long long>(m.samples),
                  m.loss,
                  m.reconstruction,
                  m.kl,
                  m.heldout_reconstruction,
                  m.heldout_kl,
                  m.precision,
                  m.coverage,
                  static_cast<long long>(m.heldout_grasps),
                  m.seconds,
                  m.samples_per_second);
    text += line;
  }
  WriteFileAtomically(path, text);
}

void WriteVaeLearningCurve(const std::string& path, const std::vector<VaeEpochMetrics>& history) {
  LinePlot plot;
  plot.title = "gf-train --model vae learning curve";
  plot.x_label = "epoch";
  plot.y_label = "share; error in cm";
  plot.x_min = 0.0;
  plot.x_max = std::max<double>(1.0, history.empty() ? 1.0 : history.back().epoch);
  plot.y_min = 0.0;
  PlotSeries precision{"held-out precision", {}, {}, 0x1f77b4};
  PlotSeries coverage{"held-out coverage", {}, {}, 0xff7f0e};
  PlotSeries train{"train recon, cm", {}, {}, 0x2ca02c};
  PlotSeries heldout{"held-out recon, cm", {}, {}, 0xd62728};
  double top = 1.0;
  for (const VaeEpochMetrics& m : history) {
    for (PlotSeries* s : {&precision, &coverage, &train, &heldout}) s->x.push_back(m.epoch);
    precision.y.push_back(m.precision);
    coverage.y.push_back(m.coverage);
    train.y.push_back(100.0 * m.reconstruction);
    heldout.y.push_back(100.0 * m.heldout_reconstruction);
    top = std::max({top, 100.0 * m.reconstruction, 100.0 * m.heldout_reconstruction});
  }
  plot.y_max = top;
  plot.series = {precision, coverage, train, heldout};
  WriteLinePlotPng(path, plot);
}

std::string VaeHistoryToJson(const std::vector<VaeEpochMetrics>& history) {
  nlohmann::json rows = nlohmann::json::array();
  for (const VaeEpochMetrics& m : history) {
    rows.push_back({{"epoch", m.epoch},
                    {"lr", m.lr},
                    {"beta", m.beta},
                    {"samples", m.samples},
                    {"loss", m.loss},
                    {"reconstruction", m.reconstruction},
                    {"kl", m.kl},
                    {"heldout_reconstruction", m.heldout_reconstruction},
                    {"heldout_kl", m.heldout_kl},
                    {"precision", m.precision},
                    {"coverage", m.coverage},
                    {"heldout_grasps", m.heldout_grasps},
                    {"seconds", m.seconds},
                    {"samples_per_second", m.samples_per_second}});
  }
  return rows.dump(1);
}

std::vector<VaeEpochMetrics> VaeHistoryFromJson(const std::string& json, const std::string& where) {
  std::vector<VaeEpochMetrics> history;
  try {
    for (const nlohmann::json& r : nlohmann::json::parse(json)) {
      VaeEpochMetrics m;
      m.epoch = r.at("epoch").get<int>();
      m.lr = r.at("lr").get<double>();
      m.beta = r.at("beta").get<double>();
      m.samples = r.at("samples").get<int64_t>();
      m.loss = r.at("loss").get<double>();
      m.reconstruction = r.at("reconstruction").get<double>();
      m.kl = r.at("kl").get<double>();
      m.heldout_reconstruction = r.at("heldout_reconstruction").get<double>();
      m.heldout_kl = r.at("heldout_kl").get<double>();
      m.precision = r.at("precision").get<double>();
      m.coverage = r.at("coverage").get<double>();
      m.heldout_grasps = r.at("heldout_grasps").get<int64_t>();
      m.seconds = r.at("seconds").get<double>();
      m.samples_per_second = r.at("samples_per_second").get<double>();
      history.push_back(m);
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where + ": field 'history': expected the VAE epoch metrics (" + e.what() +
                     ")");
  }
  return history;
}

void WriteVaeTrainSummary(const std::string& path, const VaeTrainSummary& summary) {
  nlohmann::json j = {{"model", summary.model_path},
                      {"kind", "grasp-vae"},
                      {"train_objects", summary.train_objects},
                      {"heldout_objects", summary.heldout_objects},
                      {"train_positives", summary.train_positives},
                      {"resumed_from_epoch", summary.resumed_from_epoch},
                      {"skipped_objects", summary.skipped_objects},
                      {"seconds", summary.seconds},
                      {"history", nlohmann::json::parse(VaeHistoryToJson(summary.history))}};
  WriteFileAtomically(path, j.dump(2) + "\n");
}

}  // namespace gf
