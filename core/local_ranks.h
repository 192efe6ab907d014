// The ranks of a process group on this machine: what the tests and the benchmark of
// `gf-train --distributed` start (train/distributed.h reads the same variables).
//
// A rank is a program started afresh with posix_spawn, never a fork of the caller: after libtorch
// has started its threads a forked child may inherit a lock held by one of them.
#pragma once

#include <sys/types.h>

#include <map>
#include <string>
#include <vector>

namespace gf {

// A TCP port on the loopback interface that nobody listens on now (the kernel's pick for port 0).
// Throws std::runtime_error when no socket can be bound.
int FreeLocalPort();

struct LocalRank {
  int rank = 0;
  int world_size = 1;
  int port = 0;  // MASTER_PORT; MASTER_ADDR is 127.0.0.1
};

// Starts `program` with `args` (argv[1...]) and this process's environment plus RANK, WORLD_SIZE,
// MASTER_ADDR, MASTER_PORT and `env` (which win over inherited values). Standard output and error
// go to `log` (created or truncated) or, when it is empty, stay this process's. Returns the pid;
// throws std::runtime_error naming the program when it cannot be started.
pid_t StartLocalRank(const std::string& program,
                     const std::vector<std::string>& args,
                     const LocalRank& rank,
                     const std::map<std::string, std::string>& env,
                     const std::string& log);

// The exit code of `pid`; -2 when a signal ended it; -1 when it had not ended after `seconds`, in
// which case it is killed (SIGKILL) and reaped.
int WaitForProcess(pid_t pid, double seconds);

// This program's own executable (/proc/self/exe), to start ranks of it.
std::string SelfExecutable();

}  // namespace gf
