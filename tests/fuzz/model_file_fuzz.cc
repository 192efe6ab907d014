// libFuzzer target for gf-train's model files (issue 19; make fuzz, docs/reliability.md): the
// stability model, the grasp VAE and the checkpoint, the first input byte picking the reader. Apart
// from readers_fuzz.cc because it needs libtorch (and gf_train), which the other targets do not.
//
// The seeds are written by the project's own writers: with GF_FUZZ_WRITE_SEEDS=<folder> the binary
// writes one file of each kind (selector byte first) for the train tests' tiny network and exits,
// so the seeds always match the network the checkpoint reader is given here (scripts/fuzz.sh does
// this).
#include "train/model_file.h"

#include "tests/fuzz/contained.h"
#include "tests/train/synthetic_data.h"
#include <Eigen/Core>
#include <torch/torch.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace gf {
namespace {

constexpr int kVaeLatent = 2;

std::vector<Eigen::Vector3d> ControlPoints() {
  return {{0, 0, 0},
          {0, 0, 0.06},
          {0.04, 0, 0.06},
          {-0.04, 0, 0.06},
          {0.04, 0, 0.11},
          {-0.04, 0, 0.11}};
}

// The checkpoint reader loads into a network and optimizer built from the options the run has;
// here, the seeds' own.
void ReadSeedCheckpoint(const std::string& path) {
  GraspEvaluatorNet net(testing::TinyNetwork());
  torch::optim::Adam optimizer(net->parameters(), torch::optim::AdamOptions(1e-3));
  ReadCheckpoint(path, *net, optimizer);
}

struct ModelReader {
  const char* kind;
  void (*read)(const std::string& path);
};
const ModelReader kModelReaders[] = {
    {"stability", [](const std::string& p) { ReadModelFile(p); }},
    {"vae", [](const std::string& p) { ReadVaeModelFile(p); }},
    {"checkpoint", ReadSeedCheckpoint},
};
constexpr size_t kReaderCount = sizeof(kModelReaders) / sizeof(kModelReaders[0]);

// One seed per reader: <folder>/<kind>.pt, the selector byte before the file.
void WriteSeeds(const std::string& folder) {
  const std::string tmp = folder + "/.seed.pt";
  torch::manual_seed(0);
  for (size_t i = 0; i < kReaderCount; ++i) {
    const std::string kind = kModelReaders[i].kind;
    if (kind == "stability") {
      GraspEvaluatorNet net(testing::TinyNetwork());
      WriteModelFile(tmp, net, "{}", "franka_panda", ControlPoints());
    } else if (kind == "vae") {
      GraspVaeNet net(testing::TinyNetwork(), kVaeLatent, Eigen::Vector3d(0, 0, 0.1), 6);
      WriteVaeModelFile(tmp, net, "{}", "franka_panda", ControlPoints());
    } else {
      GraspEvaluatorNet net(testing::TinyNetwork());
      torch::optim::Adam optimizer(net->parameters(), torch::optim::AdamOptions(1e-3));
      // One step, so the Adam state the reader loads is not empty.
      optimizer.zero_grad();
      torch::Tensor loss = torch::zeros({1});
      for (const torch::Tensor& p : net->parameters()) loss = loss + p.sum();
      loss.backward();
      optimizer.step();
      CheckpointInfo info;
      info.epoch = 1;
      info.history_json = "[]";
      info.resume_key = "fuzz-seed";
      WriteCheckpoint(tmp, *net, optimizer, info);
    }
    std::ifstream in(tmp, std::ios::binary);
    std::ostringstream content;
    content << in.rdbuf();
    std::ofstream out(folder + "/" + kind + ".pt", std::ios::binary | std::ios::trunc);
    out.put(static_cast<char>(i));
    out << content.str();
  }
  std::remove(tmp.c_str());
}

}  // namespace
}  // namespace gf

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  torch::set_num_threads(1);
  if (const char* folder = std::getenv("GF_FUZZ_WRITE_SEEDS")) {
    gf::WriteSeeds(folder);
    std::exit(0);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const gf::ModelReader& reader = gf::kModelReaders[data[0] % gf::kReaderCount];
  const std::string path = "/tmp/gf_fuzz_" + std::to_string(getpid()) + ".pt";
  gf::ReadFuzzInput(path, data + 1, size - 1, reader.read);
  return 0;
}
