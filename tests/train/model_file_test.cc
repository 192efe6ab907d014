#include "train/model_file.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/rng.h"

#include "common/mutations.h"
#include "common/temp_dir.h"
#include "synthetic_data.h"
#include <gtest/gtest.h>

namespace gf {
namespace {

// A file that is not a libtorch archive (random bytes, or text) gets one line naming it, not
// libtorch's backtrace.
TEST(ReadModelFile, NotAModelIsOneLine) {
  const std::string dir = FreshTempDir("model_file");
  Rng rng(11, 0, 0);
  std::string bytes(4096, '\0');
  for (char& c : bytes) c = static_cast<char>(rng.UniformInt(0, 255));
  for (const std::string& content : {bytes, std::string("{\"not\": \"a model\"}\n")}) {
    const std::string path = dir + "/model.pt";
    WriteFileAtomically(path, content);
    try {
      ReadModelFile(path);
      FAIL() << "expected InputError";
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.rfind(path + ": not a readable gf-train model file", 0), 0u) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
      EXPECT_EQ(message.find("frame #"), std::string::npos) << message;
    }
  }
}

// Mutated model files (issue 19): a tiny model's archive cut short, bits flipped, counts made huge,
// chunks cut or repeated; each ends in a model or an error naming the file, never a crash.
TEST(ReadModelFile, MutatedFilesEndInAModelOrAClearError) {
  const std::string dir = FreshTempDir("model_file_mutations");
  GraspEvaluatorNet net(testing::TinyNetwork());
  WriteModelFile(dir + "/model.pt", net, "{}", "franka_panda", std::vector<Eigen::Vector3d>(6));
  const testing::MutationTally tally = testing::RunMutations(
      dir + "/model.pt", dir + "/mutated.pt", 100, [](const std::string& p) { ReadModelFile(p); });
  EXPECT_GT(tally.refused, 10);
}

// The grasp VAE's model file and a training checkpoint (read by --resume), mutated the same way.
TEST(ReadVaeModelFile, MutatedFilesEndInAModelOrAClearError) {
  const std::string dir = FreshTempDir("vae_model_file_mutations");
  GraspVaeNet net(testing::TinyNetwork(), 2, Eigen::Vector3d(0, 0, 0.1), 6);
  WriteVaeModelFile(dir + "/model.pt", net, "{}", "franka_panda", std::vector<Eigen::Vector3d>(6));
  const testing::MutationTally tally =
      testing::RunMutations(dir + "/model.pt", dir + "/mutated.pt", 100, [](const std::string& p) {
        ReadVaeModelFile(p);
      });
  EXPECT_GT(tally.refused, 10);
}

// A damaged VAE model file on which libtorch 1.13 crashes (a segmentation fault in its TorchScript
// type parser), found by make fuzz's model_file target: the read runs in a child process, so the
// crash is an InputError naming the file and this process goes on.
TEST(ReadVaeModelFile, ALibtorchCrashIsAnErrorNamingTheFile) {
  const std::string path = std::string(GF_TRAIN_TEST_DATA) + "/vae_model_torchscript_crash.pt";
  try {
    ReadVaeModelFile(path);
    ADD_FAILURE() << "read a damaged model file";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
    std::printf("%s\n", message.c_str());
  }
  // The same process reads a good file afterwards.
  const std::string dir = FreshTempDir("after_crash");
  GraspVaeNet net(testing::TinyNetwork(), 2, Eigen::Vector3d(0, 0, 0.1), 6);
  WriteVaeModelFile(dir + "/model.pt", net, "{}", "franka_panda", std::vector<Eigen::Vector3d>(6));
  EXPECT_EQ(ReadVaeModelFile(dir + "/model.pt").latent, 2);
}

TEST(ReadCheckpoint, MutatedFilesEndInACheckpointOrAClearError) {
  const std::string dir = FreshTempDir("checkpoint_mutations");
  GraspEvaluatorNet net(testing::TinyNetwork());
  torch::optim::Adam optimizer(net->parameters(), torch::optim::AdamOptions(1e-3));
  CheckpointInfo info;
  info.epoch = 1;
  info.history_json = "[]";
  info.resume_key = "mutations";
  WriteCheckpoint(dir + "/checkpoint.pt", *net, optimizer, info);
  const testing::MutationTally tally = testing::RunMutations(
      dir + "/checkpoint.pt", dir + "/mutated.pt", 100, [](const std::string& p) {
        GraspEvaluatorNet into(testing::TinyNetwork());
        torch::optim::Adam into_optimizer(into->parameters(), torch::optim::AdamOptions(1e-3));
        ReadCheckpoint(p, *into, into_optimizer);
      });
  EXPECT_GT(tally.refused, 10);
}

}  // namespace
}  // namespace gf
