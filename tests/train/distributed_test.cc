// Training in a group of processes: the rendezvous variables, 2 ranks against one process (weights
// after a resumed epoch), a killed rank, ranks with different options.
//
// The ranks are this test binary started again (posix_spawn of /proc/self/exe) on the disabled
// worker case below, so they share no state with the parent and nothing is forked after libtorch
// started its threads.
#include "train/distributed.h"

#include "core/file_utils.h"
#include "core/gripper.h"
#include "core/local_ranks.h"
#include "core/options.h"
#include "train/model_file.h"
#include "train/trainer.h"

#include "synthetic_data.h"
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <thread>

namespace gf {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// The worker's exit code when training threw (its message is on stderr).
constexpr int kWorkerError = 3;

const GripperModel& Panda() {
  static const GripperModel gripper = LoadGripper(ResolveGripperPath("franka_panda"));
  return gripper;
}

TrainingData Data(int grasps_per_label = 40) {
  return testing::SyntheticData(6, 2, grasps_per_label, 64);
}

TrainOptions Options(const std::string& output, int epochs) {
  TrainOptions o;
  o.output_dir = output;
  o.network = testing::TinyNetwork();
  o.threads = 1;
  o.epochs = epochs;
  o.batch_size = 32;
  o.micro_batch = 8;
  o.lr = 3e-3;
  o.progress = false;
  return o;
}

std::string TempDir(const std::string& name) {
  const std::string dir =
      ::testing::TempDir() + "/gf_dist_" + std::to_string(getpid()) + "_" + name;
  fs::remove_all(dir);
  return dir;
}

// Starts one rank: this binary on DistributedWorker.DISABLED_Rank with the group's variables and
// the worker's settings in its environment; its output goes to `log`.
pid_t StartRank(int rank,
                int world,
                int port,
                const std::map<std::string, std::string>& settings,
                const std::string& log) {
  return StartLocalRank(
      SelfExecutable(),
      {"--gtest_filter=DistributedWorker.DISABLED_Rank", "--gtest_also_run_disabled_tests"},
      LocalRank{rank, world, port},
      settings,
      log);
}

// Runs `world` ranks to the end; every rank must exit with `expected`.
void RunGroup(int world,
              const std::map<std::string, std::string>& settings,
              const std::string& log_prefix,
              int expected = 0,
              const std::map<std::string, std::string>& rank1_settings = {}) {
  const int port = FreeLocalPort();
  std::vector<pid_t> pids;
  for (int r = 0; r < world; ++r) {
    std::map<std::string, std::string> s = settings;
    if (r == 1)
      for (const auto& [k, v] : rank1_settings) s[k] = v;
    pids.push_back(StartRank(r, world, port, s, log_prefix + std::to_string(r) + ".log"));
  }
  for (int r = 0; r < world; ++r) {
    const std::string log = log_prefix + std::to_string(r) + ".log";
    EXPECT_EQ(WaitForProcess(pids[r], 240), expected) << "rank " << r << ":\n"
                                                      << ReadFileToString(log);
  }
}

// The largest difference between two models' parameters and batch-norm statistics (not the
// batch-norm pass counters: a rank counts its own passes, and they are not used with a momentum).
double MaxDifference(const std::string& a_path, const std::string& b_path) {
  ModelFile a = ReadModelFile(a_path), b = ReadModelFile(b_path);
  std::vector<torch::Tensor> ta = a.net->parameters(), tb = b.net->parameters();
  for (const auto& t : a.net->buffers()) ta.push_back(t);
  for (const auto& t : b.net->buffers()) tb.push_back(t);
  EXPECT_EQ(ta.size(), tb.size());
  double d = 0.0;
  for (size_t i = 0; i < ta.size() && i < tb.size(); ++i) {
    if (!ta[i].is_floating_point()) continue;
    d = std::max(
        d, (ta[i].to(torch::kFloat64) - tb[i].to(torch::kFloat64)).abs().max().item<double>());
  }
  return d;
}

// Whether the running process `pid` ignores `signal` (the SigIgn mask of /proc/<pid>/status).
bool IgnoresSignal(pid_t pid, int signal) {
  std::istringstream lines(ReadFileToString("/proc/" + std::to_string(pid) + "/status"));
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("SigIgn:", 0) != 0) continue;
    const uint64_t mask = std::stoull(line.substr(7), nullptr, 16);
    return (mask >> (signal - 1)) & 1u;
  }
  ADD_FAILURE() << "no SigIgn line in /proc/" << pid << "/status";
  return false;
}

