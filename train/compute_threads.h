// One thread count for every compute library a stage uses: libtorch's intra-op pool and the BLAS
// behind it.
//
// libtorch's set_num_threads does not reach OpenBLAS, whose pthread build (Debian's
// libopenblas0-pthread) keeps a pool of one thread per core that spins in sched_yield between
// matrix products. With `--threads 1` that pool still took the other core (40 % of all cycles in
// a profile of gf-bench-train), so a second process on the machine, or the simulation threads
// of the same one, ran at half speed.
#pragma once

namespace gf {

// Resolves `requested` (0: all cores) and limits libtorch and, when the process runs on
// OpenBLAS, OpenBLAS to that many threads. Returns the count. With another BLAS the BLAS part is
// left as it is (its own environment variables apply).
int SetComputeThreads(int requested);

}  // namespace gf
