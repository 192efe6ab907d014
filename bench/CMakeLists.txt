# Benchmarks print figures; they are never timed tests. One block per stage, built when it exists.
gf_add_executable(NAME gf-bench-grasp-sim SRCS grasp_sim_bench.cc LINK gf_datagen gf_datasets)
gf_add_executable(NAME gf-bench-datagen SRCS datagen_bench.cc LINK gf_datagen gf_datasets)
gf_add_executable(NAME gf-bench-render SRCS render_bench.cc LINK gf_datasets)
gf_add_executable(NAME gf-bench-import SRCS import_bench.cc LINK gf_datasets)
gf_add_executable(NAME gf-bench-read SRCS read_bench.cc LINK gf_core)
gf_add_executable(
  NAME gf-bench-sim-convergence SRCS sim_convergence_bench.cc LINK gf_datagen gf_datasets)

# ---- train ----
if(TARGET gf_train)
  find_package(Torch REQUIRED)
  gf_add_executable(NAME gf-bench-train SRCS train_bench.cc LINK gf_train ${TORCH_LIBRARIES})
  target_include_directories(gf-bench-train SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
endif()

# ---- refine ----
if(TARGET gf_refine)
  gf_add_executable(NAME gf-bench-refine SRCS refine_bench.cc LINK gf_refine)
  gf_add_executable(NAME gf-bench-samplers SRCS sampler_bench.cc LINK gf_refine)
  # As refine does, the benches keep libtorch single-threaded (train/compute_threads.h).
  if(TARGET gf_train)
    target_link_libraries(gf-bench-refine PRIVATE gf_train)
    target_link_libraries(gf-bench-samplers PRIVATE gf_train)
  endif()
endif()