// Field `name` of data row `row` (1-based) of a CSV file.
std::string Column(const std::string& csv_path, const std::string& name, int row) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream lines(ReadFileToString(csv_path));
  for (std::string line; std::getline(lines, line);) {
    std::istringstream fields(line);
    rows.emplace_back();
    for (std::string field; std::getline(fields, field, ',');) rows.back().push_back(field);
  }
  for (size_t c = 0; c < rows.at(0).size(); ++c)
    if (rows[0][c] == name) return rows.at(static_cast<size_t>(row)).at(c);
  return "";
}

// What a rank does: the settings from the environment, then Train; an exception is printed and
// ends the process with kWorkerError.
TEST(DistributedWorker, DISABLED_Rank) {
  const char* output = std::getenv("GF_TEST_OUTPUT");
  ASSERT_NE(output, nullptr);
  TrainOptions options = Options(output, std::atoi(std::getenv("GF_TEST_EPOCHS")));
  options.distributed.enabled = true;
  options.distributed.timeout_s = 600;  // the killed-rank case must not wait for it
  options.resume = std::getenv("GF_TEST_RESUME") != nullptr;
  if (const char* lr = std::getenv("GF_TEST_LR")) options.lr = std::atof(lr);
  if (const char* r = std::getenv("GF_TEST_REDUCTION")) options.distributed.reduction = r;
  if (const char* n = std::getenv("GF_TEST_EPOCH_SAMPLES")) options.epoch_samples = std::atoi(n);
  try {
    const char* grasps = std::getenv("GF_TEST_GRASPS");
    Train(Data(grasps ? std::atoi(grasps) : 40), options, Panda());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "worker error: %s\n", e.what());
    std::fflush(stderr);
    _exit(kWorkerError);
  }
  std::fflush(stdout);
  _exit(0);
}

TEST(ResolveGroupAddress, TorchrunVariables) {
  const GroupAddress a = ResolveGroupAddress(
      {{"WORLD_SIZE", "4"}, {"RANK", "3"}, {"MASTER_ADDR", "node7"}, {"MASTER_PORT", "29500"}});
  EXPECT_EQ(a.world_size, 4);
  EXPECT_EQ(a.rank, 3);
  EXPECT_EQ(a.master_addr, "node7");
  EXPECT_EQ(a.master_port, 29500);
}

TEST(ResolveGroupAddress, SlurmVariables) {
  const GroupAddress a = ResolveGroupAddress({{"SLURM_NTASKS", "8"},
                                              {"SLURM_PROCID", "5"},
                                              {"SLURM_JOB_NODELIST", "cpu[017-020,31],big2"},
                                              {"SLURM_JOB_ID", "123456"}});
  EXPECT_EQ(a.world_size, 8);
  EXPECT_EQ(a.rank, 5);
  EXPECT_EQ(a.master_addr, "cpu017");
  EXPECT_EQ(a.master_port, 20000 + 123456 % 20000);
  // MASTER_ADDR and MASTER_PORT, when set, win.
  const GroupAddress b = ResolveGroupAddress({{"SLURM_NTASKS", "2"},
                                              {"SLURM_PROCID", "0"},
                                              {"MASTER_ADDR", "head"},
                                              {"MASTER_PORT", "4000"}});
  EXPECT_EQ(b.master_addr, "head");
  EXPECT_EQ(b.master_port, 4000);
}

