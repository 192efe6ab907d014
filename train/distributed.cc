#include "train/distributed.h"

#include "core/rng.h"

#include <torch/torch.h>
// Debian's libtorch is built with Gloo; its header hides the class unless told.
#ifndef USE_C10D_GLOO
#define USE_C10D_GLOO
#endif
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <functional>
#include <stdexcept>

namespace gf {

namespace {

int ParseInt(const std::map<std::string, std::string>& env,
             const std::string& name,
             int lo,
             int hi) {
  const auto it = env.find(name);
  if (it == env.end() || it->second.empty()) {
    throw OptionError("--distributed: environment variable " + name + " is not set");
  }
  try {
    size_t used = 0;
    const long value = std::stol(it->second, &used);
    if (used == it->second.size() && value >= lo && value <= hi) return static_cast<int>(value);
  } catch (const std::exception&) {
  }
  throw OptionError("--distributed: environment variable " + name + "='" + it->second +
                    "': expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                    "]");
}

std::string Get(const std::map<std::string, std::string>& env, const std::string& name) {
  const auto it = env.find(name);
  return it == env.end() ? std::string() : it->second;
}

}  // namespace

void DistributedOptions::Check() const {
  CheckOption(
      reduction == "ordered" || reduction == "sum", "distributed_reduction", "ordered or sum");
  CheckOption(timeout_s > 0 && timeout_s <= 7 * 24 * 3600.0,
              "distributed_timeout",
              "seconds in (0, 604800]");
  CheckOption(bucket_mb >= 1 && bucket_mb <= 1024, "distributed_bucket_mb", "1..1024 MB");
}

void DistributedOptions::Register(OptionRegistry* r) {
  r->Add("distributed",
         &enabled,
         "train in a group of processes (c10d, Gloo): the group from MASTER_ADDR, MASTER_PORT, "
         "RANK, WORLD_SIZE or from srun's SLURM_PROCID, SLURM_NTASKS, SLURM_JOB_NODELIST");
  r->Add("distributed_reduction",
         &reduction,
         "ordered (gradients added in pass order: the weights of one process, bit for bit) | sum "
         "(bucketed all-reduce: less traffic with several passes per rank, float-order drift)");
  r->Add("distributed_timeout",
         &timeout_s,
         "seconds the rendezvous and each collective wait for the other ranks");
  r->Add("distributed_bucket_mb", &bucket_mb, "gradients are summed in buckets of this many MB");
}

std::string FirstSlurmHost(const std::string& nodelist) {
  // The first top-level item (commas inside brackets separate ranges, not hosts).
  std::string first;
  int depth = 0;
  for (char c : nodelist) {
    if (c == '[') ++depth;
    if (c == ']') --depth;
    if (c == ',' && depth == 0) break;
    first += c;
  }
  // Each bracket group becomes its first number, as written (zero padding kept).
  std::string host;
  for (size_t i = 0; i < first.size(); ++i) {
    if (first[i] != '[') {
      host += first[i];
      continue;
    }
    const size_t close = first.find(']', i);
    if (close == std::string::npos) break;
    const std::string inside = first.substr(i + 1, close - i - 1);
    const std::string number = inside.substr(0, inside.find_first_of(",-"));
    if (number.empty() || number.find_first_not_of("0123456789") != std::string::npos) {
      host.clear();
      break;
    }
    host += number;
    i = close;
  }
  if (host.empty() || depth != 0) {
    throw OptionError("--distributed: SLURM_JOB_NODELIST='" + nodelist +
                      "': expected a Slurm node list such as node[01-04],gpu1");
  }
  return host;
}

GroupAddress ResolveGroupAddress(const std::map<std::string, std::string>& env) {
  GroupAddress a;
  const int kMaxRanks = 1 << 16;
  if (!Get(env, "WORLD_SIZE").empty()) {
    a.source = "torchrun variables";
    a.world_size = ParseInt(env, "WORLD_SIZE", 1, kMaxRanks);
    a.rank = ParseInt(env, "RANK", 0, a.world_size - 1);
    a.master_addr = Get(env, "MASTER_ADDR");
    if (a.master_addr.empty())
      throw OptionError("--distributed: environment variable MASTER_ADDR is not set");
    a.master_port = ParseInt(env, "MASTER_PORT", 1, 65535);
    return a;
  }
  if (!Get(env, "SLURM_NTASKS").empty() || !Get(env, "SLURM_PROCID").empty()) {
    a.source = "Slurm variables";
    a.world_size = ParseInt(env, "SLURM_NTASKS", 1, kMaxRanks);
    a.rank = ParseInt(env, "SLURM_PROCID", 0, a.world_size - 1);
    a.master_addr = Get(env, "MASTER_ADDR");
    if (a.master_addr.empty()) {
      std::string nodes = Get(env, "SLURM_JOB_NODELIST");
      if (nodes.empty()) nodes = Get(env, "SLURM_NODELIST");
      if (nodes.empty()) {
        throw OptionError(
            "--distributed: under Slurm expected MASTER_ADDR or SLURM_JOB_NODELIST to be set");
      }
      a.master_addr = FirstSlurmHost(nodes);
    }
    if (!Get(env, "MASTER_PORT").empty()) {
      a.master_port = ParseInt(env, "MASTER_PORT", 1, 65535);
    } else {
      // One port per job, so that two jobs sharing a first node do not meet.
      a.master_port = 20000 + ParseInt(env, "SLURM_JOB_ID", 0, 2147483647) % 20000;
    }
    return a;
  }
  throw OptionError(
      "--distributed: expected WORLD_SIZE, RANK, MASTER_ADDR and MASTER_PORT (as torchrun sets "
      "them) or SLURM_PROCID and SLURM_NTASKS (a task of srun) in the environment; found neither");
}

std::map<std::string, std::string> GroupEnvironment() {
  std::map<std::string, std::string> env;
  for (const char* name : {"WORLD_SIZE",
                           "RANK",
                           "MASTER_ADDR",
                           "MASTER_PORT",
                           "SLURM_NTASKS",
                           "SLURM_PROCID",
                           "SLURM_JOB_NODELIST",
                           "SLURM_NODELIST",
                           "SLURM_JOB_ID"}) {
    if (const char* value = std::getenv(name)) env[name] = value;
  }
  return env;
}

struct TrainingGroup::Impl {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> group;
  std::string where;  // "rank r of n" for messages
  // "ordered": this step's passes of this rank, each all parameters' gradients flattened, and
  // which parameters had one.
  std::vector<torch::Tensor> kept;
  std::vector<double> defined;

