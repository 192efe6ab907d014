// Training in several processes: a group of ranks over libtorch's c10d with Gloo (TCP, CPU).
//
// Every rank holds the whole model and optimizer and builds the same epoch plan (keyed by the
// seed); the micro-batches of each batch are dealt to the ranks in contiguous blocks (rank 0 the
// first), and every rank takes
// the same Adam step with the batch's gradient. A sample's input is keyed by (seed, epoch, sample)
// and batch-norm statistics are per micro-batch, so each pass's gradient is the one a single
// process computes. How they are added up (DistributedOptions::reduction):
// - "ordered" (default): the running sum goes from rank 0 to rank N−1, each adding its block of
//   passes in order — the additions one process makes — and the last rank broadcasts it: the
//   weights are bit for bit those of one process, for any number of ranks. One gradient is sent
//   and one broadcast per rank and step, but the N hops run one after the other.
// - "sum": each rank's passes are added locally and the ranks' sums all-reduced in buckets (no
//   chain: for many ranks). The sum is the same up to the order of float additions, which
//   Adam's first steps amplify (a gradient that is zero but for rounding, e.g. of a bias that
//   batch-norm cancels, is normalised to a full step): the weights drift apart within a few steps.
//
// Rendezvous (ResolveGroupAddress): MASTER_ADDR, MASTER_PORT, RANK and WORLD_SIZE as torchrun
// sets them, or under srun SLURM_PROCID, SLURM_NTASKS and the first node of SLURM_JOB_NODELIST
// (MASTER_PORT, when unset, from SLURM_JOB_ID). Rank 0 serves the TCP store.
//
// A rank that dies closes its connections: the others' next collective fails at once and they
// exit with an error naming the operation; a rank that hangs is given up on after the timeout.
#pragma once

#include "core/options.h"

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace at {
class Tensor;
}  // namespace at
namespace torch {
namespace nn {
class Module;
}  // namespace nn
}  // namespace torch

namespace gf {

struct DistributedOptions {
  bool enabled = false;               // join a group from the environment (one process otherwise)
  std::string reduction = "ordered";  // "ordered" or "sum" (above)
  double timeout_s = 1800.0;  // a collective (or the rendezvous) waits this long for the others
  int bucket_mb = 16;         // "sum": gradients are all-reduced in buckets of this size
  void Check() const;
  void Register(OptionRegistry* registry);
};

struct GroupAddress {
  std::string master_addr;
  int master_port = 0;
  int rank = 0;
  int world_size = 1;
  std::string source;  // "torchrun variables" or "Slurm variables", for messages
};

// The group this process belongs to, from environment variables (`env`: name → value). Throws
// OptionError naming the missing or malformed variable.
GroupAddress ResolveGroupAddress(const std::map<std::string, std::string>& env);
// The variables ResolveGroupAddress reads, from this process's environment.
std::map<std::string, std::string> GroupEnvironment();
// The first host of a Slurm node list: "node[03-05,9],gpu1" → "node03". Throws OptionError.
std::string FirstSlurmHost(const std::string& nodelist);

// A process's membership of a training group: rank 0 of 1 (no communication) by default.
class TrainingGroup {
 public:
  TrainingGroup();
  // Connects to the others (blocks until all `world_size` ranks have joined or the timeout). In a
  // group of more than one, the process ignores SIGPIPE from then on (see distributed.cc).
  static TrainingGroup Join(const GroupAddress& address, const DistributedOptions& options);

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool is_root() const { return rank_ == 0; }

  // The passes [first, second) of a step's `passes` that this rank runs.
  std::pair<int, int> PassRange(int passes) const;
  // Call after each of this rank's backward passes of a step ("ordered": moves the pass's
  // gradients aside and clears them; otherwise nothing).
  void KeepPassGradients(torch::nn::Module& module);
  // Sets the gradients to the step's sum over every rank's passes (PassRange). A parameter that no
  // pass has a gradient for keeps none (the optimizer then skips it, as in one process).
  void SumGradients(torch::nn::Module& module);
  // Sets every rank's parameters and buffers to rank 0's.
  void BroadcastModule(torch::nn::Module& module);
  // Element-wise sums over the group.
  void SumDoubles(std::vector<double>* values);
  // Rank 0's value.
  int64_t Broadcast(int64_t value);
  // Throws OptionError unless every rank passes the same `key` (their options must agree).
  void CheckSameOnAllRanks(const std::string& key, const std::string& what);
  void Barrier();

 private:
  struct Impl;
  void AllReduceGradients(torch::nn::Module& module);
  void ChainOrderedGradients(torch::nn::Module& module);
  void BroadcastFrom(int root, std::vector<at::Tensor>* tensors);

  std::shared_ptr<Impl> impl_;  // null for one process
  int rank_ = 0;
  int size_ = 1;
  bool ordered_ = true;
  int64_t bucket_floats_ = 0;
};

}  // namespace gf
