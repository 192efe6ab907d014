#include "train/compute_threads.h"

#include "core/parallel.h"

#include <dlfcn.h>
#include <torch/torch.h>

namespace gf {

int SetComputeThreads(int requested) {
  const int threads = ResolveThreadCount(requested);
  torch::set_num_threads(threads);
  // Looked up at run time: libtorch links whichever BLAS the system's alternative points to, and
  // only OpenBLAS has this entry point.
  using SetBlasThreads = void (*)(int);
  if (void* symbol = dlsym(RTLD_DEFAULT, "openblas_set_num_threads")) {
    reinterpret_cast<SetBlasThreads>(symbol)(threads);
  }
  return threads;
}

}  // namespace gf