  // Runs a collective and waits for it; a failure (a closed connection, a timeout) becomes one
  // error that says which collective and what the others are likely doing.
  void Run(const std::string& what, const std::function<c10::intrusive_ptr<c10d::Work>()>& start) {
    try {
      start()->wait();
    } catch (const std::exception& e) {
      throw std::runtime_error("training group (" + where + "): " + what + " failed: " + e.what() +
                               " — another rank has exited or stopped answering (see its log)");
    }
  }
};

TrainingGroup::TrainingGroup() = default;

TrainingGroup TrainingGroup::Join(const GroupAddress& address, const DistributedOptions& options) {
  options.Check();
  TrainingGroup g;
  g.rank_ = address.rank;
  g.size_ = address.world_size;
  g.ordered_ = options.reduction == "ordered";
  g.bucket_floats_ = int64_t(options.bucket_mb) * (1 << 20) / int64_t(sizeof(float));
  if (g.size_ == 1) return g;
  // Gloo writes to its sockets with writev, which raises SIGPIPE when the peer has already reset
  // the connection. A rank whose peer was killed would then die of the signal, silently, at a
  // random point, instead of failing its collective with an error that names the group. (Python
  // ignores SIGPIPE for PyTorch users; a C++ process must say so itself.)
  std::signal(SIGPIPE, SIG_IGN);
  auto impl = std::make_shared<Impl>();
  impl->where = "rank " + std::to_string(address.rank) + " of " +
                std::to_string(address.world_size) + ", " + address.master_addr + ":" +
                std::to_string(address.master_port) + " from " + address.source;
  const auto timeout =
      std::chrono::milliseconds(static_cast<int64_t>(std::ceil(options.timeout_s * 1000.0)));
  try {
    c10d::TCPStoreOptions store_options;
    store_options.port = static_cast<uint16_t>(address.master_port);
    store_options.isServer = address.rank == 0;
    store_options.numWorkers = static_cast<size_t>(address.world_size);
    store_options.waitWorkers = true;
    store_options.timeout = timeout;
    impl->store = c10::make_intrusive<c10d::TCPStore>(address.master_addr, store_options);
    auto gloo_options = c10d::ProcessGroupGloo::Options::create();
    gloo_options->timeout = timeout;
    // GLOO_SOCKET_IFNAME picks the interface (e.g. where the hostname resolves to 127.0.1.1).
    const char* interface = std::getenv("GLOO_SOCKET_IFNAME");
    gloo_options->devices.push_back(
        interface && *interface ? c10d::ProcessGroupGloo::createDeviceForInterface(interface)
                                : c10d::ProcessGroupGloo::createDefaultDevice());
    impl->group = c10::make_intrusive<c10d::ProcessGroupGloo>(
        impl->store, address.rank, address.world_size, gloo_options);
  } catch (const std::exception& e) {
    throw std::runtime_error("training group (" + impl->where + "): joining failed: " + e.what());
  }
  g.impl_ = impl;
  return g;
}

void TrainingGroup::KeepPassGradients(torch::nn::Module& module) {
  if (!impl_ || !ordered_) return;
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> flat;
  std::vector<torch::Tensor> params = module.parameters();
  impl_->defined.assign(params.size(), 0.0);
  for (size_t i = 0; i < params.size(); ++i) {
    torch::Tensor& grad = params[i].mutable_grad();
    impl_->defined[i] = grad.defined() ? 1.0 : 0.0;
    flat.push_back(grad.defined() ? grad.reshape({-1}) : torch::zeros({params[i].numel()}));
    grad = torch::Tensor();  // the next pass starts from none, as the first pass of a step does
  }
  impl_->kept.push_back(torch::cat(flat));
}

void TrainingGroup::SumGradients(torch::nn::Module& module) {
  if (!impl_) return;
  if (ordered_) {
    ChainOrderedGradients(module);
  } else {
    AllReduceGradients(module);
  }
}

std::pair<int, int> TrainingGroup::PassRange(int passes) const {
  return {passes * rank_ / size_, passes * (rank_ + 1) / size_};
}

void TrainingGroup::ChainOrderedGradients(torch::nn::Module& module) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> params = module.parameters();
  int64_t total = 0;
  for (const torch::Tensor& p : params) total += p.numel();
  // Which parameters have a gradient somewhere (a rank without a pass this step knows none).
  std::vector<double> defined = impl_->defined;
  defined.resize(params.size(), 0.0);
  SumDoubles(&defined);
  // The running sum goes from rank to rank; each adds its block of passes in order, so the sum is
  // ((g0 + g1) + g2) + ..., the additions autograd makes in one process. Rank 0 starts from its
  // first pass (a rank with no passes relays the sum as it came).
  torch::Tensor sum;
  size_t first = 0;
  if (rank_ == 0) {
    if (impl_->kept.empty()) {
      sum = torch::zeros({total});
    } else {
      sum = impl_->kept[0];
      first = 1;
    }
  } else {
    sum = torch::empty({total});
    std::vector<torch::Tensor> in{sum};
    impl_->Run("receiving the gradient sum from rank " + std::to_string(rank_ - 1),
               [&] { return impl_->group->recv(in, rank_ - 1, 0); });
  }
  for (size_t k = first; k < impl_->kept.size(); ++k) sum.add_(impl_->kept[k]);
  impl_->kept.clear();
  std::vector<torch::Tensor> out{sum};
  if (rank_ + 1 < size_) {
    impl_->Run("sending the gradient sum to rank " + std::to_string(rank_ + 1),
               [&] { return impl_->group->send(out, rank_ + 1, 0); });
  }
  // The last rank holds the step's sum: every rank takes it.
  BroadcastFrom(size_ - 1, &out);
  int64_t offset = 0;
  for (size_t i = 0; i < params.size(); ++i) {
    const int64_t n = params[i].numel();
    torch::Tensor& grad = params[i].mutable_grad();
    if (defined[i] > 0) {
      grad = out[0].narrow(0, offset, n).view_as(params[i]).clone();
    } else {
      grad = torch::Tensor();
    }
    offset += n;
  }
}

