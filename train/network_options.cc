#include "train/network_options.h"

#include <sstream>

namespace gf {

std::vector<int> ParseWidths(const std::string& text, const std::string& field) {
  std::vector<int> widths;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    size_t used = 0;
    int value = 0;
    try {
      value = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    while (used < item.size() && item[used] == ' ') ++used;
    CheckOption(used == item.size() && value > 0 && value <= 65536,
                field,
                "comma-separated positive layer widths such as 64,64,128, got '" + text + "'");
    widths.push_back(value);
  }
  CheckOption(!widths.empty(), field, "at least one layer width, got '" + text + "'");
  return widths;
}

std::vector<int> NetworkOptions::Sa1Mlp() const { return ParseWidths(sa1_mlp, "sa1_mlp"); }
std::vector<int> NetworkOptions::Sa2Mlp() const { return ParseWidths(sa2_mlp, "sa2_mlp"); }
std::vector<int> NetworkOptions::Sa3Mlp() const { return ParseWidths(sa3_mlp, "sa3_mlp"); }
std::vector<int> NetworkOptions::HeadMlp() const { return ParseWidths(head_mlp, "head_mlp"); }

void NetworkOptions::Check() const {
  CheckOption(cloud_points >= 16 && cloud_points <= 65536, "cloud_points", "16..65536");
  CheckOption(sa1_centroids >= 1 && sa1_centroids <= cloud_points,
              "sa1_centroids",
              "between 1 and cloud_points");
  CheckOption(sa2_centroids >= 1 && sa2_centroids <= sa1_centroids,
              "sa2_centroids",
              "between 1 and sa1_centroids");
  CheckOption(sa1_radius > 0 && sa1_radius < 10, "sa1_radius", "a radius in (0, 10) m");
  CheckOption(sa2_radius > 0 && sa2_radius < 10, "sa2_radius", "a radius in (0, 10) m");
  CheckOption(sa1_samples >= 1 && sa1_samples <= 4096, "sa1_samples", "1..4096");
  CheckOption(sa2_samples >= 1 && sa2_samples <= 4096, "sa2_samples", "1..4096");
  CheckOption(fc >= 1 && fc <= 65536, "fc", "a positive width");
  CheckOption(pose_hidden >= 1 && pose_hidden <= 65536, "pose_hidden", "a positive width");
  CheckOption(input_frame == "object" || input_frame == "grasp",
              "input_frame",
              "object or grasp, got '" + input_frame + "'");
  Sa1Mlp();
  Sa2Mlp();
  Sa3Mlp();
  HeadMlp();
}

void NetworkOptions::Register(OptionRegistry* r) {
  r->Add("cloud_points", &cloud_points, "object points per network input (the cloud is resampled)");
  r->Add("sa1_centroids", &sa1_centroids, "set abstraction 1: farthest-point centroids");
  r->Add("sa1_radius", &sa1_radius, "set abstraction 1: ball-query radius, m");
  r->Add("sa1_samples", &sa1_samples, "set abstraction 1: points per ball");
  r->Add("sa1_mlp", &sa1_mlp, "set abstraction 1: shared MLP widths, e.g. 64,64,128");
  r->Add("sa2_centroids", &sa2_centroids, "set abstraction 2: farthest-point centroids");
  r->Add("sa2_radius", &sa2_radius, "set abstraction 2: ball-query radius, m");
  r->Add("sa2_samples", &sa2_samples, "set abstraction 2: points per ball");
  r->Add("sa2_mlp", &sa2_mlp, "set abstraction 2: shared MLP widths");
  r->Add("sa3_mlp", &sa3_mlp, "set abstraction 3 (group all): shared MLP widths");
  r->Add("fc", &fc, "trunk fully-connected width");
  r->Add("head_mlp", &head_mlp, "success head hidden widths (then one logit)");
  r->Add("pose_hidden", &pose_hidden, "pose head hidden width (then 6 rotation + 3 translation)");
  r->Add("input_frame",
         &input_frame,
         "frame of the network input: object (mean-centred cloud, control points moved by the "
         "grasp) or grasp (the cloud in the gripper's frame)");
}

NetworkOptions PaperNetworkOptions() {
  NetworkOptions o;
  o.cloud_points = 1024;
  o.sa1_centroids = 128;
  o.sa1_radius = 0.02;
  o.sa1_samples = 64;
  o.sa1_mlp = "64,64,128";
  o.sa2_centroids = 32;
  o.sa2_radius = 0.04;
  o.sa2_samples = 128;
  o.sa2_mlp = "128,128,256";
  o.sa3_mlp = "256,512,1024";
  o.fc = 512;
  o.head_mlp = "128,64";
  o.pose_hidden = 128;
  return o;
}

namespace {

// FLOPs of a chain of linear layers applied to `rows` rows, starting from `in` channels.
double ChainFlops(double rows, int in, const std::vector<int>& widths, size_t first = 0) {
  double flops = 0.0;
  for (size_t i = 0; i < widths.size(); ++i) {
    if (i >= first) flops += 2.0 * rows * in * widths[i];
    in = widths[i];
  }
  return flops;
}

}  // namespace

NetworkFlops CountForwardFlops(const NetworkOptions& o, int control_points) {
  const std::vector<int> m1 = o.Sa1Mlp(), m2 = o.Sa2Mlp(), m3 = o.Sa3Mlp(), head = o.HeadMlp();
  const double n = o.InputPoints(control_points);
  const double g1 = double(o.sa1_centroids) * o.sa1_samples;
  const double g2 = double(o.sa2_centroids) * o.sa2_samples;
  NetworkFlops f;
  // Shared tail: set abstraction 3, trunk and heads.
  std::vector<int> heads = head;
  heads.push_back(1);
  const double tail = ChainFlops(o.sa2_centroids, 3 + m2.back(), m3) + 2.0 * m3.back() * o.fc +
                      ChainFlops(1, o.fc, heads) + 2.0 * o.fc * o.pose_hidden +
                      2.0 * o.pose_hidden * 9;
  f.nominal = ChainFlops(g1, 4, m1) + ChainFlops(g2, 3 + m1.back(), m2) + tail;
  // Executed: first layer per point (all channels) and per centroid (xyz only), then the rest.
  f.executed = 2.0 * n * 4 * m1[0] + 2.0 * o.sa1_centroids * 3 * m1[0] +
               ChainFlops(g1, m1[0], m1, 1) + 2.0 * o.sa1_centroids * (3 + m1.back()) * m2[0] +
               2.0 * o.sa2_centroids * 3 * m2[0] + ChainFlops(g2, m2[0], m2, 1) + tail;
  return f;
}

}  // namespace gf