TEST(ResolveGroupAddress, NamesWhatIsMissingOrWrong) {
  auto message = [](const std::map<std::string, std::string>& env) {
    try {
      ResolveGroupAddress(env);
    } catch (const OptionError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({}).find("found neither"), std::string::npos);
  EXPECT_NE(message({{"WORLD_SIZE", "2"}, {"RANK", "0"}, {"MASTER_PORT", "1"}}).find("MASTER_ADDR"),
            std::string::npos);
  EXPECT_NE(
      message({{"WORLD_SIZE", "2"}, {"RANK", "2"}, {"MASTER_ADDR", "a"}, {"MASTER_PORT", "1"}})
          .find("RANK='2': expected an integer in [0, 1]"),
      std::string::npos);
  EXPECT_NE(message({{"SLURM_NTASKS", "2"}, {"SLURM_PROCID", "1"}, {"SLURM_JOB_NODELIST", "n1"}})
                .find("SLURM_JOB_ID"),
            std::string::npos);
}

TEST(FirstSlurmHost, ExpandsTheFirstRange) {
  EXPECT_EQ(FirstSlurmHost("node1"), "node1");
  EXPECT_EQ(FirstSlurmHost("a,b"), "a");
  EXPECT_EQ(FirstSlurmHost("n[08-12,3]"), "n08");
  EXPECT_EQ(FirstSlurmHost("rack[2-3]-n[5,7],x"), "rack2-n5");
  EXPECT_THROW(FirstSlurmHost("n[ab]"), OptionError);
  EXPECT_THROW(FirstSlurmHost(""), OptionError);
}

// 2 ranks (1 epoch, then a resumed second; 4 passes per step) end with the weights of one process
// training both epochs, bit for bit: the same samples and passes, the gradients added in the same
// order (the default reduction, "ordered").
TEST(Distributed, TwoRanksTrainTheWeightsOfOneProcessBitForBit) {
  const std::string one = TempDir("one"), two = TempDir("two");
  Train(Data(), Options(one, 2), Panda());
  RunGroup(2, {{"GF_TEST_OUTPUT", two}, {"GF_TEST_EPOCHS", "1"}}, two + "_epoch1_rank");
  ASSERT_TRUE(FileExists(two + "/checkpoints/epoch_001.pt"));
  RunGroup(2,
           {{"GF_TEST_OUTPUT", two}, {"GF_TEST_EPOCHS", "2"}, {"GF_TEST_RESUME", "1"}},
           two + "_epoch2_rank");
  ASSERT_TRUE(FileExists(two + "/model.pt"));
  EXPECT_EQ(MaxDifference(one + "/model.pt", two + "/model.pt"), 0.0);
  // The epochs' sample counts are the group's, and the losses agree.
  for (int epoch = 1; epoch <= 2; ++epoch) {
    EXPECT_EQ(Column(one + "/metrics.csv", "samples", epoch),
              Column(two + "/metrics.csv", "samples", epoch));
    EXPECT_EQ(Column(one + "/metrics.csv", "bce", epoch),
              Column(two + "/metrics.csv", "bce", epoch));
    EXPECT_EQ(Column(one + "/metrics.csv", "roc_auc", epoch),
              Column(two + "/metrics.csv", "roc_auc", epoch));
  }
  // Only rank 0 wrote: rank 1's log has no epoch line.
  EXPECT_EQ(ReadFileToString(two + "_epoch1_rank1.log").find("epoch 1/1"), std::string::npos);
  // The comparison can fail: a third of the learning rate gives other weights.
  const std::string other = TempDir("other");
  TrainOptions slower = Options(other, 2);
  slower.lr = 1e-3;
  Train(Data(), slower, Panda());
  EXPECT_GT(MaxDifference(one + "/model.pt", other + "/model.pt"), 1e-3);
}

// --distributed_reduction sum: the step's gradient is the same sum in another order of float
// additions (4 passes: (g0 + g2) + (g1 + g3) against ((g0 + g1) + g2) + g3), so after a step the
// weights agree to 1e-6. (Over more steps they drift apart: 0.64 after 15 steps here, where Adam
// turns gradients that are zero but for rounding into full steps.)
TEST(Distributed, TheSummedReductionAgreesToFloatRoundingAfterAStep) {
  const std::string one = TempDir("sum_one"), two = TempDir("sum_two");
  TrainOptions single = Options(one, 1);
  single.epoch_samples = 32;
  Train(Data(), single, Panda());
  RunGroup(2,
           {{"GF_TEST_OUTPUT", two},
            {"GF_TEST_EPOCHS", "1"},
            {"GF_TEST_REDUCTION", "sum"},
            {"GF_TEST_EPOCH_SAMPLES", "32"}},
           two + "_rank");
  const double difference = MaxDifference(one + "/model.pt", two + "/model.pt");
  EXPECT_LE(difference, 1e-6);
  EXPECT_GT(difference, 0.0);  // not the ordered reduction
  EXPECT_EQ(Column(one + "/metrics.csv", "samples", 1), "32");
  EXPECT_EQ(Column(two + "/metrics.csv", "samples", 1), "32");
}

// A rank killed with SIGKILL: the other one fails its next collective and exits with an error that
// names the group, long before the 600 s timeout.
TEST(Distributed, AKilledRankEndsTheOthersWithAnError) {
  const std::string out = TempDir("killed");
  const int port = FreeLocalPort();
  const std::map<std::string, std::string> settings{{"GF_TEST_OUTPUT", out},
                                                    {"GF_TEST_EPOCHS", "1000"}};
  const pid_t rank0 = StartRank(0, 2, port, settings, out + "_rank0.log");
  const pid_t rank1 = StartRank(1, 2, port, settings, out + "_rank1.log");
  const auto deadline = Clock::now() + std::chrono::seconds(120);
  while (Clock::now() < deadline && !FileExists(out + "/checkpoints/epoch_001.pt"))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(FileExists(out + "/checkpoints/epoch_001.pt"))
      << ReadFileToString(out + "_rank0.log");
  // Rank 0 ignores SIGPIPE: a write to the killed rank's reset socket must fail the collective,
  // not end the process by the signal (CI saw that once: killed by a signal, nothing logged).
  EXPECT_TRUE(IgnoresSignal(rank0, SIGPIPE));
  kill(rank1, SIGKILL);
  waitpid(rank1, nullptr, 0);
  const auto killed = Clock::now();
  EXPECT_EQ(WaitForProcess(rank0, 60), kWorkerError) << ReadFileToString(out + "_rank0.log");
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - killed).count(), 60.0);
  const std::string log = ReadFileToString(out + "_rank0.log");
  EXPECT_NE(log.find("training group (rank 0 of 2"), std::string::npos) << log;
  EXPECT_NE(log.find("another rank has exited"), std::string::npos) << log;
}

// Ranks started with different options, or that read different data, stop together with an error
// instead of training apart.
TEST(Distributed, RanksWithOtherOptionsAreRefused) {
  const std::string out = TempDir("mismatch");
  RunGroup(2,
           {{"GF_TEST_OUTPUT", out}, {"GF_TEST_EPOCHS", "1"}},
           out + "_rank",
           kWorkerError,
           {{"GF_TEST_LR", "0.01"}});
  EXPECT_NE(ReadFileToString(out + "_rank0.log").find("have other training options than rank 0"),
            std::string::npos);
  EXPECT_FALSE(FileExists(out + "/model.pt"));
  // The same options, but rank 1 read other grasp files.
  RunGroup(2,
           {{"GF_TEST_OUTPUT", out}, {"GF_TEST_EPOCHS", "1"}},
           out + "_data_rank",
           kWorkerError,
           {{"GF_TEST_GRASPS", "41"}});
  EXPECT_NE(ReadFileToString(out + "_data_rank0.log").find("have other training data"),
            std::string::npos);
  EXPECT_FALSE(FileExists(out + "/model.pt"));
}

}  // namespace
}  // namespace gf