void TrainingGroup::BroadcastFrom(int root, std::vector<torch::Tensor>* tensors) {
  c10d::BroadcastOptions options;
  options.rootRank = root;
  impl_->Run("the broadcast of the gradient sum",
             [&] { return impl_->group->broadcast(*tensors, options); });
}

void TrainingGroup::AllReduceGradients(torch::nn::Module& module) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> params = module.parameters();
  // Which parameters have a gradient somewhere: the others stay without one on every rank.
  std::vector<double> defined(params.size());
  for (size_t i = 0; i < params.size(); ++i) defined[i] = params[i].grad().defined() ? 1.0 : 0.0;
  SumDoubles(&defined);
  std::vector<torch::Tensor> bucket;
  int64_t bucket_size = 0;
  auto flush = [&] {
    if (bucket.empty()) return;
    std::vector<torch::Tensor> flat_views;
    for (const torch::Tensor& g : bucket) flat_views.push_back(g.reshape({-1}));
    std::vector<torch::Tensor> flat{torch::cat(flat_views)};
    impl_->Run("the gradient sum", [&] { return impl_->group->allreduce(flat); });
    int64_t offset = 0;
    for (torch::Tensor& g : bucket) {
      g.copy_(flat[0].narrow(0, offset, g.numel()).view_as(g));
      offset += g.numel();
    }
    bucket.clear();
    bucket_size = 0;
  };
  for (size_t i = 0; i < params.size(); ++i) {
    if (defined[i] == 0.0) continue;
    torch::Tensor& grad = params[i].mutable_grad();
    if (!grad.defined()) grad = torch::zeros_like(params[i]);
    bucket.push_back(grad);
    bucket_size += grad.numel();
    if (bucket_size >= bucket_floats_) flush();
  }
  flush();
}

void TrainingGroup::BroadcastModule(torch::nn::Module& module) {
  if (!impl_) return;
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> tensors = module.parameters();
  for (const torch::Tensor& b : module.buffers()) tensors.push_back(b);
  for (torch::Tensor& t : tensors) {
    std::vector<torch::Tensor> one{t};
    impl_->Run("the broadcast of rank 0's model", [&] { return impl_->group->broadcast(one); });
  }
}

void TrainingGroup::SumDoubles(std::vector<double>* values) {
  if (!impl_ || values->empty()) return;
  std::vector<torch::Tensor> t{torch::from_blob(values->data(),
                                                {static_cast<int64_t>(values->size())},
                                                torch::TensorOptions().dtype(torch::kFloat64))};
  impl_->Run("a sum over the ranks", [&] { return impl_->group->allreduce(t); });
}

int64_t TrainingGroup::Broadcast(int64_t value) {
  if (!impl_) return value;
  std::vector<torch::Tensor> t{torch::tensor({value}, torch::kInt64)};
  impl_->Run("a broadcast from rank 0", [&] { return impl_->group->broadcast(t); });
  return t[0].item<int64_t>();
}

void TrainingGroup::CheckSameOnAllRanks(const std::string& key, const std::string& what) {
  if (!impl_) return;
  // Rank 0's hash is compared on every rank, and the verdicts summed, so that all ranks stop
  // together rather than some waiting for the others until the timeout.
  const uint64_t hash = HashString(key);
  const int64_t root_hash = Broadcast(static_cast<int64_t>(hash));
  std::vector<double> differs{static_cast<uint64_t>(root_hash) == hash ? 0.0 : 1.0};
  SumDoubles(&differs);
  if (differs[0] > 0) {
    throw OptionError("--distributed: " + std::to_string(static_cast<int>(differs[0])) +
                      " rank(s) have other " + what + " than rank 0 (this is rank " +
                      std::to_string(rank_) + "); start every rank with the same options");
  }
}

void TrainingGroup::Barrier() {
  if (!impl_) return;
  impl_->Run("waiting for the other ranks", [&] { return impl_->group->barrier(); });
}

}  // namespace gf
